"""The controller core's parameters (:class:`ControllerParams`): what a scenario sets, checked
and settled when built, before any step (an unknown mode, admittance without a model or
without force parameters, collection without force parameters, force and gravity parameters
from different mounting files, a compensation without what it needs).

Each check has its job's function: the choices (mode, period, limits), the initial pose and
the admittance model, the force measurement, the compensations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..arrays import read_only
from ..modal.structure import ModalSelection
from ..stewart.geometry import StewartGeometry, load_geometry
from ..stewart.servo_params import ServoParams
from . import admittance as adm
from . import calibration as cal
from . import force as fm
from .emulation import LegResponse, plates_rigid_body
from .gravity import GravityParams
from .identify import IdentifyParams
from .lead import LeadParams
from .limits import SafetyLimits, derive_limits
from .modes import MODES
from .trajectory import TrajectoryParams, ramp_steps

__all__ = ["MODES", "ControllerParams"]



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
        Limits not held in the geometry file (:func:`.limits.derive_limits`); None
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
    lead : LeadParams or None
        Pre-shape the leg commands by the inverse of the legs' modelled response (:mod:`.lead`);
        None: the legs get the command pose's lengths, as on the hardware.
    pose_response : DiscreteFilter or None
        Rotate the measured and the static wrench (and the compensations') with the predicted
        actual pose, the command pose through this filter (static gain 1,
        :func:`.emulation.platform_response`), instead of the command pose; None: the command
        pose, as on the hardware.
    identify : IdentifyParams or None
        Adapt the lead's gains to the legs' lag identified from their tracking error
        (:mod:`.identify`); needs the lead. None: the lead's model as given.
    leg_response : LegResponse or None
        With ``identify``: the legs' model ``platform_response`` and ``pose_response`` are built
        from (:class:`.emulation.LegResponse`, at the lead's mean gain), rebuilt as the identified
        gains move; None: they stay as built.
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
    # beyond the report: the leg commands pre-shaped by the legs' inverse response (.lead); off as
    # on the hardware
    lead: LeadParams | None = None
    # beyond the report: the wrenches rotated with the predicted actual pose; off (the command
    # pose) as on the hardware
    pose_response: object | None = None
    # beyond the report: the lead's gains identified from the legs' tracking error (.identify);
    # off (the lead's fixed model)
    identify: IdentifyParams | None = None
    # beyond the report: with identify, the model platform_response and pose_response were built
    # from, rebuilt as the identified gains move (.emulation.LegResponse); None: built once
    leg_response: LegResponse | None = None
    admittance: adm.AdmittanceParams | None = field(default=None, init=False)
    _plates: tuple | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        _check_choices(self)
        _settle_initial_pose_and_model(self)
        _check_measurement(self)
        _check_compensations(self)

    @property
    def estimates_felt_acceleration(self) -> bool:
        """True when a compensation needs the estimate of the acceleration the sensor feels."""
        return self._plates is not None or self.compensate_robot

    @property
    def measures_wrench(self) -> bool:
        """True when steps run the force measurement (all modes but calibration, with force)."""
        return self.force is not None and self.mode != "calibration"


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


def _check_choices(p: ControllerParams) -> None:
    """The mode, the period, the safety limits (derived when not given), the trajectory's grid
    and the calibration's sample count."""
    if p.mode not in MODES:
        raise ValueError(f"unknown controller mode {p.mode!r}; expected one of {', '.join(MODES)}")
    h = float(p.period_s)
    if not (math.isfinite(h) and h > 0.0):
        raise ValueError(f"period_s must be finite and > 0, got {p.period_s!r}")
    object.__setattr__(p, "period_s", h)
    if p.safety is None:
        object.__setattr__(p, "safety", derive_limits(ServoParams.from_geometry(p.geometry)))
    ramp_steps(p.trajectory, h)  # refuses ramps off the step grid, at load time
    cal.CalibrationParams(p.calibration_samples)  # refuses a bad sample count


