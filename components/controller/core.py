"""VES control software core: the modes of testPlatform.c (report 2.3).

Calling convention (docs/CONVENTIONS.md): :func:`initial_state` gives the state and
outputs at t = 0, and one call of :func:`step` is one pass of the control loop. Modes
(``ControllerParams.mode``):

``"trajectory"`` (report fig 2.13)
    trajectory generation (report C.8-C.10), inverse kinematics (report C.11-C.12),
    safety checks (report appendix C) and leg communication (report C.13).
``"admittance"`` (report fig 2.12)
    force measurement (report C.1, :mod:`.force`) -> gravity compensation (report
    appendix B, :mod:`.gravity`) -> admittance model driven by the dynamic wrench
    (report C.2-C.7, :mod:`.admittance`) -> command pose = home + x -> inverse
    kinematics -> safety checks -> leg commands, from the pose on exactly as in
    trajectory mode.
``"calibration"`` (report 2.3)
    the platform is held at the initial pose (default: home) while the A/D channels
    are sampled ``calibration_samples`` (100) times; then the mean (the bias a later
    run subtracts) and standard deviation per channel are published and
    ``calibration_done`` is set. The sensor must be unloaded (:mod:`.calibration`).
``"collection"`` (report 2.3, data collection)
    the platform is held at the initial pose; the measured (and the static and
    dynamic) wrench is published every step for recording.

With ``force`` parameters, trajectory mode measures and publishes the wrench too
(the Simulink model of report 2.3 records it in every run); without them the wrench
outputs are zero.

Timing (fixed by the project, DESIGN section 4)
------------------------------------------------
State ``n`` means the outputs valid from t_n = n h are in the state. A step from t_n
to t_{n+1} samples its inputs as they stood at t_n (measured leg counts, panic, A/D
counts, robot joint angles) and produces the outputs valid from t_{n+1}: the command
at t_{n+1}, its inverse kinematics, the safety checks and the leg commands, and the
wrenches measured from the inputs sampled at t_n.

Admittance timing: the model's input over [t_n, t_{n+1}) is the dynamic wrench
computed from the A/D counts and joint angles sampled at t_n, held over the step
(zero-order hold, report D.4, E); the model state at t_{n+1} follows from the exact
discretisation, s_{n+1} = phi s_n + Gamma W_n, and the command at t_{n+1} is
pose = home + x_{n+1}, pose rates xd_{n+1}, pose accelerations xdd_{n+1} (under the
held W_n, the left limit; the next wrench is not sampled yet). The initial state is
x0, xd0 (``admittance_x0``, ``admittance_xd0``; by default x0 = initial_pose - home,
zero unless an initial pose is given) with the initial acceleration under zero
wrench (nothing is sampled before t_0).

With ``compensate_robot`` (beyond the report, :mod:`.emulation`) the model's modal mass is
the augmented A(q) = I + Phi^T M_rb(q) Phi of the robot at the joint angles sampled at
t_n, frozen over the step (report ch. 3: the mass matrix "does not appreciably change
during a single simulation time step"), and the dynamic wrench gets the robot's inertial
wrench under the estimated felt acceleration added back. The discretisation in use is
state (it follows q): it is rebuilt at every step whose joint angles differ from those it
was built for (any difference, no threshold: the rebuild, one block exponential of size
3n, costs a small fraction of the control period, see benchmarks/, and a threshold would
be an error of its own to justify), and kept while the robot holds still. The initial
state is built for the initial joint angles.

Platform orientation for the frame rotations: the controller has no forward
kinematics (the real software never computes the actual pose), so the force
measurement and the gravity compensation of the step from t_n use the command pose
in force during that step (valid from t_n, computed by the previous step; the
initial command at the first step). The platform lags that command by the leg loops'
response, so the rotation is off by the tracking error (small-angle: a tilt error
of delta rotates the weight by delta rad into the horizontal axes).

The checks compare

* VELOCITY: the new |L_i| (t_{n+1}) with the previous one (t_n);
* POSITION_ERROR: the command active during the step (computed at the previous
  step, the counts sent, report C.13) with the legs measured at t_n;
* FLOW_LIMITS: the legs measured at t_n with those measured at t_{n-1} (skipped at
  the first step, which has no earlier measurement).

Time is n * h from the integer step counter, never an accumulated t += h; a step's h
must be the control period the parameters were built for.

Initial outputs (t = 0) are the command at 0 and its legs (trajectory: the trajectory
at 0; admittance: home + x0; calibration and collection: the initial pose); the
wrench outputs are those of the initial inputs' A/D counts (so a run at rest starts
consistent), zero without A/D counts. The initial pose must itself pass the
KINEMATICS, MOTION_LIMITS, ACTUATOR_LIMITS, JOINT_LIMITS and COLLIDE checks;
otherwise the controller starts tripped and commands the geometry's home pose (the
parked platform, which the geometry file guarantees to be safe: the only pose known
safe without a measurement), with zero velocity.

Trip: any tripped check latches for the rest of the run. The controller then
holds the platform: the leg commands stay at the last safe values, the command
pose is the last safe pose, the command velocity and acceleration are zero,
``safety_ok`` is False and ``safety_code`` the first tripped code (see
:mod:`.safety` for the order). Later steps run no checks; the code stays the one
that tripped first. The admittance model freezes at the last safe state (the
platform no longer moves, so integrating it would describe motion that does not
happen); the force measurement and the calibration sampling go on (they only read
the sensor).

Parameters are checked when :class:`ControllerParams` is built, before any step:
an unknown mode, admittance without a model or without force parameters,
collection without force parameters, a robot whose joint count the inputs cannot
match, force and gravity parameters from different mounting files.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field, replace

import numpy as np

from .. import frames
from ..stewart.servo_params import ServoParams
from ..arrays import freeze, read_only, shared_read_only
from ..stewart.geometry import StewartGeometry, load_geometry
from ..modal.structure import ModalSelection
from . import admittance as adm
from . import calibration as cal
from . import force as fm
from . import legs
from .emulation import (augmented_modal_mass, plates_compensation, plates_rigid_body, robot_compensation,
                        robot_rigid_body)
from .gravity import GravityParams, static_wrench_floats
from .safety import (
    SafetyCode,
    SafetyInputs,
    SafetyLimits,
    check,
    derive_limits,
    pose_quantities,
)
from .trajectory import TrajectoryParams, TrajectorySample, evaluate, ramp_steps

__all__ = [
    "MODES",
    "ControllerParams",
    "ControllerState",
    "ControllerInputs",
    "ControllerOutputs",
    "INITIAL_CHECKS",
    "initial_state",
    "outputs",
    "step",
]

#: Modes of testPlatform.c (report 2.3), all implemented.
MODES = ("trajectory", "admittance", "calibration", "collection")

#: Checks the initial command must pass (no inputs exist before the first step).
INITIAL_CHECKS = (
    SafetyCode.KINEMATICS,
    SafetyCode.MOTION_LIMITS,
    SafetyCode.ACTUATOR_LIMITS,
    SafetyCode.JOINT_LIMITS,
    SafetyCode.COLLIDE,
)

_ZERO6 = read_only(np.zeros(6))


def _opt_vec6(name: str, v) -> np.ndarray | None:
    if v is None:
        return None
    a = np.array(v, dtype=float).reshape(-1)
    if a.shape != (6,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 6 finite numbers (x, y, z, alpha, beta, gamma), got {a.tolist()}")
    return read_only(a)


def _same_mounting(force: fm.ForceParams, gravity: GravityParams) -> bool:
    m = gravity.mounting
    return bool(np.array_equal(force.R_PS, m.R_PS) and np.array_equal(force.sensor_origin_P, m.sensor_origin_P))


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of the controller core (SI units).

    Attributes
    ----------
    geometry : StewartGeometry
        Platform geometry, limits and transducer scale (the geometry file).
    period_s : float
        Control period h, s.
    trajectory : TrajectoryParams
        Ramp and sine (report C.8-C.10); trajectory mode.
    safety : SafetyLimits or None
        Limits not held in the geometry file (:func:`.safety.derive_limits`); None
        derives them for the default leg loops on ``geometry`` (Kp 8500).
    round_commands : bool
        Send whole counts (report C.13: the leg host receives integers).
    mode : str
        One of :data:`MODES`.
    initial_pose : ndarray (6,) or None
        Pose the trajectory starts from and the held pose of calibration and
        collection, m and rad; None means the geometry's home pose. In admittance
        mode it is home + x0 (see ``admittance_x0``). After construction always an
        array.
    admittance_model : AdmittanceModel or None
        Report C.2-C.7 (:func:`.admittance.load_admittance_model`); admittance mode.
    admittance_x0, admittance_xd0 : ndarray (6,) or None
        Initial displacement from home (m, rad) and rate (m/s, rad/s) of the model.
        x0 None: initial_pose - home. Giving both x0 and a different initial pose is
        refused.
    admittance_form : str
        State space of the model, "auto", "modal" or "physical"
        (:func:`.admittance.discretize`).
    emulated : ModalSelection or None
        The structure whose modes at the flange the admittance model is
        (:mod:`..modal.structure`), when it is one; what the application's emulation rule
        and comparisons read. The model itself is ``admittance_model``; while ``emulated``
        asks for the rule's modes (not yet settled) there is none, and the controller
        refuses to start.
    force : ForceParams or None
        Force measurement (report C.1, :func:`.force.force_params`): C_proc, the
        calibration bias, the sensor mounting. Required in admittance and
        collection modes; optional in trajectory mode.
    gravity : GravityParams
        Gravity compensation (report appendix B): robot model, plates, gravity.
    calibration_samples : int
        Samples per channel of the calibration routine (report 2.3: 100).
    calibration_note : str
        Note stored with the calibration result.
    compensate_plates : bool
        Add the plates' inertial wrench under the commanded motion back to the dynamic
        wrench (:func:`.emulation.plates_compensation`).
    compensate_robot : bool
        Add the robot's inertial wrench under the commanded motion back to the dynamic
        wrench and carry the robot in the admittance's augmented modal mass instead
        (:mod:`.emulation`; admittance mode, a modal model, a robot).
    platform_response : DiscreteFilter or None
        The compensations apply the plates' and the robot's inertia to the commanded
        acceleration through this filter (:func:`.emulation.platform_response`, at
        ``period_s``).
    admittance : AdmittanceParams or None
        Derived (not an argument): the model discretised at ``period_s``.
    """

    # the one source of platform numbers (docs/CONVENTIONS.md)
    geometry: StewartGeometry = field(default_factory=load_geometry)
    # report 2.3: trajectory control at 100 Hz (admittance 75-100 Hz on the hardware)
    period_s: float = 0.01
    # report C.8-C.10; default: no motion (hold the initial pose)
    trajectory: TrajectoryParams = field(default_factory=TrajectoryParams)
    # report appendix C Safety Checks; None: derived for the default leg loops (.safety)
    safety: SafetyLimits | None = None
    # report C.13 / 2.4: the leg host and PD loops work in whole counts
    round_commands: bool = True
    # report 2.3: testPlatform.c's mode selection
    mode: str = "trajectory"
    # assumption: runs start from the home pose unless a scenario says otherwise
    initial_pose: np.ndarray | None = None
    # report C.2-C.7 / table 4.1 (components/controller/table_4_1.toml)
    admittance_model: adm.AdmittanceModel | None = None
    # report 4.2.2: an unforced damped oscillation starts from a displacement
    admittance_x0: np.ndarray | None = None
    # assumption: released at rest unless a scenario says otherwise
    admittance_xd0: np.ndarray | None = None
    # appendix D done exactly; "auto" picks modal or 12-state (admittance.py)
    admittance_form: str = "auto"
    # the emulated structure the model came from (components/modal/structure.py), if any
    emulated: ModalSelection | None = None
    # report C.1: C_proc (sensor.toml's S_proc inverted), bias (calibration file), mounting
    force: fm.ForceParams | None = None
    # report appendix B / C Gravity Compensation: plates only and standard gravity by default
    gravity: GravityParams = field(default_factory=GravityParams)
    # report 2.3: "sampled one hundred times"
    calibration_samples: int = cal.CALIBRATION_SAMPLES
    # free text for the calibration file
    calibration_note: str = ""
    # beyond the report: add back the inertial wrench of the plates above the load cells,
    # which the sensor feels and gravity compensation leaves in (.emulation); off as on the hardware
    compensate_plates: bool = False
    # beyond the report: the robot's rigid-body inertia in the admittance (augmented modal
    # mass, report eq 3.12) rather than fed back through the measured wrench (.emulation);
    # off as on the hardware
    compensate_robot: bool = False
    # how the acceleration the sensor feels follows the command (.emulation.platform_response);
    # required with compensate_plates or compensate_robot
    platform_response: object | None = None
    admittance: adm.AdmittanceParams | None = field(default=None, init=False)
    _plates: tuple | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"unknown controller mode {self.mode!r}; expected one of {', '.join(MODES)}")
        h = float(self.period_s)
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"period_s must be finite and > 0, got {self.period_s!r}")
        object.__setattr__(self, "period_s", h)
        if self.safety is None:
            object.__setattr__(self, "safety", derive_limits(ServoParams.from_geometry(self.geometry)))
        home = np.asarray(self.geometry.home_pose, dtype=float)
        given_pose = self.initial_pose is not None
        pose = home if not given_pose else self.initial_pose
        pose = np.array(pose, dtype=float).reshape(-1)
        if pose.shape != (6,) or not np.all(np.isfinite(pose)):
            raise ValueError(f"initial_pose must be 6 finite numbers, got {pose.tolist()}")
        ramp_steps(self.trajectory, h)  # refuses ramps off the step grid, at load time
        cal.CalibrationParams(self.calibration_samples)  # refuses a bad sample count
        x0 = _opt_vec6("admittance_x0", self.admittance_x0)
        xd0 = _opt_vec6("admittance_xd0", self.admittance_xd0)
        unsettled = self.emulated is not None and self.emulated.asks_for_the_rule
        if self.mode == "admittance":
            if self.admittance_model is None and not unsettled:
                raise ValueError("admittance mode needs an admittance model "
                                 "(admittance.load_admittance_model, e.g. components/controller/table_4_1.toml)")
            if x0 is not None and given_pose and not np.allclose(pose, home + x0, rtol=0.0, atol=1e-12):
                raise ValueError(f"admittance mode starts at home + admittance_x0 = {(home + x0).tolist()}, "
                                 f"but initial_pose = {pose.tolist()}; give one of them")
            if x0 is None:
                x0 = read_only(pose - home)
            pose = home + x0
            if not unsettled:   # the rule's modes, once settled, make the model (setup.py)
                # refuses an x0 the modes cannot represent
                params = adm.discretize(self.admittance_model, h, self.admittance_form, x0=x0, xd0=xd0)
                object.__setattr__(self, "admittance", params)
        object.__setattr__(self, "admittance_x0", x0)
        object.__setattr__(self, "admittance_xd0", xd0)
        object.__setattr__(self, "initial_pose", read_only(pose))
        if self.mode in ("admittance", "collection") and self.force is None:
            raise ValueError(f"{self.mode} mode needs force measurement parameters "
                             "(force.force_params: C_proc or S_proc, the calibration bias, the mounting)")
        if self.force is not None and not isinstance(self.force, fm.ForceParams):
            raise TypeError("force must be a ForceParams (force.force_params)")
        if not isinstance(self.gravity, GravityParams):
            raise TypeError("gravity must be a GravityParams")
        if self.force is not None and not _same_mounting(self.force, self.gravity):
            raise ValueError("force measurement and gravity compensation use different mountings "
                             "(sensor frame); both must come from the same mounting file")
        if self.compensate_plates:
            if self.platform_response is None:
                raise ValueError("compensate_plates needs platform_response (emulation.platform_response)")
            object.__setattr__(self, "_plates", plates_rigid_body(self.gravity.mounting))
        if self.compensate_robot:
            if self.mode != "admittance" or (self.admittance_model is not None
                                             and self.admittance_model.kind != "modal"):
                raise ValueError("compensate_robot needs admittance mode with modal data as the admittance model "
                                 f"(the robot joins its modal mass); mode {self.mode!r}"
                                 + ("" if self.mode != "admittance" else f", {self.admittance_model.kind} data"))
            if self.gravity.robot is None:
                raise ValueError("compensate_robot needs the robot model (gravity.robot)")
            if self.platform_response is None:
                raise ValueError("compensate_robot needs platform_response (emulation.platform_response)")

    @property
    def estimates_felt_acceleration(self) -> bool:
        """True when a compensation needs the estimate of the acceleration the sensor feels."""
        return self._plates is not None or self.compensate_robot

    @property
    def measures_wrench(self) -> bool:
        """True when steps run the force measurement (all modes but calibration, with force)."""
        return self.force is not None and self.mode != "calibration"


