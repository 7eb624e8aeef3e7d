"""What the VES emulates: a structure given by its modes at the robot's flange (the SRMS's
end effector, report ch. 3 and 4.3), as the controller's admittance about the {P} origin,
and the compensation of the plates the sensor carries.

**Moving the modes to {P}.** A modal data file (:mod:`..modal.data`) gives the mode
shapes at the emulated point {E}, the end-effector point where the robot's flange sits.
On the VES the robot's flange {F} is the emulated point: {F} sits at ``flange_origin_P``
in {P}, with axes parallel to {P} (mounting file), and at home {P} is parallel to {I}, so
{E} = {F} with the axes of {P}. The controller's admittance works with the displacement
of the {P} origin and the small rotation, in {I} (report C.2-C.7). The platform and the
flange move as one rigid body, so for a small motion of the flange (u_F, theta)

    theta_P = theta,   u_P = u_F + theta x (p_P - p_F) = u_F + [r x] theta,

with r the flange origin in {P}: ``Phi_P = [[1, [r x]], [0, 1]] Phi_E``. The wrench moves
the other way (:func:`..frames.shift_wrench`), and the generalised force is the same in
both: ``Phi_P^T W_P = Phi_E^T W_F`` (virtual work), so the modal admittance about {P} is
the structure's at the flange.

**The plates.** The sensor reads the wrench of everything above its load cells: the
robot, the adapter plate and the sensor top plate (report C, Force Measurement). The
structure emulated carries only the robot, so the plates' inertial reaction is an error
of the emulation that gravity compensation does not remove (it removes weight only).
:func:`plates_compensation` is the plates' inertial wrench, which the controller adds back
to the dynamic wrench when ``compensate_plates`` is on. The controller measures no
acceleration; it applies the plates' inertia to the commanded acceleration passed through
a model of how the platform, and then the sensor, follow it (:func:`platform_response`).

**The robot** (``compensate_robot``, beyond the report). The structure emulated carries the
robot, so the robot's rigid-body inertia belongs to the emulation; but on the VES it reaches
the admittance only through the measured wrench, ``-M_rb(q) a`` under the acceleration the
sensor felt, which lags the command by the legs (about 0.1 s), the sensor's filter and the
sampling. A delayed inertial feedback ``-m a(t - tau)`` adds damping ``m tau omega^2`` (and,
fed back at the sampling instants, appendix E's instability, E.14/E.20). The option moves that
inertia into the admittance model instead, as the report's direct simulation of ch. 3 does
(its "modified admittance model", eqs (3.1)-(3.12), whose input is the wrench due only to
the robot's motion):

- the controller adds the robot's inertial wrench under the estimated felt acceleration,
  ``M_rb,P(q) a_est`` (:func:`robot_compensation`; the same :func:`platform_response`
  estimate the plates use), to the dynamic wrench, which leaves the wrench of the robot's
  own motion. The velocity products of the carried robot stay in the measurement: the
  sensor feels them as the structure's end effector would (in ch. 3 they are the forcing
  ``-b(Phi_l eta')``), small at these rates and not delayed by an estimate;
- the admittance carries the robot through the augmented modal mass
  ``A(q) = I + Phi_P^T M_rb,P(q) Phi_P`` (report eq (3.11)-(3.12);
  :func:`augmented_modal_mass`), with ``M_rb,P`` the robot's spatial inertia about the {P}
  origin in the axes of {P} at home (:func:`robot_rigid_body`; the flange frame {F} sits at
  ``flange_origin_P`` with the axes of {P}). Since ``Phi_P = T Phi_E`` and ``T`` moves a
  rigid body's spatial inertia from {P} to the flange (``M_F = T^T M_P T``),
  ``Phi_P^T M_P Phi_P = Phi_E^T M_F Phi_E``: the srms plant's augmented mass.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import read_only
from ..filters import DiscreteFilter, FilterDesign, analog_ba, discretize_transfer_function, zoh
from ..frames import rotation_xyz
from ..modal.model import augmented_mass
from ..rigid_body import combined, cross_matrix, spatial_inertia, velocity_wrench
from ..manipulator.model import mass_properties
from . import lead as lead_mod


def _signal():
    """scipy.signal, imported when a filter is first designed: importing it costs about a
    second, which an FMU that never designs one (or not at instantiation) should not pay."""
    from scipy import signal
    return signal


def platform_response(period_s: float, loop_gain_per_s: float, valve_tau_s: float,
                      filter_cutoff_rad_s: float, sensor_cutoff_hz: float,
                      acceleration_filters=(), lead=None, delay_s: float = 0.0) -> DiscreteFilter:
    """How the acceleration the sensor feels follows the commanded one, per coordinate:
    the leg loop K_L / (tau s^2 + s + K_L) (report 2.4, eq (2.17); linearised, one loop
    gain), filter 1 on the leg reference (2nd-order Butterworth), the Butterworths
    ``acceleration_filters`` ((order, cut-off rad/s) each) on the leg accelerations that
    become the robot's base acceleration (filter 3 of the actuators, :mod:`..actuators.servo`:
    the sensor feels the filtered one), and the sensor's 2-pole Butterworth, discretised
    with a zero-order hold at the control period (the command is held over it). The
    compensations apply the plates' and the robot's inertia to this estimate rather than
    to the command itself, which the platform follows about 0.1 s late (filter 3 adds some
    2/30 s more).

    ``lead`` ((num, den) of s, :func:`.lead.transfer`): the legs' commands pre-shaped by it;
    ``delay_s``: a delay the model adds to the legs, to first order (1 / (1 + s T) for T > 0,
    1 - s T for T < 0: a stable filter either way). Without them (the default) the filter is
    the one the committed scenarios' goldens hold.

    The same filter of the pose, without ``acceleration_filters``, is the platform's (and the
    sensor-filtered) pose that follows a commanded one (its static gain is 1)."""
    K, tau = float(loop_gain_per_s), float(valve_tau_s)
    wc, ws = float(filter_cutoff_rad_s), 2.0 * np.pi * float(sensor_cutoff_hz)
    num = K * wc * wc * ws * ws
    den = np.polymul(np.polymul([tau, 1.0, K], [1.0, np.sqrt(2.0) * wc, wc * wc]),
                     [1.0, np.sqrt(2.0) * ws, ws * ws])
    num = [num]
    for order, cutoff in acceleration_filters:
        b, a = _signal().butter(int(order), float(cutoff), analog=True)
        num, den = np.polymul(num, b), np.polymul(den, a)
    if lead is not None:
        num, den = np.polymul(num, lead[0]), np.polymul(den, lead[1])
    if delay_s > 0:
        den = np.polymul(den, [float(delay_s), 1.0])
    elif delay_s < 0:
        num = np.polymul(num, [-float(delay_s), 1.0])
    return discretize_transfer_function(num, den, period_s)


@dataclass(frozen=True)
class LegResponse:
    """:func:`platform_response`'s model of the legs under the lead, rebuilt at any loop gain in
    coordinates that keep their meaning across gains (with the lead adapted, :mod:`.identify`,
    the estimate and the prediction follow the identified gains; docs/compensation.md section 6).

    :func:`platform_response` realises its product of transfer functions in the controllable
    canonical form of one polynomial ratio, whose states are derivatives of a partial state that
    the gain rescales: across a change of gain they would mean something else and the output
    would step (and mapping them through the filter's observability, conditioned at 1e13-1e20
    here, is not exact). Here the same product is the series of its physical blocks, each with
    its own states: filter 1 (the reference z and its rate), the lead's low-pass of z'' (h), the
    legs (their output l and its rate: tau l'' + l' = K (r - l), r = z + a1 z' + a2 h), the
    acceleration filters, the sensor's filter and the delay. Only the legs' equation and r's
    coefficients hold the gain, so a rebuilt filter keeps the state as it stands: the output
    (the last block's state) is continuous and a filter at rest stays at rest (every block's
    rest under a constant input is the input, whatever the gain). The transfer function is
    :func:`platform_response`'s at the same gain (a test holds it).

    Attributes
    ----------
    period_s, valve_tau_s, filter_cutoff_rad_s, sensor_cutoff_hz, delay_s : float
        As :func:`platform_response`.
    acceleration_filters : tuple of (int, float)
        The estimate's Butterworths on the leg accelerations ((order, cut-off rad/s)); the
        prediction of the pose never has them.
    lead : LeadParams or None
        The lead whose coefficients at the gain shape the legs' command.
    felt, pose : bool
        Which of the two filters the controller uses (the estimate of the felt acceleration,
        the prediction of the pose).
    """

    period_s: float
    valve_tau_s: float
    filter_cutoff_rad_s: float
    sensor_cutoff_hz: float
    acceleration_filters: tuple
    lead: object
    delay_s: float
    felt: bool
    pose: bool

    def filter(self, loop_gain_per_s: float, pose: bool = False) -> DiscreteFilter:
        """The estimate's filter (``pose``: the prediction's) at the legs' loop gain, 1/s."""
        A, B, C = _leg_response_ss(self, float(loop_gain_per_s), () if pose else self.acceleration_filters)
        Ad, Bd = zoh(A, B, float(self.period_s))
        return DiscreteFilter(*map(read_only, (Ad, Bd, C, np.zeros((1, 1)))), dt=float(self.period_s))

    def filters(self, loop_gain_per_s: float) -> tuple:
        """(estimate, prediction) at the gain, None for the one the controller does not use."""
        return (self.filter(loop_gain_per_s) if self.felt else None,
                self.filter(loop_gain_per_s, pose=True) if self.pose else None)


