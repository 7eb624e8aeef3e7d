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

Parameters are checked when :class:`ControllerParams` is built, before any step
(:mod:`.params`). Where each mode's command comes from is :mod:`.modes`'; what a step
measures, and what the compensations add back, :mod:`.measurement`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..arrays import freeze, read_only, shared_read_only
from . import admittance as adm
from . import calibration as cal
from . import legs, measurement
from .modes import MODES, mode_of
from .params import ControllerParams
from .records import built
from .safety import SafetyCode, SafetyInputs, check, leg_length_floats, pose_quantities
from ..stewart.kinematics import KinematicsError, inverse_acceleration, inverse_velocity
from . import lead as ld
from . import identify as idf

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

#: Checks the initial command must pass (no inputs exist before the first step).
INITIAL_CHECKS = (
    SafetyCode.KINEMATICS,
    SafetyCode.MOTION_LIMITS,
    SafetyCode.ACTUATOR_LIMITS,
    SafetyCode.JOINT_LIMITS,
    SafetyCode.COLLIDE,
)

_ZERO6 = read_only(np.zeros(6))


def _evolved(state: "ControllerState", changes: dict) -> "ControllerState":
    """``dataclasses.replace(state, **changes)`` for the state: ControllerState has no
    ``__post_init__`` and only init fields, so replace's result is a copy of the state's
    fields with the changes; built here without replace's per-call field walk and
    keyword call (every control step)."""
    return built(ControllerState, {**state.__dict__, **changes})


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

    @classmethod
    def of_own_arrays(cls, leg_counts: np.ndarray, panic: bool, adc_counts: np.ndarray | None,
                      q: np.ndarray | None) -> "ControllerInputs":
        """Inputs from arrays made for them alone: read-only float64 vectors owning their
        memory, 6 leg counts and 6 A/D counts (an FMU adapter's copies of its variables,
        every control step). ``__post_init__`` would hand them on as they are; this skips
        its checks of what the caller guarantees."""
        return built(cls, {"leg_counts": leg_counts, "panic": panic, "adc_counts": adc_counts, "q": q})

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
    command_lengths_m : tuple of 6 floats
        |L_i| behind ``leg_command`` (before rounding), m (the checks' floats, never an
        output: no array).
    command_pose, command_twist, command_twist_dot : ndarray, (6,)
        The command valid from t_n (twist zero when tripped).
    previous_measured_lengths_m : tuple of 6 floats or None
        Legs measured at t_{n-1} (input of the step that produced this state), m, as
        ``command_lengths_m``; None before the first step.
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
    command_lengths_m: tuple
    command_pose: np.ndarray
    command_twist: np.ndarray
    command_twist_dot: np.ndarray
    previous_measured_lengths_m: tuple | None = None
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
    #: with the lead: its low-pass of the command's leg accelerations at t_n (6,)
    lead_filter: np.ndarray | None = None
    #: with the predicted pose: the prediction's filter, one column per coordinate (n_states, 6)
    pose_filter: np.ndarray | None = None
    #: with the lead adapted: the identifier of the legs' lag (:mod:`.identify`)
    identify: idf.IdentifyState | None = None
    #: with the lead adapted: the estimate's and the prediction's filters at the identified gain
    #: (:func:`.measurement.adapted_response`); None: the parameters' own
    response: measurement.AdaptedResponse | None = None
    #: the robot's composite bodies of the last gravity compensation
    #: (robot.model.mass_properties_floats): the next step recomputes only those beyond the
    #: last joint that moved. A cache, not physics: the outputs do not depend on it.
    gravity_cache: tuple | None = field(default=None, compare=False, repr=False)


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
        W_S = measurement.sensor_wrench(params, inputs.adc_counts)
        wrenches["wrench_measured_S"] = W_S
        if params.measures_wrench:
            wrenches.update(measurement.wrenches(params, state, inputs, W_S))
    if wrenches:
        state = replace(state, **wrenches)
    return state, outputs(state)


def _initial_command(params: ControllerParams, q=None) -> ControllerState:
    """The state at t = 0 before anything is sampled (q: the initial joint angles)."""
    geom = params.geometry
    sample, fields = mode_of(params.mode).initial(params, q)
    common = dict(n=0, calibration=cal.initial_state() if params.mode == "calibration" else None,
                  felt_filter=measurement.felt_at_rest(params), **fields)
    pq, lead_filter = _shaped(params, sample, pose_quantities(geom, sample.pose), None)
    res = check(params.safety, geom, SafetyInputs(command=pq), params.period_s, only=INITIAL_CHECKS)
    if res.ok:
        common.update(lead_filter=lead_filter, pose_filter=measurement.pose_filter_at(params, sample.pose),
                      identify=idf.initial_state(params.identify, pq.leg_lengths_m))
        return ControllerState(
            leg_command=read_only(legs.leg_commands(geom, pq.leg_lengths_m, params.round_commands)),
            command_lengths_m=leg_length_floats(pq),
            command_pose=read_only(sample.pose),
            command_twist=read_only(sample.twist),
            command_twist_dot=read_only(sample.twist_dot),
            **common,
        )
    home = pose_quantities(geom, geom.home_pose)
    return ControllerState(
        leg_command=read_only(legs.leg_commands(geom, home.leg_lengths_m, params.round_commands)),
        command_lengths_m=leg_length_floats(home),
        command_pose=read_only(geom.home_pose),
        command_twist=read_only(np.zeros(6)),
        command_twist_dot=read_only(np.zeros(6)),
        tripped=True,
        code=res.code,
        tripped_codes=res.tripped,
        details=res.details,
        pose_filter=measurement.pose_filter_at(params, geom.home_pose),
        **common,
    )


