"""The robot on the VES: joint trajectory, Newton-Euler on the moving platform, plates.

Report 2.1 ("Robot Statics and Dynamics" block of fig 2.2): "computes the wrench exerted
on the force sensor due to the motion of the robot and the mobile base, and the effects
due to gravity". Per call:

1. joint state q, qd, qdd from the trajectory at time t (:mod:`.trajectory`);
2. flange motion: the robot's mounting flange {F} is rigidly fixed to the platform frame
   {P} at ``mounting.flange_origin_P`` with axes parallel to {P} (``stewart/mounting``),
   so omega_F = omega, omega_dot_F = omega_dot and the flange origin accelerates as
   a_F = a_P + omega_dot x r + omega x (omega x r), r = R_IP r_F;
3. Newton-Euler on the moving base (:func:`.dynamics.newton_euler`, report appendix A):
   joint torques and the robot's wrench on its flange;
4. the robot adapter plate and the sensor top plate, rigid bodies moving with {P}
   (report C, Force Measurement: the sensor "reads the entire wrench ... which includes
   the robot static and dynamic wrench, the mass of the force sensor top plate, and the
   robot adapter plate"): their weight and inertial wrench are added;
5. the sum is moved to the {S} origin and expressed in {S} ({S} = {P} rotated 180 deg
   about x_P plus a translation, report C; a resting weight reads +Fz).

Everything is computed in the axes of {P} (= the axes of {F}); the platform pose enters
only through its orientation (gravity's direction) and the twist and twist derivative
(DESIGN 5: linear then angular, in {I}, omega the angular-velocity vector; the linear
part of the twist derivative is the acceleration of the {P} origin). Gravity is 9.81
m/s^2 along -Z of {I} or off. Wrenches change moment point and axes only through
:func:`..frames.shift_wrench_tuple` and :func:`..frames.rotate_wrench_tuple`; every
static wrench is :func:`.dynamics.gravity_wrench` (report B.4).

Calling convention (docs/CONVENTIONS.md): :func:`initial_state` and :func:`step`. The
robot's joint motion is a prescribed function of time (report 2.1: the robot control
block computes each joint's angle, rate and acceleration at every time step) and
everything else is an algebraic function of the inputs at that instant
(:func:`outputs_at`), so :class:`RobotState` holds only the time its outputs are valid
at. A step from t to t + h takes the start time t in its inputs (with the base motion
sampled at t) and evaluates the robot at t + h, computed once from t and h: time is
never accumulated.

Cost: the plates are precomputed as one rigid body in :class:`RobotParams`, and the
per-call work (Newton-Euler, the mass properties, the plates) runs on plain floats
(:mod:`..vec3`); ``analysis/robot_cost.py`` and ``benchmarks/`` measure it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..frames import rotate_wrench_tuple, rotation_xyz, shift_wrench_tuple
from ..stewart.mounting import Mounting, load_mounting
from ..vec3 import as_tuple, as_tuple33, cross, mat_t_vec, mat_vec, point_acceleration
from .dynamics import STANDARD_GRAVITY, gravity_wrench, newton_euler
from .model import RobotModel, inertia_to_vector, load_robot, mass_properties
from .trajectory import JointTrajectory, evaluate, hold, make_trajectory

__all__ = ["RobotParams", "RobotInputs", "RobotState", "RobotOutputs", "make_params",
           "initial_state", "step", "outputs_at"]


def _scaled_plate(body, mass, name):
    """A mounting plate with its mass replaced; box inertia scales with the mass."""
    if mass is None:
        return body.mass_kg, np.asarray(body.inertia_P, dtype=float)
    mass = float(mass)
    if not (math.isfinite(mass) and mass >= 0.0):
        raise ValueError(f"{name}_mass_kg must be finite and >= 0, got {mass!r}")
    if body.mass_kg > 0.0:
        return mass, np.asarray(body.inertia_P, dtype=float) * (mass / body.mass_kg)
    if mass > 0.0:
        raise ValueError(f"{name}: the mounting file gives zero mass, so its inertia cannot "
                         f"be scaled to {mass} kg; set the mass in the mounting file")
    return 0.0, np.zeros((3, 3))


@dataclass(frozen=True, eq=False)
class RobotParams:
    """Parameters of the robot core (SI units).

    Attributes
    ----------
    model : RobotModel
        Robot data file (report tables 2.1 / 2.2; :func:`.model.load_robot`).
    trajectory : JointTrajectory
        One motion per joint (report 3 quintic paths; :func:`.trajectory.make_trajectory`),
        checked against the model's joint limits.
    mounting : Mounting
        Sensor frame, plates and flange (``components/stewart/mounting.toml``).
    top_plate_mass_kg : float or None
        Sensor top plate mass, kg; None: the mounting file's (assumption there). Its
        inertia scales with the mass (uniform box of the file's size).
    adapter_plate_mass_kg : float or None
        Robot adapter plate mass, kg (report 2.1: uniform plate); None: the file's.
    gravity : bool
        9.81 m/s^2 along -Z of {I} (DESIGN 5) when True; no gravity when False (and
        then ``wrench_static`` is zero too, DESIGN 9).
    """

    # report tables 2.1 / 2.2 via the robot's data file (DESIGN 9: one source)
    model: RobotModel
    # report 3: quintic joint paths (or hold / ramp / sine), within the joint limits
    trajectory: JointTrajectory
    # components/stewart/mounting.toml: sensor frame, plates, flange (assumptions there)
    mounting: Mounting = field(default_factory=load_mounting)
    # None: mounting.toml's sensor top plate mass (assumption there, 10 kg)
    top_plate_mass_kg: float | None = None
    # None: mounting.toml's adapter plate mass (assumption there, 16.9 kg)
    adapter_plate_mass_kg: float | None = None
    # DESIGN 5: 9.81 m/s^2 along -Z of {I}; False switches gravity off everywhere
    gravity: bool = True
    # Precomputed (plain floats, see dynamics.py on cost).
    _plates: tuple = field(init=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.model, RobotModel):
            raise TypeError(f"model must be a RobotModel, got {type(self.model).__name__}")
        if not isinstance(self.trajectory, JointTrajectory) or self.trajectory.n != self.model.n:
            raise ValueError(f"trajectory must be a JointTrajectory for the {self.model.n} "
                             f"joints of {self.model.name}")
        if not isinstance(self.gravity, (bool, np.bool_)):
            raise TypeError(f"gravity must be True or False, got {self.gravity!r}")
        mt = self.mounting
        m1, I1 = _scaled_plate(mt.top_plate, self.top_plate_mass_kg, "top_plate")
        m2, I2 = _scaled_plate(mt.adapter_plate, self.adapter_plate_mass_kg, "adapter_plate")
        c1 = np.asarray(mt.top_plate.centre_P, dtype=float)
        c2 = np.asarray(mt.adapter_plate.centre_P, dtype=float)
        # The two plates move as one rigid body with {P}: combine them once.
        m = m1 + m2
        c = (m1 * c1 + m2 * c2) / m if m > 0 else np.zeros(3)
        inertia = I1 + I2
        for mi, ci in ((m1, c1), (m2, c2)):
            r = ci - c
            inertia = inertia + mi * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
        s = np.asarray(mt.sensor_origin_P, dtype=float)
        r_f = np.asarray(mt.flange_origin_P, dtype=float)
        R_SP = np.asarray(mt.R_PS, dtype=float).T
        object.__setattr__(self, "_plates", (
            float(m), as_tuple(c), as_tuple33(inertia), as_tuple(r_f), as_tuple(r_f - s),
            as_tuple(c - s), as_tuple33(R_SP),
        ))

    @property
    def plate_masses_kg(self) -> tuple[float, float]:
        """(top plate, adapter plate) masses in use, kg."""
        mt = self.mounting
        return (_scaled_plate(mt.top_plate, self.top_plate_mass_kg, "top_plate")[0],
                _scaled_plate(mt.adapter_plate, self.adapter_plate_mass_kg, "adapter_plate")[0])


def make_params(robot="puma560", motions=None, mounting=None, *, gravity=True,
                top_plate_mass_kg=None, adapter_plate_mass_kg=None) -> RobotParams:
    """Convenience constructor.

    Parameters
    ----------
    robot : str, Path or RobotModel
        Built-in name ("puma560", "doss"), data file path or a loaded model.
    motions : sequence of JointMotion or float, length n, optional
        Default: every joint held at 0.
    mounting : Mounting, str or Path, optional
        Default: the built-in mounting file.
    gravity, top_plate_mass_kg, adapter_plate_mass_kg
        As :class:`RobotParams`.
    """
    model = robot if isinstance(robot, RobotModel) else load_robot(robot)
    if motions is None:
        motions = [hold(0.0)] * model.n
    if mounting is None or not isinstance(mounting, Mounting):
        mounting = load_mounting(mounting)
    return RobotParams(model=model, trajectory=make_trajectory(model, motions),
                       mounting=mounting, top_plate_mass_kg=top_plate_mass_kg,
                       adapter_plate_mass_kg=adapter_plate_mass_kg, gravity=bool(gravity))


class RobotInputs(NamedTuple):
    """Inputs of a step (or of the initial state), sampled at its start time.

    Attributes
    ----------
    time_s : float
        Start time t of the step (the time of the initial state), s.
    base_pose : array_like, (6,)
        (x, y, z, alpha, beta, gamma) of {P} in {I}, m and rad; R = Rz Ry Rx.
    base_twist : array_like, (6,)
        (v, omega) of {P} in {I}: velocity of its origin (m/s) and angular velocity
        vector (rad/s), both in {I}.
    base_twist_dot : array_like, (6,)
        (a, omega_dot): acceleration of the {P} origin (m/s^2) and angular acceleration
        (rad/s^2), both in {I}.
    """

    time_s: float
    base_pose: np.ndarray
    base_twist: np.ndarray
    base_twist_dot: np.ndarray


@dataclass(frozen=True)
class RobotState:
    """State of the robot core: only the time its outputs are valid at (module doc).

    Attributes
    ----------
    time_s : float
        s; t + h after a step from t, computed once from the inputs' start time.
    """

    time_s: float


@dataclass(frozen=True, eq=False)
class RobotOutputs:
    """Outputs of the robot core (DESIGN 5 robot FMU outputs).

    Attributes
    ----------
    wrench_sensor : ndarray, (6,)
        Force (N) and moment (N m) the robot and the two plates above the load cells
        exert on the load cells, moment about the {S} origin, expressed in {S}.
    wrench_base : ndarray, (6,)
        The robot's wrench on its mounting flange, about the flange origin, in {F}.
    wrench_static : ndarray, (6,)
        As ``wrench_sensor`` with gravity only: same q and platform orientation,
        everything at rest (report appendix B, eq (B.4)); zero without gravity.
    q, qd, qdd : ndarray, (n,)
        Joint state, rad, rad/s, rad/s^2.
    tau : ndarray, (n,)
        Joint torques, N m.
    mass : float
        Robot mass (links 0..n and payload), kg.
    com : ndarray, (3,)
        Robot centre of mass in {F}, m.
    inertia : ndarray, (6,)
        (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the centre of mass, axes of {F}, kg m^2
        (tensor elements).
    """

    wrench_sensor: np.ndarray
    wrench_base: np.ndarray
    wrench_static: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray


def _vec6(name, v):
    a = np.asarray(v, dtype=float)
    if a.shape != (6,):
        raise ValueError(f"{name} must have shape (6,), got {a.shape}")
    return a


def initial_state(params: RobotParams, inputs: RobotInputs) -> tuple[RobotState, RobotOutputs]:
    """The robot at the initial time, on the platform in the initial motion state.

    Parameters
    ----------
    params : RobotParams
    inputs : RobotInputs
        ``time_s`` the initial time, s, and the initial base motion.

    Returns
    -------
    state : RobotState
    outputs : RobotOutputs
        At ``inputs.time_s``.
    """
    out = outputs_at(params, inputs.time_s, inputs.base_pose, inputs.base_twist, inputs.base_twist_dot)
    return RobotState(inputs.time_s), out


def step(params: RobotParams, state: RobotState, inputs: RobotInputs,
         h: float) -> tuple[RobotState, RobotOutputs]:
    """One step from t = ``inputs.time_s`` to t + h.

    Parameters
    ----------
    params : RobotParams
    state : RobotState
        State at t (its time is not read: the inputs carry t, so time never accumulates).
    inputs : RobotInputs
        Start time t and the base motion sampled at t, held over the step.
    h : float
        Step, s.

    Returns
    -------
    state : RobotState
        At t + h.
    outputs : RobotOutputs
        The joint state at t + h on the base motion sampled at t.
    """
    t1 = inputs.time_s + h
    out = outputs_at(params, t1, inputs.base_pose, inputs.base_twist, inputs.base_twist_dot)
    return RobotState(t1), out


def outputs_at(params: RobotParams, t: float, platform_pose, twist, twist_dot) -> RobotOutputs:
    """The robot's outputs at time t on the platform in the given motion state.

    The building block of :func:`initial_state` and :func:`step` (and of the monolithic
    reference, which evaluates the robot at any base motion).

    Parameters
    ----------
    params : RobotParams
    t : float
        Trajectory time, s.
    platform_pose : array_like, (6,)
        (x, y, z, alpha, beta, gamma) of {P} in {I}, m and rad; R = Rz Ry Rx.
    twist : array_like, (6,)
        (v, omega) of {P} in {I}, m/s and rad/s.
    twist_dot : array_like, (6,)
        (a, omega_dot) of {P} in {I}, m/s^2 and rad/s^2.

    Returns
    -------
    RobotOutputs
    """
    pose = _vec6("platform_pose", platform_pose)
    tw = _vec6("twist", twist)
    twd = _vec6("twist_dot", twist_dot)
    mplate, cplate, Iplate, r_f, r_fs, r_cs, R_SP = params._plates
    R = as_tuple33(rotation_xyz(pose[3:6]))         # {P} -> {I}
    # Everything in {P} axes (= {F} axes).
    w = mat_t_vec(R, as_tuple(tw[3:6]))
    dw = mat_t_vec(R, as_tuple(twd[3:6]))
    aP = mat_t_vec(R, as_tuple(twd[0:3]))
    g = mat_t_vec(R, (0.0, 0.0, -STANDARD_GRAVITY)) if params.gravity else (0.0, 0.0, 0.0)

    q, qd, qdd = evaluate(params.trajectory, t)
    aF = point_acceleration(dw, w, r_f, aP)
    tau, wb = newton_euler(params.model, q, qd, qdd, w, dw, aF, g)

    # Plates (one rigid body with {P}): the force they exert on the load cells is
    # m (g - a_c); the moment about their centre is -(I dw + w x I w).
    ac = point_acceleration(dw, w, cplate, aP)
    Iw, Idw = mat_vec(Iplate, w), mat_vec(Iplate, dw)
    gy = cross(w, Iw)
    plates = (mplate * (g[0] - ac[0]), mplate * (g[1] - ac[1]), mplate * (g[2] - ac[2]),
              -(Idw[0] + gy[0]), -(Idw[1] + gy[1]), -(Idw[2] + gy[2]))
    # Both about the {S} origin (robot from the flange, plates from their centre), summed,
    # then in {S} axes.
    W1 = shift_wrench_tuple(wb.tolist(), r_fs)
    W2 = shift_wrench_tuple(plates, r_cs)
    ws = np.array(rotate_wrench_tuple(R_SP, [a + b for a, b in zip(W1, W2)]))

    # Static wrench, report appendix B eq (B.4) with the robot as one rigid body (report
    # C, Gravity Compensation: "the robot is assumed to be a rigid body"): its weight at
    # its centre of mass plus the plates' weight, about the {S} origin, in {S}.
    mass, com, inertia = mass_properties(params.model, q)
    W1 = shift_wrench_tuple(gravity_wrench(mass, as_tuple(com), g), r_fs)
    W2 = gravity_wrench(mplate, r_cs, g)
    wst = np.array(rotate_wrench_tuple(R_SP, [a + b for a, b in zip(W1, W2)]))

    return RobotOutputs(wrench_sensor=ws, wrench_base=wb, wrench_static=wst, q=q, qd=qd,
                        qdd=qdd, tau=tau, mass=mass, com=com,
                        inertia=inertia_to_vector(inertia))