def _flat(v) -> np.ndarray:
    """v as a read-only float vector; no copy of one that already is (the leg commands a
    loop feeds back as the next step's counts), one copy of anything else."""
    a = np.asarray(v, dtype=float)
    return shared_read_only(a if a.ndim == 1 else a.reshape(-1))


@dataclass(frozen=True)
class ControllerInputs:
    """Inputs sampled at t_n.

    Attributes
    ----------
    leg_counts : ndarray, (6,)
        Measured leg lengths in transducer counts (report C.13, leg host read-back).
    panic : bool
        Panic button or floor mat (report C).
    adc_counts : ndarray (6,) or None
        Force-sensor A/D channels, counts (report C.1); required in admittance,
        calibration and collection modes, and in trajectory mode with force
        parameters.
    q : ndarray (n,) or None
        Robot joint angles, rad; required when the gravity compensation has a robot
        (exactly its number of joints), ignored otherwise.
    """

    leg_counts: np.ndarray
    panic: bool = False
    adc_counts: np.ndarray | None = None
    q: np.ndarray | None = None

    def __post_init__(self):
        c = _flat(self.leg_counts)
        if c.shape != (6,):
            raise ValueError(f"leg_counts must have 6 entries, got shape {c.shape}")
        object.__setattr__(self, "leg_counts", c)
        if self.adc_counts is not None:
            a = _flat(self.adc_counts)
            if a.shape != (6,):
                raise ValueError(f"adc_counts must have 6 entries, got shape {a.shape}")
            object.__setattr__(self, "adc_counts", a)
        if self.q is not None:
            object.__setattr__(self, "q", _flat(self.q))


