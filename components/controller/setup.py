"""Controller parameters from plain values and data files (what the FMU's parameters say).

The control software reads its numbers from the files the other components read (DESIGN
9: one source): the sensor matrix S_proc from the sensor's data file (C_proc = S_proc^-1,
report C.1), the robot's mass data from the robot's file (gravity compensation, report
appendix B), the plates and the sensor frame from the mounting file, the bias from a
calibration file (report 2.3), the safety limits from the leg loops' parameters (Kp and
the valve gains, :mod:`..actuators.servo`) and the admittance model from its file. This
module turns those plain values and paths into :class:`.core.ControllerParams`, so the
FMU adapter only maps variables.

Built-in data files are read at import: inside an FMU the package's folder may be gone
by the time a later instance builds its parameters (docs/CONVENTIONS.md).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..stewart.servo_params import ServoParams, loop_gain_per_s
from ..environment import GRAVITY_M_S2
from ..manipulator.model import PAYLOAD_DISTANCE_M, load_robot, payload_at
from .. import sensor_data as sensor_core
from ..modal.data import is_modal_data_file
from ..modal.structure import ModalSelection, ModalSource
from ..stewart.kinematics import inverse_kinematics
from ..stewart.mounting import load_mounting
from . import admittance, calibration, core, emulation, force, legs
from . import identify as identify_mod
from . import lead as lead_mod
from .gravity import GravityParams
from .limits import ACTUATOR_MARGIN_M, derive_limits, saturation_error_counts
from .trajectory import TrajectoryParams

__all__ = ["DEFAULT_LEG_KP", "DEFAULT_MOUNTING", "DEFAULT_S_PROC", "home_leg_counts", "controller_params"]

#: S_proc of the built-in sensor file (components/sensor/sensor.toml), counts per N, N m.
DEFAULT_SENSOR = sensor_core.load_sensor_params()
DEFAULT_S_PROC = sensor_core.s_proc(DEFAULT_SENSOR)
#: The built-in mounting file (components/stewart/mounting.toml).
DEFAULT_MOUNTING = load_mounting()
#: The corner of the lead's low-pass on its acceleration term (:mod:`.lead`), Hz: above the
#: emulated modes (0.2-1.4 Hz), below the leg loops' bandwidth (2-3 Hz), where the noise the
#: model's acceleration carries would otherwise be amplified as s^2.
LEAD_CUTOFF_HZ = 2.0
#: Kp of the leg loops the controller commands by default: the actuators' own default
#: (report 4.2.1: 8500), one source.
DEFAULT_LEG_KP = next(f.default for f in dataclasses.fields(ServoParams) if f.name == "kp")


def home_leg_counts(geometry) -> np.ndarray:
    """The leg commands that hold the platform at the geometry's home pose, counts (6,).

    Report C.12-C.13: inverse kinematics, then LegOffset/LegScale, rounded as sent.
    """
    return legs.leg_commands(geometry, inverse_kinematics(geometry, geometry.home_pose))


def _signal():
    """scipy.signal, imported when the lead's filters are first designed: importing it costs
    about a second, which loading a scenario or instantiating the FMU should not pay."""
    from scipy import signal
    return signal


def controller_params(*, geometry, period_s: float, mode: str = "trajectory",
                      round_commands: bool = True, initial_offset=np.zeros(6),
                      admittance_file: str = "", admittance_form: str = "auto",
                      admittance_initial_velocity=np.zeros(6), sensor_file: str = "",
                      calibration_file: str = "", calibration_bias=np.zeros(6),
                      calibration_samples: int = calibration.CALIBRATION_SAMPLES,
                      robot: str = "", payload_mass_kg: float = 0.0,
                      payload_distance_m: float = PAYLOAD_DISTANCE_M, gravity: bool = True, mounting_file: str = "",
                      ramp_displacement=np.zeros(6), ramp_start_s: float = 0.0,
                      ramp_duration_s: float = 1.0, sine_amplitude=np.zeros(6),
                      sine_frequency_hz=np.zeros(6), leg_kp: float = DEFAULT_LEG_KP,
                      leg_speed_limit_m_s: float | None = None,
                      position_error_limit_m: float | None = None,
                      piston_area_m2: float | None = None, rated_flow_m3_s: float | None = None,
                      actuator_margin_m: float = ACTUATOR_MARGIN_M,
                      emulated: ModalSelection | None = None,
                      compensate_plates: bool = False,
                      compensate_robot: bool = False, compensate_lead: bool = False,
                      compensate_predict: bool = False, leg_model_gain_scale: float = 1.0,
                      leg_model_delay_s: float = 0.0, leg_model_gains_per_s=(None, None), lead_cutoff_hz: float = LEAD_CUTOFF_HZ,
                      lead_limit_m: float | None = None, lead_adapt: bool = False,
                      lead_adapt_tuning: float = 1.0,
                      lead_adapt_forgetting_s: float = 5.0) -> core.ControllerParams:
    """The controller's parameters from plain values and data-file paths.

    Parameters
    ----------
    geometry : StewartGeometry
        The platform (the geometry file every component reads).
    period_s : float
        Control period, s.
    mode : str
        One of :data:`.core.MODES`.
    round_commands : bool
        Whole-count leg commands (report C.13).
    initial_offset : array_like, (6,)
        Initial pose relative to the home pose, m and rad (admittance: the initial
        displacement).
    admittance_file : str
        Admittance model file (:func:`.admittance.load_admittance_model`); empty: report
        table 4.1 (:data:`.admittance.DEFAULT_MODEL`). A modal data file here is read as
        ``emulated``'s file (the spelling before ``modal.file``, kept for one release).
    emulated : ModalSelection or None
        The structure the VES emulates (:mod:`..modal.structure`: a built-in configuration
        or a modal data file, and the modes kept): its modes at the robot's flange, moved to
        {P} (:mod:`.emulation`), become the admittance model, instead of ``admittance_file``.
        ``modes`` -1 asks for the emulation rule's modes, which the application settles
        before a run: until then there is no model and the controller refuses to start.
    compensate_plates : bool
        Add the plates' inertial wrench back to the dynamic wrench (:mod:`.emulation`),
        with the platform's response modelled from the leg loops of gain ``leg_kp``
        (the mean of the extending and retracting loop gains), filter 1 and the sensor's
        filter.
    compensate_robot : bool
        Add the robot's inertial wrench back to the dynamic wrench and carry the robot in the
        admittance's augmented modal mass (:mod:`.emulation`, beyond the report), with the
        same platform response as ``compensate_plates``. Needs admittance mode, an
        ``emulated`` structure and a ``robot``; refused otherwise (ValueError
        naming the parameter).
    compensate_lead : bool
        Pre-shape the leg commands by the inverse of the legs' modelled response
        (:mod:`.lead`, beyond the report); the compensations' estimate then models the legs
        under it.
    compensate_predict : bool
        Rotate the measured and the static wrench (and the compensations' wrenches) with the
        predicted actual pose, the command pose through the model of the legs and the sensor's
        filter, instead of the command pose (beyond the report).
    leg_model_gain_scale, leg_model_delay_s : float
        The compensations' model of the legs: their loop gains times the scale, and a delay
        added, s (1 and 0: the legs as the parameters say; a robustness study's errors).
    leg_model_gains_per_s : (float or None, float or None)
        The model's velocity-loop gains K_L extending and retracting, 1/s (before the scale);
        None: those of the default leg loops at ``leg_kp`` (the report's valve gains).
    lead_cutoff_hz : float
        The corner of the lead's low-pass on the acceleration term, Hz (0: none).
    lead_limit_m : float or None
        The largest correction of one leg's command, m; None: the error at which the D/A
        saturates at ``leg_kp`` (68.9 mm at Kp 8500), so that the correction alone never asks
        for more than the valve's saturated current.
    lead_adapt : bool
        Identify the legs' lag from their tracking error and adapt the lead's gains to it
        (:mod:`.identify`; needs ``compensate_lead``). The model's gains over
        ``lead_adapt_tuning`` are the prior.
    lead_adapt_tuning : float
        The lead's gains over the identified ones (the case's tuning).
    lead_adapt_forgetting_s : float
        The identifier's forgetting time, s.
    admittance_form : str
        "auto", "modal" or "physical" (:func:`.admittance.discretize`).
    admittance_initial_velocity : array_like, (6,)
        Initial rate of the admittance coordinates, m/s and rad/s.
    sensor_file : str
        Sensor data file for S_proc; empty: the built-in one.
    calibration_file : str
        Calibration file whose bias is subtracted; empty: ``calibration_bias``.
    calibration_bias : array_like, (6,)
        Channel bias, counts, when no calibration file is given.
    calibration_samples : int
        Samples per channel of the calibration mode (report 2.3: 100).
    robot : str
        Robot data file or built-in name for the gravity compensation; empty: no robot.
    payload_mass_kg, payload_distance_m : float
        The payload the robot carries (:func:`..manipulator.model.payload_at`), as the robot
        FMU's ``payload.mass`` and ``payload.distance`` say.
    gravity : bool
        Compensate 9.81 m/s^2 along -Z of {I} (components/environment.py).
    mounting_file : str
        Mounting file; empty: the built-in one.
    ramp_displacement, ramp_start_s, ramp_duration_s, sine_amplitude, sine_frequency_hz
        The trajectory (report C.8-C.10, :class:`.trajectory.TrajectoryParams`).
    leg_kp : float
        Kp of the leg loops commanded (the limits derive from it; must be the actuators').
    leg_speed_limit_m_s, position_error_limit_m, piston_area_m2, rated_flow_m3_s : float or None
        Safety limits; None derives them (:func:`.limits.derive_limits`).
    actuator_margin_m : float
        Stand-off of the actuator-limits check from each end stop, m.

    Returns
    -------
    ControllerParams
    """
    trajectory = TrajectoryParams(
        ramp_displacement=ramp_displacement, ramp_start_s=ramp_start_s, ramp_duration_s=ramp_duration_s,
        sine_amplitude=sine_amplitude, sine_frequency_hz=sine_frequency_hz)
    safety = derive_limits(
        ServoParams.from_geometry(geometry, kp=leg_kp), leg_speed_limit_m_s=leg_speed_limit_m_s,
        position_error_limit_m=position_error_limit_m, piston_area_m2=piston_area_m2,
        rated_flow_m3_s=rated_flow_m3_s, actuator_margin_m=actuator_margin_m)
    mounting = load_mounting(mounting_file) if mounting_file else DEFAULT_MOUNTING
    s_proc = (sensor_core.s_proc(sensor_core.load_sensor_params(sensor_file)) if sensor_file
              else DEFAULT_S_PROC)
    bias = (calibration.load_calibration(calibration_file).bias_counts if calibration_file
            else calibration_bias)
    robot_model = payload_at(load_robot(robot), payload_mass_kg, payload_distance_m) if robot else None
    gravity_params = GravityParams(robot=robot_model, mounting=mounting,
                                   gravity_I=[0.0, 0.0, -GRAVITY_M_S2 if gravity else 0.0])
    emulated = _emulated(emulated, admittance_file)
    legs_model = _LegModel(geometry, leg_kp, period_s, sensor_file, leg_model_gain_scale, leg_model_delay_s,
                           leg_model_gains_per_s)
    lead = legs_model.lead(lead_cutoff_hz, lead_limit_m) if compensate_lead else None
    if lead_adapt and lead is None:
        raise ValueError("compensate.lead.adapt adapts the lead: it needs compensate.lead")
    identify = (identify_mod.IdentifyParams(lead, float(lead_adapt_tuning), float(lead_adapt_forgetting_s))
                if lead_adapt else None)
    if compensate_robot:
        _check_compensate_robot(mode, emulated, robot)
    if emulated is not None and emulated.asks_for_the_rule:
        model = None    # the rule's modes are settled by the application before a run (core.py)
    elif emulated is not None:
        data = emulated.selected()
        model = admittance.modal_model(data.omega_rad_s, data.damping_ratio,
                                       emulation.modes_at_P(data.phi, mounting.flange_origin_P),
                                       source=str(emulated.source.path),
                                       description="modes of an emulated structure at the robot's flange, at {P}")
    elif admittance_file:
        model = admittance.load_admittance_model(admittance_file)
    else:
        model = admittance.DEFAULT_MODEL
    felt_response = (legs_model.response(compensate_robot, lead)
                     if compensate_plates or compensate_robot else None)
    pose_response = legs_model.response(False, lead, pose=True) if compensate_predict else None
    leg_response = None
    if identify is not None and (felt_response is not None or pose_response is not None):
        # the estimate and the prediction follow the identified gains (emulation.LegResponse):
        # from the start in the coordinates their rebuilds keep
        leg_response = legs_model.adapted(compensate_robot, lead, felt_response is not None,
                                          pose_response is not None)
        felt_response, pose_response = leg_response.filters(legs_model.mean_gain())
    return core.ControllerParams(
        geometry=geometry, period_s=period_s, trajectory=trajectory, safety=safety,
        round_commands=round_commands, mode=mode,
        initial_pose=np.asarray(geometry.home_pose) + initial_offset,
        admittance_model=model, admittance_xd0=admittance_initial_velocity,
        admittance_form=admittance_form, emulated=emulated,
        force=force.force_params(mounting=mounting, bias_counts=bias, S_proc=s_proc),
        gravity=gravity_params, calibration_samples=calibration_samples, compensate_plates=compensate_plates,
        compensate_robot=compensate_robot,
        platform_response=felt_response, lead=lead, identify=identify, pose_response=pose_response,
        leg_response=leg_response)


def _emulated(emulated: ModalSelection | None, admittance_file: str) -> ModalSelection | None:
    """The emulated structure asked for: ``emulated`` when it names one, else a modal data file
    given as ``admittance_file`` (the older spelling) with ``emulated``'s selection."""
    if emulated is not None and emulated.source:
        if admittance_file:
            raise ValueError(f"admittance.file ({admittance_file!r}) and the emulated structure "
                             f"({emulated.source.path}) both give the admittance model: give one")
        return emulated
    if admittance_file and is_modal_data_file(admittance_file):
        emulated = emulated or ModalSelection(ModalSource())
        return dataclasses.replace(emulated, source=ModalSource(file=str(admittance_file)))
    return None


def _check_compensate_robot(mode: str, emulated: ModalSelection | None, robot: str) -> None:
    """Refuse ``compensate.robot`` where there is nothing it could mean: one message naming it."""
    why = []
    if mode != "admittance":
        why.append(f"admittance mode (mode is {mode!r})")
    if emulated is None:
        why.append("an emulated structure (modal.configuration or modal.file; the admittance model is not "
                   "the modes of a structure)")
    if not robot:
        why.append("a robot (the robot parameter is empty): its mass data are what it compensates")
    if why:
        raise ValueError("compensate.robot (the robot's inertia in the admittance's modal mass) needs "
                         + "; ".join(why))


class _LegModel:
    """The compensations' model of the default leg loops at ``leg_kp`` (the mean of the extending
    and retracting loop gains, filter 1, the sensor's filter; :func:`.emulation.platform_response`),
    its gains times ``gain_scale`` and ``delay_s`` added."""

    def __init__(self, geometry, leg_kp: float, period_s: float, sensor_file: str, gain_scale: float,
                 delay_s: float, gains_per_s=(None, None)):
        if not (np.isfinite(gain_scale) and gain_scale > 0 and np.isfinite(delay_s)):
            raise ValueError(f"the compensations' leg model needs a gain scale > 0 and a finite delay, got "
                             f"{gain_scale!r} and {delay_s!r} s")
        if any(g is not None and not (np.isfinite(g) and g > 0) for g in gains_per_s):
            raise ValueError(f"the compensations' leg model's loop gains must be > 0, got {list(gains_per_s)}")
        self.servo = ServoParams.from_geometry(geometry, kp=leg_kp)
        self.gains = dict(zip(("extend", "retract"), gains_per_s))
        self.period_s, self.gain_scale, self.delay_s = period_s, float(gain_scale), float(delay_s)
        self.sensor = sensor_core.load_sensor_params(sensor_file) if sensor_file else DEFAULT_SENSOR
        self.reference = next(f for f in self.servo.filters if f.location == "reference")

    def gain(self, direction: str) -> float:
        given = self.gains[direction]
        return self.gain_scale * (loop_gain_per_s(self.servo, direction) if given is None else given)

    def lead(self, cutoff_hz: float, limit_m: float | None) -> lead_mod.LeadParams:
        """The lead's parameters (:mod:`.lead`): this model's gains, its reference filters' series,
        half the control period and the model's delay."""
        den = np.ones(1)
        for f in self.servo.filters:
            if f.location == "reference":
                den = np.polymul(den, _signal().butter(f.order, f.cutoff_rad_s, analog=True)[1])
        den = den[::-1] / den[-1]            # 1 + f1 s + f2 s^2 + ...
        series = (float(den[1]) if len(den) > 1 else 0.0, float(den[2]) if len(den) > 2 else 0.0)
        if limit_m is None:
            limit_m = saturation_error_counts(self.servo) / self.servo.counts_per_m
        return lead_mod.LeadParams(self.gain("extend"), self.gain("retract"), self.servo.valve_tau_s, series,
                                   0.5 * self.period_s + self.delay_s, self.period_s, float(cutoff_hz),
                                   float(limit_m))

    def response(self, acceleration_filters: bool, lead: lead_mod.LeadParams | None, pose: bool = False):
        """How the platform and the sensor follow a commanded acceleration (or, with ``pose``, a
        commanded pose, without the acceleration filters); with ``acceleration_filters`` the
        loops' filters on the leg accelerations (filter 3), which the robot's base acceleration
        and so the sensor see, are in it too. The plates' estimate without the robot's
        compensation leaves them out (as committed with the plates' compensation; its goldens
        hold that estimate)."""
        gain = self.mean_gain()
        return emulation.platform_response(
            self.period_s, gain, self.servo.valve_tau_s, self.reference.cutoff_rad_s, self._sensor_cutoff_hz(),
            list(self._acceleration_filters()) if acceleration_filters and not pose else (),
            None if lead is None else lead_mod.transfer(lead, gain), self.delay_s)

    def mean_gain(self) -> float:
        """The one loop gain of the estimate and the prediction: the mean of the two directions'."""
        return 0.5 * (self.gain("extend") + self.gain("retract"))

    def adapted(self, acceleration_filters: bool, lead: lead_mod.LeadParams | None, felt: bool,
                pose: bool) -> emulation.LegResponse:
        """:meth:`response`'s model, rebuilt at any gain (:class:`.emulation.LegResponse`): what the
        estimate and the prediction use with the lead adapted."""
        return emulation.LegResponse(
            self.period_s, self.servo.valve_tau_s, self.reference.cutoff_rad_s, self._sensor_cutoff_hz(),
            self._acceleration_filters() if acceleration_filters else (), lead, self.delay_s, felt, pose)

    def _acceleration_filters(self) -> tuple:
        """The servo's filters on the leg accelerations (filter 3) as (order, cut-off rad/s)."""
        return tuple((f.order, f.cutoff_rad_s) for f in self.servo.filters if f.location == "acceleration")

    def _sensor_cutoff_hz(self) -> float:
        return self.sensor.filter_design.cutoff_rad_s / (2 * np.pi)