def _leg_response_ss(m: LegResponse, K: float, acceleration_filters) -> tuple:
    """(A, B, C) of :class:`LegResponse`'s series of blocks at loop gain K (state layout: z, z',
    [h], l, l', acceleration filters, s, s', [d])."""
    wc, ws, tau, T = float(m.filter_cutoff_rad_s), 2.0 * np.pi * float(m.sensor_cutoff_hz), float(m.valve_tau_s), \
        float(m.delay_s)
    blocks = []
    for order, cutoff in acceleration_filters:
        b, a = analog_ba(FilterDesign(int(order), float(cutoff)))
        blocks.append((b[-1] / a[0], a / a[0]))        # all-pole: the constant over the monic den
    lead = m.lead
    low_pass = lead is not None and lead.cutoff_hz != 0
    n = 2 + (1 if low_pass else 0) + 2 + sum(len(a) - 1 for _, a in blocks) + 2 + (1 if T > 0 else 0)
    A, B, C = np.zeros((n, n)), np.zeros(n), np.zeros(n)
    z, zd = 0, 1
    A[z, zd] = 1.0
    A[zd, z], A[zd, zd], B[zd] = -wc * wc, -np.sqrt(2.0) * wc, wc * wc     # filter 1
    zdd_row, zdd_in = A[zd].copy(), B[zd]                                  # z'' over the state, the input
    i = 2
    r_row, r_in = np.zeros(n), 0.0                                         # the legs' command r
    r_row[z] = 1.0
    if lead is not None:
        a1, a2 = lead_mod.coefficients(lead, K)
        r_row[zd] += a1
        if low_pass:
            w = -np.log(lead_mod.filter_gain(lead)) / lead.period_s        # as lead.transfer has it
            hi = i
            A[hi] = w * zdd_row
            A[hi, hi] -= w
            B[hi] = w * zdd_in
            r_row[hi] += a2
            i += 1
        else:
            r_row += a2 * zdd_row
            r_in += a2 * zdd_in
    li, ldi = i, i + 1                                                      # the legs
    A[ldi] = (K / tau) * r_row
    A[ldi, li] -= K / tau
    A[ldi, ldi] -= 1.0 / tau
    B[ldi] = (K / tau) * r_in
    A[li, ldi] = 1.0
    out = li
    i += 2
    for gain, a in blocks:                      # controllable canonical, each on its own input
        k = len(a) - 1
        first = i
        A[first, first:first + k] = -a[1:]
        A[first] += _row(out, n)
        for j in range(1, k):
            A[first + j, first + j - 1] = 1.0
        out_row = np.zeros(n)
        out_row[first + k - 1] = gain
        i += k
        out = out_row
    si, sdi = i, i + 1                                                      # the sensor
    A[si, sdi] = 1.0
    A[sdi, si], A[sdi, sdi] = -ws * ws, -np.sqrt(2.0) * ws
    A[sdi] += ws * ws * _row(out, n)
    i += 2
    if T > 0:                                                               # 1 / (1 + s T)
        A[i, si], A[i, i] = 1.0 / T, -1.0 / T
        C[i] = 1.0
    elif T < 0:                                                             # 1 - s T
        C[si], C[sdi] = 1.0, -T
    else:
        C[si] = 1.0
    return A, B[:, None], C[None, :]