@dataclass(frozen=True)
class ControllerOutputs:
    """Outputs valid from t_n until the next step.

    Attributes
    ----------
    leg_command : ndarray, (6,)
        Leg commands, counts (report C.13); whole numbers when rounding is on.
    command_pose : ndarray, (6,)
        m, rad.
    command_twist : ndarray, (6,)
        (v, omega) in {I}, m/s, rad/s.
    command_twist_dot : ndarray, (6,)
        (a, omega_dot) in {I}, m/s^2, rad/s^2.
    safety_ok : bool
    safety_code : int
        :class:`~.safety.SafetyCode` value, 0 when OK.
    wrench_measured_S : ndarray, (6,)
        Wrench in the sensor frame, C_proc (adc - bias) (report C.1), N and N m, about
        the {S} origin in {S}; from the A/D counts sampled at the previous step's start
        (every mode, calibration too). Zero without force parameters or A/D counts.
    wrench_measured : ndarray, (6,)
        Measured wrench (report C.1), N and N m, about the {P} origin in {I}; from
        the A/D counts sampled at the previous step's start. Zero when not measured.
    wrench_gravity : ndarray, (6,)
        Static wrench of plates and robot (report B.4), same frame.
    wrench_dynamic : ndarray, (6,)
        measured - static, same frame: the admittance model's input.
    calibration_mean, calibration_std : ndarray, (6,)
        Calibration result, counts (zero until done): the channel mean of the samples
        (the bias a run with this calibration subtracts) and standard deviation.
    calibration_done : bool
        True once the calibration samples are in.
    """

    leg_command: np.ndarray
    command_pose: np.ndarray
    command_twist: np.ndarray
    command_twist_dot: np.ndarray
    safety_ok: bool
    safety_code: int
    wrench_measured_S: np.ndarray = field(default_factory=lambda: _ZERO6)
    wrench_measured: np.ndarray = field(default_factory=lambda: _ZERO6)
    wrench_gravity: np.ndarray = field(default_factory=lambda: _ZERO6)
    wrench_dynamic: np.ndarray = field(default_factory=lambda: _ZERO6)
    calibration_mean: np.ndarray = field(default_factory=lambda: _ZERO6)
    calibration_std: np.ndarray = field(default_factory=lambda: _ZERO6)
    calibration_done: bool = False


