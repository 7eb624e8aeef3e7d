"""A linear model of the whole VES admittance loop and its stability (report appendix E
carried to the real loop).

The loop, as the co-simulation runs it (Jacobi exchange, every instance at its own rate,
outputs of a step published at its end): the controller (every ``controller_ticks`` servo
ticks) reads the sensor's A/D counts, turns them into the dynamic wrench (report C.1,
appendix B), steps its admittance model (report C.2-C.7, appendix D) and publishes the
commanded pose as leg commands (report C.11-C.13) one control period later; the six leg
loops (report 2.4, :mod:`.leg_loop`) follow the held command at every servo tick; forward
kinematics (report 2.5) gives the platform's pose, twist and twist derivative; the robot
(every ``robot_ticks``) turns them into the wrench of everything above the load cells
(Newton-Euler on the moving base, the plates, gravity at the actual orientation); the
sensor (every ``sensor_ticks``) filters it with its 2-pole Butterworth (report 2.2).

Linearised about rest at an operating pose (home by default) with quantization and noise
off, the end stops and saturations out of reach, one valve gain for every leg (the
switching valve's describing function, the mean of its two gains, for the verdict; each
gain held alone as well, :data:`.leg_loop.ANALYSES`), the robot frozen at an instant of its
motion (its joint angles, rates and accelerations at t), this is a linear periodic
system. Its period is the least common multiple of the decimations and the PD's three
samples (87 ticks, 0.03 s, for 2900 Hz legs, robot and sensor under a 100 Hz controller);
its stability is the spectral radius of the monodromy matrix, the map over one period, and
the growth rate per second of its least stable mode is ln(rho) / period.

**Structure used.** The six leg loops are identical, and the robot, the sensor's filter and
its hold are static maps or the same filter on every channel, so everything from a leg's
command to what the controller reads is one scalar periodic chain per leg (the leg loop,
the robot's sample of its three outputs, the sensor filter on each), the same for all six:
(chain) x I_6. The six legs mix only through static matrices: the Stewart Jacobians (a
leg's length, rate and acceleration to pose, twist and twist derivative), the robot's
wrench Jacobians (G: gravity, velocity products, the spatial inertia of the payload) and
the controller's wrench processing. So the chain is lifted over one control period once
(products of its tick maps, a few dozen states), and the loop is assembled at the control
rate:

    xi'   = (Phi_j (x) I) xi + (Psi_j (x) I) c,   c = J_pose pose [+ a1 J_twist tw + a2 g]   (legs -> robot -> sensor)
    W     = sum_x T P G_x J_x^-1 (Z_x (x) I) xi + L_g pose [or L_g (C_p (x) I) p] + K_f (C_f (x) I) F
    s'    = phi s + Gamma W;  pose' = Cx s';  td' = E (Ca s' + Da W);  F' = A_f F + B_f td
    [tw'  = E Cv s';  g' = alpha g + (1 - alpha) J_twist td';  p' = A_p p + B_p pose]

(T, L_g: :func:`.linearise.controller_wrench_jacobians`; P = C_proc S_proc, the controller's
sensor matrix against the sensor's; K_f, F, td: the compensations' estimate of the felt
acceleration, :mod:`..controller.emulation`; in brackets the lead and the predicted pose:
c the legs' commands pre-shaped by the command's leg rates J_twist tw and the low-passed leg
accelerations g, with the coefficients a1, a2 of the analysed valve direction's loop gain,
:mod:`..controller.lead`, and p the prediction's filter whose output the controller rotates
the wrenches with). The monodromy is the product of the period's lifted maps L_j (the
chain's phase at the start of control period j differs).

**Scale.** ``scale`` multiplies the mass properties of everything above the load cells (the
robot and the plates: their inertia and weight in the robot's wrench, in the controller's
gravity compensation and in its compensations): :func:`critical_scale` is the factor at
which the loop loses stability.
"""
from __future__ import annotations

import cmath
import math
import dataclasses
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.linalg import eigvals