def _shaped(params: ControllerParams, sample, pq, lead_filter, gains=None):
    """The command's pose quantities with the legs the controller sends (with the lead, their
    lengths pre-shaped, :mod:`.lead`) and the lead's new low-pass state (None without it, or
    when the kinematics failed: the KINEMATICS check trips)."""
    if params.lead is None or not pq.ok:
        return pq, lead_filter
    try:
        rates = inverse_velocity(params.geometry, sample.pose, sample.twist)
        accels = inverse_acceleration(params.geometry, sample.pose, sample.twist, sample.twist_dot)
    except KinematicsError:
        return pq, lead_filter
    delta, new = ld.correction(params.lead, accels if lead_filter is None else lead_filter, rates, accels, gains)
    return replace(pq, leg_lengths_m=read_only(pq.leg_lengths_m + delta)), new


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
    return built(ControllerOutputs, {
        "leg_command": shared_read_only(state.leg_command),
        "command_pose": shared_read_only(state.command_pose),
        "command_twist": shared_read_only(state.command_twist),
        "command_twist_dot": shared_read_only(state.command_twist_dot),
        "safety_ok": not state.tripped,
        "safety_code": int(state.code),
        "wrench_measured_S": shared_read_only(state.wrench_measured_S),
        "wrench_measured": shared_read_only(state.wrench_measured),
        "wrench_gravity": shared_read_only(state.wrench_gravity),
        "wrench_dynamic": shared_read_only(state.wrench_dynamic),
        "calibration_mean": _ZERO6 if result is None else shared_read_only(result.bias_counts),
        "calibration_std": _ZERO6 if result is None else shared_read_only(result.std_counts),
        "calibration_done": result is not None,
    })


def _needs_adc(params: ControllerParams) -> bool:
    return params.measures_wrench or params.mode == "calibration"


def _measured(params: ControllerParams, state: ControllerState, inputs: ControllerInputs) -> dict:
    """The state fields of what the step measures from the inputs sampled at t_n: the legs,
    the wrenches (with force parameters and A/D counts), the calibration's samples."""
    measured = legs.lengths_from_counts_tuple(params.geometry, inputs.leg_counts)
    common = {"n": state.n + 1, "previous_measured_lengths_m": measured}
    if params.force is not None and inputs.adc_counts is not None:
        W_S = measurement.sensor_wrench(params, inputs.adc_counts)
        common["wrench_measured_S"] = W_S
        if params.measures_wrench:
            common.update(measurement.wrenches(params, state, inputs, W_S))
    if state.calibration is not None:
        common["calibration"] = cal.step(cal.CalibrationParams(params.calibration_samples),
                                         state.calibration, inputs.adc_counts, params.calibration_note)
    return common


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
    if _needs_adc(params) and inputs.adc_counts is None:
        raise ValueError(f"controller mode {params.mode!r} needs the A/D counts (adc_counts)")
    common = _measured(params, state, inputs)
    if state.tripped:
        new = _evolved(state, common)
        return new, outputs(new)

    geom = params.geometry
    sample, fields = mode_of(params.mode).advance(params, state, inputs, common.get("wrench_dynamic"))
    pq, lead_filter = _shaped(params, sample, pose_quantities(geom, sample.pose), state.lead_filter,
                              idf.lead_gains(params.identify, state.identify))
    res = check(
        params.safety,
        geom,
        built(SafetyInputs, {
            "command": pq,
            "previous_leg_lengths_m": state.command_lengths_m,
            "active_command_lengths_m": legs.lengths_from_counts_tuple(geom, state.leg_command),
            "measured_lengths_m": common["previous_measured_lengths_m"],
            "previous_measured_lengths_m": state.previous_measured_lengths_m,
            "panic": bool(inputs.panic),
        }),
        params.period_s,
    )
    if params.estimates_felt_acceleration:
        common["felt_filter"] = measurement.felt_after(params, state)
    if params.pose_response is not None:
        common["pose_filter"] = measurement.pose_filter_after(params, state)
    if res.ok:
        lengths = leg_length_floats(pq)
        if params.identify is not None:
            common["identify"] = idf.step(params.identify, state.identify, state.command_lengths_m,
                                          lengths, common["previous_measured_lengths_m"])
            if params.leg_response is not None:
                common["response"] = measurement.adapted_response(
                    params, state.response, idf.lead_gains(params.identify, common["identify"]))
        new = _evolved(state, {
            "leg_command": freeze(legs.leg_commands(geom, lengths, params.round_commands)),
            "command_lengths_m": lengths,
            "command_pose": shared_read_only(sample.pose),
            "command_twist": shared_read_only(sample.twist),
            "command_twist_dot": shared_read_only(sample.twist_dot),
            "lead_filter": lead_filter,
            **fields,
            **common,
        })
    else:
        # Hold: the last safe command stays, the motion stops, the model freezes.
        new = _evolved(state, {
            "command_twist": read_only(np.zeros(6)),
            "command_twist_dot": read_only(np.zeros(6)),
            "tripped": True,
            "code": res.code,
            "tripped_codes": res.tripped,
            "details": res.details,
            **common,
        })
    return new, outputs(new)