@dataclass
class ControllerState:
    """Everything the controller carries from one step to the next.

    Attributes
    ----------
    n : int
        Step counter; the held outputs are valid from t_n = n h.
    leg_command : ndarray, (6,)
        Counts sent to the legs, active from t_n.
    command_lengths_m : ndarray, (6,)
        |L_i| behind ``leg_command`` (before rounding), m.
    command_pose, command_twist, command_twist_dot : ndarray, (6,)
        The command valid from t_n (twist zero when tripped).
    previous_measured_lengths_m : ndarray (6,) or None
        Legs measured at t_{n-1} (input of the step that produced this state);
        None before the first step.
    tripped : bool
        Latched trip.
    code : SafetyCode
        First tripped code; OK while not tripped.
    tripped_codes : tuple of SafetyCode
        Every code tripped at the trip step.
    details : tuple of str
        Messages of the trip step's checks.
    model : AdmittanceState or None
        Admittance model state at t_n (admittance mode).
    calibration : CalibrationState or None
        Samples collected so far and the result (calibration mode).
    wrench_measured_S, wrench_measured, wrench_gravity, wrench_dynamic : ndarray, (6,)
        Wrenches computed by the step that produced this state.
    """

    n: int
    leg_command: np.ndarray
    command_lengths_m: np.ndarray
    command_pose: np.ndarray
    command_twist: np.ndarray
    command_twist_dot: np.ndarray
    previous_measured_lengths_m: np.ndarray | None = None
    tripped: bool = False
    code: SafetyCode = SafetyCode.OK
    tripped_codes: tuple[SafetyCode, ...] = ()
    details: tuple[str, ...] = ()
    model: adm.AdmittanceState | None = None
    calibration: cal.CalibrationState | None = None
    wrench_measured_S: np.ndarray = field(default_factory=lambda: _ZERO6)
    wrench_measured: np.ndarray = field(default_factory=lambda: _ZERO6)
    wrench_gravity: np.ndarray = field(default_factory=lambda: _ZERO6)
    wrench_dynamic: np.ndarray = field(default_factory=lambda: _ZERO6)
    #: the estimate of the felt acceleration (the compensations' platform_response filter),
    #: one column per coordinate (n_states, 6)
    felt_filter: np.ndarray | None = None
    #: with compensate_robot: the admittance discretised for the augmented modal mass in
    #: use (module doc) and the joint angles it was built for
    admittance: adm.AdmittanceParams | None = None
    admittance_q: np.ndarray | None = None
    #: the robot's composite bodies of the last gravity compensation
    #: (robot.model.mass_properties_floats): the next step recomputes only those beyond the
    #: last joint that moved. A cache, not physics: the outputs do not depend on it.
    gravity_cache: tuple | None = field(default=None, compare=False, repr=False)