from ..actuators.servo import ServoParams
from ..controller import admittance as adm
from ..controller.core import ControllerParams
from ..controller import identify as idf
from ..controller import lead as ld
from ..controller.emulation import augmented_modal_mass, robot_rigid_body
from ..robot.core import RobotParams, outputs_at
from ..manipulator.trajectory import evaluate_floats
from ..sensor import core as sensor_core
from . import linearise as lin
from .leg_loop import ANALYSES, DIRECTIONS, SWITCHING, LegLoop, leg_loop
from ..stewart.servo_params import loop_gain_per_s

__all__ = ["LoopParameters", "LinearLoop", "Mode", "LoopModel", "NotLinearisable"]


class NotLinearisable(ValueError):
    """The loop has a part this model cannot linearise (the message says which)."""


@dataclass(frozen=True, eq=False)
class LoopParameters:
    """The components' own parameter objects of one VES loop, and its rates.

    Attributes
    ----------
    servo : ServoParams
        The actuators' leg loops (its ``sample_period_s`` is the tick of everything below).
    geometry : StewartGeometry
        The actuators' platform.
    controller : ControllerParams
        In admittance mode.
    sensor : SensorParams
    robot : RobotParams
        The robot and plates on the sensor.
    controller_ticks, robot_ticks, sensor_ticks : int
        Each instance's step in servo ticks (the actuators step every tick).
    operating_pose : ndarray (6,) or None
        The pose linearised about; None: the geometry's home pose (the admittance's rest).
    """

    servo: ServoParams
    geometry: object
    controller: ControllerParams
    sensor: object
    robot: RobotParams
    controller_ticks: int
    robot_ticks: int = 1
    sensor_ticks: int = 1
    operating_pose: np.ndarray | None = None

    def __post_init__(self):
        if self.controller.mode != "admittance":
            raise NotLinearisable(f"the controller is in {self.controller.mode!r} mode: the loop is "
                                  "closed only in admittance mode")
        for name in ("controller_ticks", "robot_ticks", "sensor_ticks"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise NotLinearisable(f"{name} must be a whole number of servo ticks >= 1, got {v!r}")
        pose = np.asarray(self.geometry.home_pose if self.operating_pose is None else self.operating_pose, float)
        object.__setattr__(self, "operating_pose", pose)
        h = self.servo.sample_period_s
        if not math.isclose(self.controller.period_s, self.controller_ticks * h, rel_tol=1e-9):
            raise NotLinearisable(f"the controller's period {self.controller.period_s} s is not "
                                  f"{self.controller_ticks} servo ticks of {h} s")

    @property
    def tick_s(self) -> float:
        return self.servo.sample_period_s

    @property
    def period_ticks(self) -> int:
        """Ticks of the loop's period: lcm of the decimations and the PD cycle."""
        return math.lcm(self.servo.samples_per_update, self.controller_ticks, self.robot_ticks, self.sensor_ticks)


@dataclass(frozen=True)
class Mode:
    """One Floquet mode of the loop."""

    multiplier: complex       #: eigenvalue of the monodromy matrix (per period)
    growth_per_s: float       #: ln|multiplier| / period
    frequency_hz: float       #: of the oscillation, below the control rate's Nyquist frequency


@dataclass(frozen=True, eq=False)
class LinearLoop:
    """The loop lifted to the control rate: X_{j+1} = maps[j mod N] X_j at control ticks.

    Attributes
    ----------
    maps : list of ndarray
        One per control period of the loop's period (N = period_ticks / controller_ticks).
    layout : dict
        Slices of the state X: ``"chain"`` (the six legs' chains, state-major), ``"model"``
        (the admittance state s), ``"pose"`` (the command pose in force, deviation from the
        operating pose), ``"twist_dot"`` and ``"felt"`` (with compensations).
    period_s : float
        The loop's period.
    control_period_s : float
    direction : str
    """

    maps: list
    layout: dict
    period_s: float
    control_period_s: float
    direction: str
    chain_rest: np.ndarray = field(repr=False)       #: one leg's chain at rest per unit command
    pose_to_legs: np.ndarray = field(repr=False)     #: J_pose
    admittance: object = field(repr=False)           #: AdmittanceParams in use
    E: np.ndarray = field(repr=False)
    lead: tuple | None = field(default=None, repr=False)   #: (a1, a2, J_twist, E_rates) with the lead
    pose_rest: np.ndarray | None = field(default=None, repr=False)   #: the prediction's filter at rest per unit pose

    @property
    def n(self) -> int:
        return self.maps[0].shape[0]

    def monodromy(self) -> np.ndarray:
        M = self.maps[0]
        for L in self.maps[1:]:
            M = L @ M
        return M

    @cached_property
    def multipliers(self) -> np.ndarray:
        """The monodromy's eigenvalues (computed once)."""
        return eigvals(self.monodromy(), check_finite=False)

    def modes(self) -> list[Mode]:
        """Every Floquet mode, least stable first."""
        lam, V = np.linalg.eig(self.monodromy())
        order = np.argsort(-np.abs(lam))
        return [self._mode(lam[i], V[:, i]) for i in order]

    def least_stable(self) -> Mode:
        """The mode of largest |multiplier| (of two conjugates, the one of positive frequency);
        its eigenvector by inverse iteration (a full eigendecomposition costs many times more)."""
        lam = self.multipliers
        i = int(np.argmax(np.abs(lam) + 1e-12 * (lam.imag >= 0)))
        M = self.monodromy()
        shift = lam[i] * (1.0 + 1e-9) + 1e-12
        A = M - shift * np.eye(M.shape[0])
        v = np.ones(M.shape[0], dtype=complex)
        for _ in range(3):
            v = np.linalg.solve(A, v)
            v /= np.linalg.norm(v)
        return self._mode(lam[i], v)

    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.multipliers)))

    def growth_rate(self) -> float:
        """ln(rho) / period, per second."""
        rho = self.spectral_radius()
        return math.log(rho) / self.period_s if rho > 0 else -math.inf

    def _mode(self, lam: complex, v: np.ndarray) -> Mode:
        """The frequency of a multiplier is known from it only modulo 1/period; the branch is
        the one whose rotation per control period matches how the eigenvector turns over the
        first control period (unique below the control rate's Nyquist frequency)."""
        rho = abs(lam)
        growth = math.log(rho) / self.period_s if rho > 0 else -math.inf
        N = len(self.maps)
        theta = cmath.phase(lam)
        v1 = self.maps[0] @ v
        turn = cmath.phase(np.vdot(v, v1)) if np.vdot(v, v) != 0 else 0.0
        candidates = [(theta + 2 * math.pi * k) / N for k in range(-N, N + 1)]
        candidates = [c for c in candidates if -math.pi < c <= math.pi] or [theta / N]
        per_step = min(candidates, key=lambda c: abs(cmath.phase(cmath.exp(1j * (c - turn)))))
        return Mode(complex(lam), growth, abs(per_step) / (2 * math.pi * self.control_period_s))

    def initial_state(self, x0=None, xd0=None) -> np.ndarray:
        """The state of a run released at rest from the admittance's (x0, xd0) (deviations
        from the operating pose): the model at (x0, xd0), the legs, robot and sensor at rest
        holding the command pose x0, the command's acceleration under zero wrench."""
        X = np.zeros(self.n)
        x0 = np.zeros(6) if x0 is None else np.asarray(x0, float)
        xd0 = np.zeros(6) if xd0 is None else np.asarray(xd0, float)
        a = self.admittance
        if (np.any(x0) or np.any(xd0)) and a.lift is None:
            raise ValueError("the admittance's modes do not determine a state for a displacement (more modes "
                             "than coordinates)")
        s0 = a.lift @ np.concatenate([x0, xd0]) if np.any(x0) or np.any(xd0) else np.zeros(a.n_states)
        legs = self.pose_to_legs @ (a.Cx @ s0)
        X[self.layout["model"]] = s0
        X[self.layout["pose"]] = a.Cx @ s0
        if "twist_dot" in self.layout:
            X[self.layout["twist_dot"]] = self.E @ (a.Ca @ s0)
        if self.lead is not None:
            # the controller starts the lead's low-pass at the initial leg accelerations
            a1, a2, J_twist, E_rates = self.lead
            X[self.layout["twist"]] = E_rates @ (a.Cv @ s0)
            X[self.layout["lead"]] = J_twist @ X[self.layout["twist_dot"]]
            legs = legs + a1 * (J_twist @ X[self.layout["twist"]]) + a2 * X[self.layout["lead"]]
        if self.pose_rest is not None:
            X[self.layout["pose_filter"]] = np.outer(self.pose_rest, a.Cx @ s0).ravel()
        X[self.layout["chain"]] = np.kron(self.chain_rest, legs)
        return X

    def simulate(self, X0: np.ndarray, steps: int) -> np.ndarray:
        """The command pose in force (deviation) at control ticks 0 .. steps, (steps + 1, 6)."""
        X = np.asarray(X0, float).copy()
        out = [X[self.layout["pose"]].copy()]
        for j in range(steps):
            X = self.maps[j % len(self.maps)] @ X
            out.append(X[self.layout["pose"]].copy())
        return np.array(out)