def _row(out, n: int) -> np.ndarray:
    """A block's output as a row over the state (an index or a row already)."""
    if isinstance(out, np.ndarray):
        return out
    row = np.zeros(n)
    row[out] = 1.0
    return row


def modes_at_P(phi_E: np.ndarray, flange_origin_P) -> np.ndarray:
    """Mode shapes of the {P} origin (6 x n) from those of the flange point (module doc)."""
    T = np.eye(6)
    T[:3, 3:] = cross_matrix(flange_origin_P)
    return T @ np.asarray(phi_E, dtype=float)


def plates_rigid_body(mounting) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass (in {P}) and inertia about it (axes of {P}) of the two plates."""
    return combined((b.mass_kg, b.centre_P, b.inertia_P) for b in (mounting.top_plate, mounting.adapter_plate))


def plates_compensation(plates, pose, twist, twist_dot) -> np.ndarray:
    """The wrench the plates' inertia takes from the sensor reading, about the {P} origin in
    {I} axes, for the platform's (commanded) pose, twist and twist derivative in {I}:
    ``M [a; w'] + b(w)`` (:mod:`..rigid_body`); adding it to the measured dynamic wrench
    leaves the robot's alone."""
    mass, com_P, inertia_P = plates
    R = rotation_xyz(np.asarray(pose, dtype=float)[3:6])
    com, inertia = R @ com_P, R @ inertia_P @ R.T
    accel = spatial_inertia(mass, com, inertia) @ np.asarray(twist_dot, dtype=float)
    return accel + np.array(velocity_wrench(mass, com, inertia, np.asarray(twist, dtype=float)[3:6]))


def robot_rigid_body(robot, q, flange_origin_P) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], centre of mass (in {P}, m) and inertia about it (axes of {P}, kg m^2) of the
    robot at joint angles ``q`` [rad]: :func:`..manipulator.model.mass_properties` in the flange
    frame {F}, which sits at ``flange_origin_P`` with the axes of {P} (mounting file)."""
    mass, com_F, inertia = mass_properties(robot, q)
    return mass, com_F + np.asarray(flange_origin_P, dtype=float), inertia


def spatial_inertia_P(body) -> np.ndarray:
    """The 6 x 6 spatial inertia about the {P} origin, axes of {P}, of a body given as
    (mass, centre of mass in {P}, inertia about it) (:func:`..rigid_body.spatial_inertia`)."""
    mass, com_P, inertia_P = body
    return spatial_inertia(mass, com_P, inertia_P)


def augmented_modal_mass(phi_P: np.ndarray, body) -> np.ndarray:
    """A = I + Phi_P^T M_P Phi_P (n x n), the modal mass of the modes about {P} carrying a
    body given as (mass, centre of mass in {P}, inertia about it) (report eq (3.11)-(3.12);
    module doc)."""
    return augmented_mass(phi_P, spatial_inertia_P(body))


def robot_compensation(body, pose, twist_dot) -> np.ndarray:
    """The robot's inertial wrench under the estimated felt acceleration, ``M [a; w']``,
    about the {P} origin in {I} axes, for the platform's (commanded) pose and twist
    derivative in {I}; ``body`` as :func:`robot_rigid_body` gives it. Its velocity products
    are left in the measured wrench (module doc)."""
    mass, com_P, inertia_P = body
    R = rotation_xyz(np.asarray(pose, dtype=float)[3:6])
    return spatial_inertia(mass, R @ com_P, R @ inertia_P @ R.T) @ np.asarray(twist_dot, dtype=float)