def _felt_at_rest(params: "ControllerParams") -> np.ndarray | None:
    """The felt-acceleration filter at rest: the platform is still when the run starts."""
    if not params.estimates_felt_acceleration:
        return None
    return read_only(np.zeros((params.platform_response.n_states, 6)))


def _admittance_for(params: "ControllerParams", state: "ControllerState | None", q) -> tuple:
    """(AdmittanceParams, q) for a step at joint angles q: the model as discretised, or with
    ``compensate_robot`` the one of the augmented modal mass A(q), rebuilt only when q
    differs from the angles the state's was built for (module doc)."""
    if not params.compensate_robot:
        return params.admittance, None
    q = _joint_angles(params, q)
    if state is not None and state.admittance is not None and np.array_equal(q, state.admittance_q):
        return state.admittance, state.admittance_q
    body = robot_rigid_body(params.gravity.robot, q, params.gravity.mounting.flange_origin_P)
    mass = augmented_modal_mass(params.admittance.Phi, body)
    return adm.with_modal_mass(params.admittance, mass), q


def _joint_angles(params: "ControllerParams", q) -> np.ndarray:
    n = params.gravity.n_joints
    qa = None if q is None else np.asarray(q, dtype=float).reshape(-1)
    if qa is None or qa.shape != (n,) or not np.all(np.isfinite(qa)):
        raise ValueError(f"compensate_robot needs the robot's {n} joint angles (robot.q), got "
                         f"{None if qa is None else qa.tolist()}")
    return read_only(qa.copy())