def _filter_of(params):
    return sensor_core.sensor_filter(params.sensor, params.sensor_ticks * params.tick_s)


@dataclass(frozen=True, eq=False)
class _Chain:
    """One leg's chain (leg loop, robot sample, sensor filters) lifted over each control
    period of the loop's period: chain(t_{j+1}) = Phi[j] chain(t_j) + Psi[j] c."""

    Phi: list
    Psi: list
    Z: np.ndarray          #: (3, n) what the controller reads: filtered length, rate, acceleration
    rest: np.ndarray       #: the chain at rest per unit command (at tick 0's phase)
    n: int


def _chain(legs: LegLoop, filt, robot_ticks: int, sensor_ticks: int, controller_ticks: int,
           period_ticks: int) -> _Chain:
    nL, ns = legs.n, filt.n_states
    dr, ds = robot_ticks, sensor_ticks
    # layout: legs | robot's sample D (3) | its published copy (dr > 1) | sensor filters 3 x ns
    # | their published outputs (ds > 1)
    iD = nL
    iDp = iD + 3
    iS = iDp + (3 if dr > 1 else 0)
    iZ = iS + 3 * ns
    n = iZ + (3 if ds > 1 else 0)
    Y = np.array([legs.out["length"], legs.out["velocity"], legs.out["acceleration"]])   # (3, nL)
    A_s, B_s, C_s = filt.A, filt.B[:, 0], filt.C[0]

    def tick(k: int):
        A, B = np.zeros((n, n)), np.zeros(n)
        p = k % legs.period
        A[:nL, :nL], B[:nL] = legs.A[p], legs.B[p]
        # the robot samples the legs' published outputs at its due ticks
        D_new = np.zeros((3, n))
        if k % dr == 0:
            D_new[:, :nL] = Y
        else:
            D_new[:, iD:iD + 3] = np.eye(3)
        A[iD:iD + 3] = D_new
        published_robot = np.zeros((3, n))
        if dr == 1:
            published_robot[:, iD:iD + 3] = np.eye(3)
        else:
            published_robot[:, iDp:iDp + 3] = np.eye(3)
            A[iDp:iDp + 3] = D_new if (k + 1) % dr == 0 else np.eye(n)[iDp:iDp + 3]
        for x in range(3):
            rows = slice(iS + x * ns, iS + (x + 1) * ns)
            if k % ds == 0:
                A[rows, rows] = A_s
                A[rows] += np.outer(B_s, published_robot[x])
            else:
                A[rows, rows] = np.eye(ns)
            if ds > 1:
                A[iZ + x] = C_s @ A[rows] if (k + 1) % ds == 0 else np.eye(n)[iZ + x]
        return A, B

    Z = np.zeros((3, n))
    for x in range(3):
        if ds == 1:
            Z[x, iS + x * ns:iS + (x + 1) * ns] = C_s
        else:
            Z[x, iZ + x] = 1.0
    Phi, Psi = [], []
    ticks = [tick(k) for k in range(period_ticks)]
    for j in range(period_ticks // controller_ticks):
        P, Q = np.eye(n), np.zeros(n)
        for k in range(j * controller_ticks, (j + 1) * controller_ticks):
            A, B = ticks[k]
            P, Q = A @ P, A @ Q + B
        Phi.append(P)
        Psi.append(Q)
    T, U = np.eye(n), np.zeros(n)
    for A, B in ticks:
        T, U = A @ T, A @ U + B
    rest = np.linalg.solve(np.eye(n) - T, U)
    return _Chain(Phi, Psi, Z, rest, n)


def analysed_lead(c: ControllerParams, servo: ServoParams) -> ld.LeadParams | None:
    """The lead the loop is analysed with: the controller's, or with the lead adapted
    (:mod:`..controller.identify`) the one its estimate converges to on these legs (their own
    loop gains, the lag it measures read through the lead's model, times the tuning). The
    identifier's dynamics are not in the model: it forgets over seconds, slower than the
    modes, so the loop is analysed at its end point, where a run settles once its legs have
    moved enough; before that the lead is the model's, whose verdict the analysis without
    adaptation gives."""
    if c.lead is None or c.identify is None:
        return c.lead
    extend, retract = idf.converged_gains(c.identify, [loop_gain_per_s(servo, d) for d in idf.DIRECTIONS])
    return dataclasses.replace(c.lead, gain_extend_per_s=extend, gain_retract_per_s=retract)


def analysed_responses(c: ControllerParams, servo: ServoParams) -> tuple:
    """(the estimate's filter, the prediction's) the loop is analysed with: the controller's, or
    with the lead adapted, the ones rebuilt at the mean of the gains :func:`analysed_lead`
    converges to (:func:`..controller.measurement.adapted_response`: the estimate and the
    prediction follow the identified gains as the lead does; within its rebuild fraction of
    them, which the analysis leaves out)."""
    f = c.platform_response if c.estimates_felt_acceleration else None
    if c.leg_response is None:
        return f, c.pose_response
    lead = analysed_lead(c, servo)
    felt, pose = c.leg_response.filters(0.5 * (lead.gain_extend_per_s + lead.gain_retract_per_s))
    return (felt if f is not None else None), pose


def _lead_coefficients(lead: ld.LeadParams, analysis: str) -> tuple[float, float]:
    """The lead's (a1, a2) for a valve gain analysed. The controller switches them with the
    sign of the leg's commanded rate; in an oscillation their describing function is the
    mean of the two, as the valve's (a1 multiplies the rate; a2 the acceleration, a quarter
    cycle from the rate, whose product with itself weighs both halves of the rate's cycle
    alike and whose product with the rate integrates to zero over each half, so the
    switching adds no quadrature term)."""
    if analysis == SWITCHING:
        pairs = [ld.coefficients(lead, lead.gain(d)) for d in DIRECTIONS]
        return tuple(0.5 * (x + y) for x, y in zip(*pairs))
    return ld.coefficients(lead, lead.gain(analysis))


class LoopModel:
    """The linear model of one loop: the parts that do not depend on the instant or the
    scale are built once (the chains of each valve direction, the Jacobians of the
    platform, the controller's rotation of the measured wrench)."""

    def __init__(self, params: LoopParameters):
        self.params = p = params
        c = p.controller
        if c.admittance is None:
            raise NotLinearisable("the controller has no admittance model")
        self._chains: dict[str, _Chain] = {}
        self.J_pose, self.J_twist = lin.stewart_jacobians(p.geometry, p.operating_pose)
        self.E = lin.pose_accel_to_twist_dot(p.operating_pose)
        self.E_rates = lin.pose_rates_to_twist(p.operating_pose)
        # the controller's C_proc against the sensor's own matrix: identity when both read
        # one sensor file
        self.P = c.force.C_proc @ sensor_core.s_proc(p.sensor)
        self.filter = _filter_of(p)
        if abs(self.filter.D[0, 0]) > 0.0:
            raise NotLinearisable("the sensor filter has a direct feedthrough")

    def chain(self, direction: str) -> _Chain:
        if direction not in self._chains:
            p = self.params
            self._chains[direction] = _chain(leg_loop(p.servo, direction), self.filter, p.robot_ticks,
                                             p.sensor_ticks, p.controller_ticks, p.period_ticks)
        return self._chains[direction]

    def joint_angles(self, t: float):
        """The controller's view of the robot's joints at t (its gravity compensation's input)."""
        c = self.params.controller
        if c.gravity.robot is None:
            return None
        q, _, _ = evaluate_floats(self.params.robot.trajectory, t)
        return np.asarray(q, dtype=float)[:c.gravity.n_joints]

    def payload_terms(self, t: float) -> dict:
        """The payload's Jacobians at instant t (scale 1): the robot's G, the controller's T,
        L_g and the compensations' K_f."""
        p = self.params
        pose = p.operating_pose
        G = lin.robot_wrench_jacobians(p.robot, t, pose)
        q = self.joint_angles(t)
        W_S = self.P @ outputs_at(p.robot, t, pose, np.zeros(6), np.zeros(6)).wrench_sensor
        T, L_g = lin.controller_wrench_jacobians(p.controller.force, p.controller.gravity, q, pose, W_S)
        K_f = lin.compensation_jacobian(p.controller, q, pose)
        return dict(G=G, T=T, L_g=L_g, K_f=K_f, q=q)

    def modal_mass(self, t: float, scale: float = 1.0) -> np.ndarray | None:
        """With ``compensate_robot``, the admittance's augmented modal mass A = I + Phi^T M_rb Phi
        of the robot (scaled) at its joint angles at t (report eq 3.12); else None."""
        c = self.params.controller
        if not c.compensate_robot:
            return None
        mass, com, inertia = robot_rigid_body(c.gravity.robot, self.joint_angles(t), c.gravity.mounting.flange_origin_P)
        return augmented_modal_mass(c.admittance.Phi, (scale * mass, com, scale * np.asarray(inertia)))

    def admittance(self, t: float, scale: float = 1.0):
        """The controller's discretised admittance at t: with ``compensate_robot`` the one of
        the augmented modal mass of the robot (scaled) at its joint angles then."""
        c = self.params.controller
        A = self.modal_mass(t, scale)
        return c.admittance if A is None else adm.with_modal_mass(c.admittance, A)

    def fed_back_inertia(self, terms: dict) -> np.ndarray:
        """M1 (6, 6): the payload's spatial inertia about the {P} origin as the admittance gets
        it back through the measured wrench (-T P G_twist_dot), less what the compensations add
        back (K_f), at scale 1."""
        return -terms["T"] @ self.P @ terms["G"][2] - terms["K_f"]

    def loop(self, direction: str, t: float = 0.0, scale: float = 1.0, terms: dict | None = None) -> LinearLoop:
        """The loop with the valve gain of ``direction``, the robot at instant t, the payload's
        mass properties times ``scale``."""
        if direction not in ANALYSES:
            raise ValueError(f"the valve gain analysed must be one of {ANALYSES}, got {direction!r}")
        p = self.params
        c = p.controller
        ch = self.chain(direction)
        terms = terms or self.payload_terms(t)
        a = self.admittance(t, scale)
        G_pose, G_twist, G_twist_dot = terms["G"]
        Jp_inv, Jt_inv = np.linalg.inv(self.J_pose), np.linalg.inv(self.J_twist)
        T, L_g, K_f = terms["T"], scale * terms["L_g"], scale * terms["K_f"]
        H = [scale * T @ self.P @ G @ Jinv for G, Jinv in ((G_pose, Jp_inv), (G_twist, Jt_inv), (G_twist_dot, Jt_inv))]
        I6 = np.eye(6)
        comp = c.estimates_felt_acceleration
        f, pf = analysed_responses(c, p.servo)
        lead = analysed_lead(c, p.servo)
        nxi, ns = 6 * ch.n, a.n_states
        layout = {"chain": slice(0, nxi), "model": slice(nxi, nxi + ns), "pose": slice(nxi + ns, nxi + ns + 6)}
        n = nxi + ns + 6

        def block(name, size):
            nonlocal n
            layout[name] = slice(n, n + size)
            n += size

        if comp or lead is not None:
            block("twist_dot", 6)
        if comp:
            block("felt", 6 * f.n_states)
        if lead is not None:
            block("twist", 6)
            block("lead", 6)
        if pf is not None:
            block("pose_filter", 6 * pf.n_states)
        # the dynamic wrench at a control tick as a row block over the state
        W = np.zeros((6, n))
        for x in range(3):
            W[:, layout["chain"]] += H[x] @ np.kron(ch.Z[x][None, :], I6)
        if pf is None:
            W[:, layout["pose"]] += L_g
        else:        # the wrenches rotated with the predicted pose
            W[:, layout["pose_filter"]] += L_g @ np.kron(pf.C, I6)
        if comp:
            W[:, layout["felt"]] += K_f @ np.kron(f.C, I6)
        S = np.zeros((ns, n))
        S[:, layout["model"]] = a.phi
        S += a.Gamma @ W
        # the legs' commands in force over a control period, as a row block over the state
        command = np.zeros((6, n))
        command[:, layout["pose"]] = self.J_pose
        lead_terms = None
        if lead is not None:
            a1, a2 = _lead_coefficients(lead, direction)
            alpha = ld.filter_gain(lead)
            command[:, layout["twist"]] = a1 * self.J_twist
            command[:, layout["lead"]] = a2 * I6
            lead_terms = (a1, a2, self.J_twist, self.E_rates)
        twist_dot = self.E @ (a.Ca @ S + a.Da @ W)
        maps = []
        for j in range(len(ch.Phi)):
            L = np.zeros((n, n))
            L[layout["chain"], layout["chain"]] = np.kron(ch.Phi[j], I6)
            L[layout["chain"]] += np.kron(ch.Psi[j][:, None], command)
            L[layout["model"]] = S
            L[layout["pose"]] = a.Cx @ S
            if "twist_dot" in layout:
                L[layout["twist_dot"]] = twist_dot
            if comp:
                L[layout["felt"], layout["felt"]] = np.kron(f.A, I6)
                L[layout["felt"], layout["twist_dot"]] = np.kron(f.B, I6)
            if lead is not None:
                L[layout["twist"]] = self.E_rates @ (a.Cv @ S)
                L[layout["lead"]] = (1.0 - alpha) * self.J_twist @ twist_dot
                L[layout["lead"], layout["lead"]] += alpha * I6
            if pf is not None:
                L[layout["pose_filter"], layout["pose_filter"]] = np.kron(pf.A, I6)
                L[layout["pose_filter"], layout["pose"]] = np.kron(pf.B, I6)
            maps.append(L)
        pose_rest = None if pf is None else np.linalg.solve(np.eye(pf.n_states) - pf.A, pf.B[:, 0])
        return LinearLoop(maps, layout, p.period_ticks * p.tick_s, c.period_s, direction,
                          ch.rest, self.J_pose, a, self.E, lead_terms, pose_rest)

    def critical_scale(self, direction: str, t: float = 0.0, upper: float = 1e4, rel_tol: float = 1e-3,
                       terms: dict | None = None, at_one: float | None = None) -> float:
        """The payload scale at which the loop's spectral radius reaches 1: the root of
        ln rho(scale) (smooth, rising with the fed-back inertia over the range searched) by
        Brent's method once bracketed; ``inf`` when it stays stable up to ``upper``, 0 when it
        is unstable without payload. ``at_one``: the spectral radius at scale 1 if known."""
        terms = terms or self.payload_terms(t)

        def log_radius(s):
            return math.log(self.loop(direction, t, s, terms).spectral_radius())

        if log_radius(0.0) > 0.0:
            return 0.0
        lo, hi = 0.0, 1.0
        f_hi = log_radius(hi) if at_one is None else math.log(at_one)
        while f_hi <= 0.0:
            lo, hi = hi, hi * 4.0
            if hi > upper:
                return math.inf
            f_hi = log_radius(hi)
        from scipy.optimize import brentq   # only a margin's search needs it (0.3 s to import)
        return float(brentq(log_radius, lo, hi, rtol=rel_tol, xtol=rel_tol * lo if lo > 0 else 1e-6))