def _settle_initial_pose_and_model(p: ControllerParams) -> None:
    """The initial pose (home unless given) and, in admittance mode, the model's initial
    displacement (one of the two, or both consistent) and its discretisation."""
    home = np.asarray(p.geometry.home_pose, dtype=float)
    given_pose = p.initial_pose is not None
    pose = np.array(home if not given_pose else p.initial_pose, dtype=float).reshape(-1)
    if pose.shape != (6,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"initial_pose must be 6 finite numbers, got {pose.tolist()}")
    x0 = _opt_vec6("admittance_x0", p.admittance_x0)
    xd0 = _opt_vec6("admittance_xd0", p.admittance_xd0)
    unsettled = p.emulated is not None and p.emulated.asks_for_the_rule
    if p.mode == "admittance":
        if p.admittance_model is None and not unsettled:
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
            object.__setattr__(p, "admittance", adm.discretize(p.admittance_model, p.period_s, p.admittance_form,
                                                               x0=x0, xd0=xd0))
    object.__setattr__(p, "admittance_x0", x0)
    object.__setattr__(p, "admittance_xd0", xd0)
    object.__setattr__(p, "initial_pose", read_only(pose))


def _check_measurement(p: ControllerParams) -> None:
    """Force measurement where the mode needs it, and one mounting for it and the gravity
    compensation."""
    if p.mode in ("admittance", "collection") and p.force is None:
        raise ValueError(f"{p.mode} mode needs force measurement parameters "
                         "(force.force_params: C_proc or S_proc, the calibration bias, the mounting)")
    if p.force is not None and not isinstance(p.force, fm.ForceParams):
        raise TypeError("force must be a ForceParams (force.force_params)")
    if not isinstance(p.gravity, GravityParams):
        raise TypeError("gravity must be a GravityParams")
    if p.force is not None and not _same_mounting(p.force, p.gravity):
        raise ValueError("force measurement and gravity compensation use different mountings "
                         "(sensor frame); both must come from the same mounting file")


def _check_compensations(p: ControllerParams) -> None:
    """What each compensation needs (beyond the report, :mod:`.emulation`)."""
    if p.compensate_plates:
        if p.platform_response is None:
            raise ValueError("compensate_plates needs platform_response (emulation.platform_response)")
        object.__setattr__(p, "_plates", plates_rigid_body(p.gravity.mounting))
    if p.compensate_robot:
        if p.mode != "admittance" or (p.admittance_model is not None
                                      and p.admittance_model.kind != "modal"):
            raise ValueError("compensate_robot needs admittance mode with modal data as the admittance model "
                             f"(the robot joins its modal mass); mode {p.mode!r}"
                             + ("" if p.mode != "admittance" else f", {p.admittance_model.kind} data"))
        if p.gravity.robot is None:
            raise ValueError("compensate_robot needs the robot model (gravity.robot)")
        if p.platform_response is None:
            raise ValueError("compensate_robot needs platform_response (emulation.platform_response)")
    if p.lead is not None and not isinstance(p.lead, LeadParams):
        raise TypeError("lead must be a LeadParams (lead.LeadParams)")
    if p.identify is not None and (not isinstance(p.identify, IdentifyParams) or p.identify.lead != p.lead):
        raise ValueError("identify (the lead adapted) needs the lead (lead) it was built for")
    if p.leg_response is not None:
        if not isinstance(p.leg_response, LegResponse) or p.identify is None:
            raise ValueError("leg_response (the estimate and the prediction adapted) needs identify (the lead "
                             "adapted) and an emulation.LegResponse")
        if p.leg_response.felt != (p.platform_response is not None) or \
                p.leg_response.pose != (p.pose_response is not None):
            raise ValueError("leg_response must model the filters the controller has (platform_response, "
                             "pose_response)")
    if p.pose_response is not None and not p.measures_wrench:
        raise ValueError("the predicted pose (pose_response) rotates the measured wrench: it needs force "
                         f"measurement in a mode that measures (mode {p.mode!r})")