def _held(pose) -> TrajectorySample:
    pose = read_only(pose)
    return TrajectorySample(time_s=0.0, pose=pose, pose_rates=_ZERO6, pose_accels=_ZERO6,
                            twist=_ZERO6, twist_dot=_ZERO6)


def _admittance_sample(params: ControllerParams, out: adm.AdmittanceOutputs) -> TrajectorySample:
    pose = np.asarray(params.geometry.home_pose, dtype=float) + out.x
    return TrajectorySample(
        time_s=0.0, pose=freeze(pose), pose_rates=out.xd, pose_accels=out.xdd,
        twist=freeze(frames.twist_from_pose_rates(pose, out.xd)),
        twist_dot=freeze(frames.twist_dot_from_pose_accels(pose, out.xd, out.xdd)))


def initial_state(params: ControllerParams,
                  inputs: ControllerInputs) -> tuple[ControllerState, ControllerOutputs]:
    """State and outputs at t = 0: the command at 0 and its legs, or tripped (module doc).

    Parameters
    ----------
    params : ControllerParams
    inputs : ControllerInputs
        Inputs at t = 0; with A/D counts (and force measurement) the wrench outputs are
        those of the initial counts, so a run at rest starts consistent.

    Returns
    -------
    state : ControllerState
        ``n = 0``.
    outputs : ControllerOutputs
        Valid from t = 0.
    """
    if params.mode == "admittance" and params.admittance is None:
        raise ValueError("modal.modes = -1 asks for the emulation rule's modes, which the application settles "
                         "before a run (ves-cosim does when the scenario loads); with another master give the "
                         "number of modes")
    state = _initial_command(params, inputs.q)
    wrenches = {}
    if params.force is not None and inputs.adc_counts is not None:
        W_S = _sensor_wrench(params, inputs)
        wrenches["wrench_measured_S"] = W_S
        if params.measures_wrench:
            wrenches.update(_wrenches(params, state, inputs, W_S))
    if wrenches:
        state = replace(state, **wrenches)
    return state, outputs(state)


def _initial_command(params: ControllerParams, q=None) -> ControllerState:
    """The state at t = 0 before anything is sampled (q: the initial joint angles)."""
    geom = params.geometry
    model = None
    admittance, admittance_q = None, None
    calib = cal.initial_state() if params.mode == "calibration" else None
    if params.mode == "trajectory":
        sample = evaluate(params.trajectory, params.initial_pose, 0, params.period_s)
    elif params.mode == "admittance":
        admittance, admittance_q = _admittance_for(params, None, q)
        # nothing is sampled before t_0: the initial acceleration is under zero wrench
        model, out = adm.initial_state(admittance, adm.AdmittanceInputs(_ZERO6))
        sample = _admittance_sample(params, out)
        if not params.compensate_robot:
            admittance = None
    else:
        sample = _held(params.initial_pose)
    q = pose_quantities(geom, sample.pose)
    res = check(params.safety, geom, SafetyInputs(command=q), params.period_s, only=INITIAL_CHECKS)
    if res.ok:
        return ControllerState(
            n=0,
            leg_command=read_only(legs.leg_commands(geom, q.leg_lengths_m, params.round_commands)),
            command_lengths_m=read_only(q.leg_lengths_m),
            command_pose=read_only(sample.pose),
            command_twist=read_only(sample.twist),
            command_twist_dot=read_only(sample.twist_dot),
            model=model,
            calibration=calib,
            felt_filter=_felt_at_rest(params),
            admittance=admittance,
            admittance_q=admittance_q,
        )
    home = pose_quantities(geom, geom.home_pose)
    return ControllerState(
        n=0,
        leg_command=read_only(legs.leg_commands(geom, home.leg_lengths_m, params.round_commands)),
        command_lengths_m=read_only(home.leg_lengths_m),
        command_pose=read_only(geom.home_pose),
        command_twist=read_only(np.zeros(6)),
        command_twist_dot=read_only(np.zeros(6)),
        tripped=True,
        code=res.code,
        tripped_codes=res.tripped,
        details=res.details,
        model=model,
        calibration=calib,
        felt_filter=_felt_at_rest(params),
        admittance=admittance,
        admittance_q=admittance_q,
    )


def outputs(state: ControllerState) -> ControllerOutputs:
    """The outputs a state holds (valid from t_n).

    Parameters
    ----------
    state : ControllerState

    Returns
    -------
    ControllerOutputs
    """
    result = None if state.calibration is None else state.calibration.result
    # the state's arrays are read-only arrays of their own (read_only, freeze): handed on
    # without a copy (shared_read_only still copies anything else a caller put in)
    return ControllerOutputs(
        leg_command=shared_read_only(state.leg_command),
        command_pose=shared_read_only(state.command_pose),
        command_twist=shared_read_only(state.command_twist),
        command_twist_dot=shared_read_only(state.command_twist_dot),
        safety_ok=not state.tripped,
        safety_code=int(state.code),
        wrench_measured_S=shared_read_only(state.wrench_measured_S),
        wrench_measured=shared_read_only(state.wrench_measured),
        wrench_gravity=shared_read_only(state.wrench_gravity),
        wrench_dynamic=shared_read_only(state.wrench_dynamic),
        calibration_mean=_ZERO6 if result is None else shared_read_only(result.bias_counts),
        calibration_std=_ZERO6 if result is None else shared_read_only(result.std_counts),
        calibration_done=result is not None,
    )


def _needs_adc(params: ControllerParams) -> bool:
    return params.measures_wrench or params.mode == "calibration"


def _sensor_wrench(params: ControllerParams, inputs: ControllerInputs) -> np.ndarray:
    """W_S = C_proc (adc - bias) from the A/D counts sampled at t_n (report C.1)."""
    return freeze(fm.sensor_wrench(params.force, inputs.adc_counts))


def _wrenches(params: ControllerParams, state: ControllerState, inputs: ControllerInputs,
              W_S: np.ndarray) -> dict:
    """Measured, static and dynamic wrench from the inputs sampled at t_n (W_S their
    sensor-frame wrench), rotated with the command pose in force during the step
    (module doc)."""
    pose = state.command_pose
    # on plain floats, the pose's rotation computed once for both wrenches (every control
    # step; fm.wrench_P_to_I and static_wrench compute these values on the same floats)
    R = frames.rotation_xyz_rows(pose[3:6])
    measured_t = frames.rotate_wrench_tuple(R, fm.wrench_S_to_P_tuple(params.force, W_S.tolist()))
    static_t, gravity_cache = static_wrench_floats(params.gravity, inputs.q, R, state.gravity_cache)
    measured, static = np.array(measured_t), np.array(static_t)
    dynamic = np.array(list(map(operator.sub, measured_t, static_t)))     # measured - static
    if params.estimates_felt_acceleration:
        felt = (params.platform_response.C @ state.felt_filter)[0]     # the acceleration felt at t_n
    if params._plates is not None:
        dynamic = dynamic + plates_compensation(params._plates, pose, state.command_twist, felt)
    if params.compensate_robot:
        body = robot_rigid_body(params.gravity.robot, _joint_angles(params, inputs.q),
                                params.gravity.mounting.flange_origin_P)
        dynamic = dynamic + robot_compensation(body, pose, felt)
    return dict(wrench_measured=freeze(measured), wrench_gravity=freeze(static),
                wrench_dynamic=freeze(dynamic), gravity_cache=gravity_cache)


def step(params: ControllerParams, state: ControllerState, inputs: ControllerInputs,
         h: float) -> tuple[ControllerState, ControllerOutputs]:
    """One control period, t_n -> t_{n+1} (report figs 2.12, 2.13).

    Parameters
    ----------
    params : ControllerParams
    state : ControllerState
        State at t_n (not modified).
    inputs : ControllerInputs
        Inputs as they stood at t_n.
    h : float
        Step, s: the control period ``params.period_s`` (the trajectory's time is
        n h from the step counter).

    Returns
    -------
    state : ControllerState
        State at t_{n+1}.
    outputs : ControllerOutputs
        Valid from t_{n+1}.

    Raises
    ------
    ValueError
        When h is not the control period, or an input the mode needs is missing (A/D
        counts, joint angles).
    """
    if not math.isclose(h, params.period_s, rel_tol=1e-9):
        raise ValueError(f"controller step changed from {params.period_s} s to {h} s; "
                         "the control period must be constant")
    geom = params.geometry
    n1 = state.n + 1
    if _needs_adc(params) and inputs.adc_counts is None:
        raise ValueError(f"controller mode {params.mode!r} needs the A/D counts (adc_counts)")
    measured = freeze(legs.lengths_from_counts(geom, inputs.leg_counts))

    common = dict(n=n1, previous_measured_lengths_m=measured)
    W_dyn = None
    if params.force is not None and inputs.adc_counts is not None:
        W_S = _sensor_wrench(params, inputs)
        common["wrench_measured_S"] = W_S
        if params.measures_wrench:
            common.update(_wrenches(params, state, inputs, W_S))
            W_dyn = common["wrench_dynamic"]
    if state.calibration is not None:
        common["calibration"] = cal.step(cal.CalibrationParams(params.calibration_samples),
                                         state.calibration, inputs.adc_counts, params.calibration_note)

    if state.tripped:
        new = replace(state, **common)
        return new, outputs(new)

    model = state.model
    if params.mode == "trajectory":
        sample = evaluate(params.trajectory, params.initial_pose, n1, params.period_s)
    elif params.mode == "admittance":
        admittance, admittance_q = _admittance_for(params, state, inputs.q)
        model, out = adm.step(admittance, state.model, adm.AdmittanceInputs(W_dyn), params.period_s)
        sample = _admittance_sample(params, out)
        if params.compensate_robot:
            common.update(admittance=admittance, admittance_q=admittance_q)
    else:
        sample = _held(params.initial_pose)

    q = pose_quantities(geom, sample.pose)
    res = check(
        params.safety,
        geom,
        SafetyInputs(
            command=q,
            previous_leg_lengths_m=state.command_lengths_m,
            active_command_lengths_m=legs.lengths_from_counts(geom, state.leg_command),
            measured_lengths_m=measured,
            previous_measured_lengths_m=state.previous_measured_lengths_m,
            panic=bool(inputs.panic),
        ),
        params.period_s,
    )
    if params.estimates_felt_acceleration:   # the command in force over [t_n, t_n+1) drives the estimate
        common["felt_filter"] = read_only(params.platform_response.A @ state.felt_filter
                                          + params.platform_response.B * state.command_twist_dot)
    if res.ok:
        new = replace(
            state,
            leg_command=freeze(legs.leg_commands(geom, q.leg_lengths_m, params.round_commands)),
            command_lengths_m=shared_read_only(q.leg_lengths_m),
            command_pose=shared_read_only(sample.pose),
            command_twist=shared_read_only(sample.twist),
            command_twist_dot=shared_read_only(sample.twist_dot),
            model=model,
            **common,
        )
    else:
        # Hold: the last safe command stays, the motion stops, the model freezes.
        new = replace(
            state,
            command_twist=read_only(np.zeros(6)),
            command_twist_dot=read_only(np.zeros(6)),
            tripped=True,
            code=res.code,
            tripped_codes=res.tripped,
            details=res.details,
            **common,
        )
    return new, outputs(new)
