"""FMU adapter of the VES control software (``controller``), every mode of testPlatform.c.

Maps FMI variables to :mod:`.core`; no physics here. Modes (report 2.3): ``trajectory``
(ramp and sine, C.8-C.10), ``admittance`` (force measurement, gravity compensation and
the admittance model of ``admittance.file`` drive the platform, 4.2.2), ``calibration``
(platform held, 100 sensor samples averaged; the result is output and, if
``calibration.output`` names a file, written there) and ``collection`` (platform held,
wrench measured). The sensor matrix comes from ``sensor.file`` (the sensor FMU's data
file), the bias from ``calibration.file`` (a calibration run's output) or, without one,
from ``calibration.bias``; gravity compensation uses the ``robot`` data file (the robot
FMU's) and the mounting file.

The control period is the FMU's communication step (the scenario's ``step``): the core is
built for the default 1/100 s at initialization and rebuilt for the actual step at the
first ``doStep`` (the initial outputs do not depend on the period). Trajectory time
counts control steps from the start of the run. The parameters are built from the
parameter values by :func:`.setup.controller_params`.
"""
from __future__ import annotations

from ..facts import FACTS
from ..fmu_adapter import (POSE_LABELS, POSE_RATE_UNITS, POSE_UNITS, TWIST_DOT_LABELS, TWIST_DOT_UNITS,
                           TWIST_LABELS, TWIST_UNITS, WRENCH_LABELS, WRENCH_UNITS, CoreAdapter, Var, vector)
from ..manipulator.model import PAYLOAD_DISTANCE_M
from ..modal.structure import ModalSelection, ModalSource
from ..stewart.fmu_support import DEFAULT_GEOMETRY, GEOMETRY_FILE, geometry_of
from . import calibration, core, identify, setup
from .limits import ACTUATOR_MARGIN_M
from .safety import CHECK_ORDER, SafetyCode

MAX_JOINTS = 7

_HOME_COUNTS = setup.home_leg_counts(DEFAULT_GEOMETRY)
#: The limits in use, published as calculated parameters: (variable, SafetyLimits field, what, unit).
_EFFECTIVE_LIMITS = (
    ("leg_speed_limit", "leg_speed_limit_m_s", "Velocity check limit", "m/s"),
    ("position_error_limit", "position_error_limit_m", "Position error check limit", "m"),
    ("piston_area", "piston_area_m2", "Flow check piston area", "m2"),
    ("rated_flow", "rated_flow_m3_s", "Flow check rated flow", "m3/s"),
)
_CODES = ", ".join(f"{int(c)} {c.name.lower()}" for c in SafetyCode)


class Controller(CoreAdapter):
    MODEL_NAME = "controller"
    DESCRIPTION = ("VES control software (report 2.3, appendix C): trajectory generation "
                   "C.8-C.10, inverse kinematics C.11-C.12, safety checks, leg communication C.13")
    DEFAULT_STEP = "1/100"
    VARIABLES = [
        GEOMETRY_FILE,
        Var("mode", "string", "parameter",
            "testPlatform.c mode (report 2.3): " + ", ".join(core.MODES), start="trajectory"),
        Var("round_commands", "boolean", "parameter",
            "Send whole transducer counts to the legs (report C.13)", start=True),
        *vector("initial.offset", 6, "real", "parameter",
                "Initial pose relative to the geometry's home pose (admittance: the initial displacement)",
                POSE_UNITS, 0.0, POSE_LABELS),
        Var("admittance.file", "string", "parameter",
            "Admittance model file (TOML: [physical] M, C, K or [modal] omega, zeta, Phi; report C.2-C.7); "
            "empty: report table 4.1 (a modal data file here is read as modal.file, deprecated)", start=""),
        Var("modal.configuration", "string", "parameter",
            "The emulated structure (instead of admittance.file): a built-in configuration of the SRMS, "
            "the srms FMU's modes at the robot's flange; empty: none", start=""),
        Var("modal.file", "string", "parameter",
            "The emulated structure's modal data file (the srms FMU's format), used instead of the configuration",
            start=""),
        Var("modal.modes", "integer", "parameter",
            "Emulated modes kept, lowest first (0: all; -1: the emulation rule's, settled by ves-cosim before a "
            "run, refused at initialization otherwise; the srms FMU's selection)", start=0, aliases=("admittance.modes",)),
        Var("modal.max_frequency", "real", "parameter",
            "Keep only the emulated modes at or below this frequency (0: no limit)", "Hz", 0.0,
            aliases=("admittance.max_frequency",)),
        Var("compensate.plates", "boolean", "parameter",
            "Add the inertial wrench of the plates above the load cells, under the commanded motion, back to "
            "the dynamic wrench (beyond the report; the hardware does not)", start=False),
        Var("compensate.robot", "boolean", "parameter",
            "Add the robot's inertial wrench, under the commanded motion, back to the dynamic wrench and carry "
            "the robot in the admittance's augmented modal mass I + Phi^T M_rb(q) Phi instead (report eq 3.12; "
            "beyond the report; needs an emulated structure (modal.configuration or modal.file), a robot and robot.q)", start=False),
        Var("compensate.lead", "boolean", "parameter",
            "Pre-shape the leg commands by the inverse of the legs' modelled response (phase lead: the leg's "
            "length, rate and acceleration of the command pose, its valve direction's loop gain, filter 1 and the "
            "command's hold; beyond the report); the compensations' estimate then models the legs under it",
            start=False),
        Var("compensate.lead.cutoff", "real", "parameter",
            "The corner of the lead's low-pass on its acceleration term (which carries the measured wrench's "
            "noise); 0: none", "Hz", setup.LEAD_CUTOFF_HZ),
        Var("compensate.lead.limit", "real", "parameter",
            "The largest correction of one leg's command by the lead; 0: derived (the D/A saturation "
            "error at leg.kp)", "m", 0.0),
        Var("compensate.lead.adapt", "boolean", "parameter",
            "Identify the legs' lag from their tracking error (the sent command against the measured lengths, "
            "per valve direction, pooled over the legs, forgetting) and adapt the lead's gains to it; the "
            "leg model's gains over compensate.lead.adapt.tuning are the prior (beyond the report)", start=False),
        Var("compensate.lead.adapt.tuning", "real", "parameter",
            "The adapted lead's gains over the identified ones (the case's tuning)", "1", 1.0),
        Var("compensate.lead.adapt.forgetting", "real", "parameter",
            "The identifier's forgetting time", "s", 5.0),
        Var("compensate.lead.adapt.gain_extend", "real", "output",
            "The legs' velocity-loop gain extending as identified (before the tuning; the prior while the legs "
            "have not moved enough; 0 without compensate.lead.adapt)", "1/s"),
        Var("compensate.lead.adapt.gain_retract", "real", "output",
            "The legs' velocity-loop gain retracting as identified (as compensate.lead.adapt.gain_extend)",
            "1/s"),
        Var("compensate.lead.adapt.lag_extend", "real", "output",
            "The legs' lag behind the sent command extending as measured (the prior's while the legs have not "
            "moved enough; 0 without compensate.lead.adapt)", "s"),
        Var("compensate.lead.adapt.lag_retract", "real", "output",
            "The legs' lag behind the sent command retracting as measured (as compensate.lead.adapt.lag_extend)",
            "s"),
        Var("compensate.predict", "boolean", "parameter",
            "Rotate the measured and the static wrench (and the compensations') with the predicted actual pose "
            "(the command pose through the model of the legs and the sensor's filter) instead of the command pose "
            "(beyond the report)", start=False),
        Var("compensate.leg_model.gain_scale", "real", "parameter",
            "The compensations' model of the legs (lead, estimate, prediction): their loop gains times this "
            "(1: as the legs' parameters give them)", "1", 1.0),
        Var("compensate.leg_model.loop_gain_extend", "real", "parameter",
            "The compensations' model of the legs: the velocity-loop gain extending, before the scale; 0: derived "
            "(leg.kp and the report's valve gain, 17.4 1/s at Kp 8500)", "1/s", 0.0),
        Var("compensate.leg_model.loop_gain_retract", "real", "parameter",
            "The compensations' model of the legs: the velocity-loop gain retracting, before the scale; 0: derived "
            "(11.3 1/s at Kp 8500)", "1/s", 0.0),
        Var("compensate.leg_model.delay", "real", "parameter",
            "The compensations' model of the legs: a delay added to them (0: none)", "s", 0.0),
        Var("admittance.form", "string", "parameter",
            "State space of the admittance model: auto, modal or physical", start="auto"),
        *vector("admittance.initial_velocity", 6, "real", "parameter",
                "Initial rate of the admittance coordinates ({P} origin and angles, in {I})", POSE_RATE_UNITS, 0.0, POSE_LABELS),
        Var("sensor.file", "string", "parameter",
            "Sensor data file for C_proc = S_proc^-1 (report C.1); empty: components/sensor/sensor.toml",
            start="", fact=FACTS["sensor_file"]),
        Var("calibration.file", "string", "parameter",
            "Calibration file whose bias is subtracted (written by a calibration run); empty: calibration.bias",
            start=""),
        *vector("calibration.bias", 6, "real", "parameter",
                "Channel bias subtracted when no calibration file is given", "count", 0.0, WRENCH_LABELS),
        Var("calibration.output", "string", "parameter",
            "Calibration mode: file to write the bias and standard deviation to (relative: in the run's output "
            "folder); empty: none", start="", output_file=True),
        Var("calibration.samples", "integer", "parameter",
            "Calibration mode: samples per channel (report 2.3: 100)", start=100),
        Var("robot", "string", "parameter",
            "Robot data file or built-in name for gravity compensation (the robot FMU's); empty: no robot",
            start="", fact=FACTS["robot"]),
        Var("payload.mass", "real", "parameter",
            "Payload the robot carries at its tool flange (gravity compensation, compensate.robot; the robot "
            "FMU's)", "kg", 0.0, fact=FACTS["payload_mass"]),
        Var("payload.distance", "real", "parameter",
            "Payload's distance along the robot's last joint axis (the robot FMU's)", "m", PAYLOAD_DISTANCE_M,
            fact=FACTS["payload_distance"]),
        Var("gravity", "boolean", "parameter",
            "Compensate gravity (9.81 m/s2 along -Z of {I}); false for space", start=True, fact=FACTS["gravity"]),
        Var("mounting.file", "string", "parameter",
            "Mounting file (sensor frame, plates); empty: components/stewart/mounting.toml", start="",
            fact=FACTS["mounting_file"]),
        *vector("trajectory.ramp.displacement", 6, "real", "parameter",
                "Ramp displacement from the initial pose, report C.8", POSE_UNITS, 0.0, POSE_LABELS),
        Var("trajectory.ramp.start", "real", "parameter",
            "Ramp start time, a whole number of control periods", "s", 0.0),
        Var("trajectory.ramp.duration", "real", "parameter",
            "Ramp duration t_final, report C.8 (N = t_final / period steps)", "s", 1.0),
        *vector("trajectory.sine.amplitude", 6, "real", "parameter",
                "Sine amplitude A_i, report C.10", POSE_UNITS, 0.0, POSE_LABELS),
        *vector("trajectory.sine.frequency", 6, "real", "parameter",
                "Sine frequency f_i, report C.10", "Hz", 0.0, POSE_LABELS),
        Var("leg.kp", "real", "parameter",
            "Kp of the leg PD loops this controller commands (report 2.4); the position-error limit "
            "derives from it, so it must equal the actuators' kp (bind both to one shared parameter)",
            "1", setup.DEFAULT_LEG_KP, fact=FACTS["leg_kp"]),
        Var("safety.leg_speed_limit", "real", "parameter",
            "Velocity check: largest commanded leg rate; 0: derived (the retraction saturation speed)",
            "m/s", 0.0),
        Var("safety.position_error_limit", "real", "parameter",
            "Position error check: largest |commanded - measured| leg length; 0: derived "
            "(2 x the D/A saturation error at leg.kp)", "m", 0.0),
        Var("safety.actuator_margin", "real", "parameter",
            "Actuator limits check: stand-off from each leg end stop", "m", ACTUATOR_MARGIN_M),
        Var("safety.piston_area", "real", "parameter",
            "Flow check: effective piston area; 0: derived (assumption: 2 in bore)", "m2", 0.0),
        Var("safety.rated_flow", "real", "parameter",
            "Flow check: rated valve flow; 0: derived (1.1 x the flow at the saturated current extending)",
            "m3/s", 0.0),
        *[Var(f"safety.effective.{name}", "real", "calculatedParameter",
              f"{what} in use (given or derived at initialization)", unit, init_depends_on_inputs=False)
          for name, _, what, unit in _EFFECTIVE_LIMITS],
        *vector("leg.counts", 6, "real", "input",
                "Measured leg length, Temposonics counts (leg host read-back, report C.13)", "count",
                _HOME_COUNTS),
        Var("panic", "boolean", "input", "Panic button or floor mat: stops the motion", start=False),
        *vector("adc", 6, "real", "input", "Force-sensor A/D channels (report C Force Measurement)", "count",
                0.0, WRENCH_LABELS),
        *vector("robot.q", MAX_JOINTS, "real", "input", "Robot joint angles for gravity compensation", "rad",
                0.0, [str(i) for i in range(1, MAX_JOINTS + 1)]),
        *vector("leg.command", 6, "real", "output",
                "Leg command, counts (report C.13 LegCommand)", "count", init_depends_on_inputs=False),
        *vector("command.pose", 6, "real", "output",
                "Commanded platform pose {P} in {I}", POSE_UNITS, labels=POSE_LABELS, init_depends_on_inputs=False),
        *vector("command.velocity", 6, "real", "output",
                "Commanded platform velocity (v, omega) in {I}", TWIST_UNITS, labels=TWIST_LABELS,
                init_depends_on_inputs=False),
        *vector("command.acceleration", 6, "real", "output",
                "Commanded platform acceleration (a, omega_dot) in {I}", TWIST_DOT_UNITS,
                labels=TWIST_DOT_LABELS, init_depends_on_inputs=False),
        Var("safety.ok", "boolean", "output", "False once any safety check has tripped (latched)",
            init_depends_on_inputs=False),
        *vector("wrench.measured_S", 6, "real", "output",
                "Measured wrench in the sensor frame: C_proc (adc - bias), about the {S} origin, in {S}",
                WRENCH_UNITS, labels=WRENCH_LABELS, former_name="wrench.sensor"),
        *vector("wrench.measured", 6, "real", "output",
                "Measured wrench (bias removed, C_proc applied), about the {P} origin, in {I}", WRENCH_UNITS,
                labels=WRENCH_LABELS),
        *vector("wrench.gravity", 6, "real", "output",
                "Gravity compensation: static wrench of robot and plates, about the {P} origin, in {I}",
                WRENCH_UNITS, labels=WRENCH_LABELS, former_name="wrench.static"),
        *vector("wrench.dynamic", 6, "real", "output",
                "Dynamic wrench (measured - static) driving the admittance model, about the {P} origin, in {I}",
                WRENCH_UNITS, labels=WRENCH_LABELS),
        *vector("calibration.mean", 6, "real", "output", "Calibration: channel mean of the samples", "count",
                labels=WRENCH_LABELS),
        *vector("calibration.std", 6, "real", "output", "Calibration: channel standard deviation", "count",
                labels=WRENCH_LABELS),
        Var("calibration.done", "boolean", "output", "Calibration: all samples taken"),
        Var("safety.code", "integer", "output",
            f"First tripped safety check: {_CODES}; checked in the order "
            + ", ".join(c.name.lower() for c in CHECK_ORDER), init_depends_on_inputs=False,
            value_names=tuple((int(c), c.name.lower().replace("_", " ")) for c in SafetyCode)),
    ]

    CORE = core
    INPUTS = core.ControllerInputs
    PERIOD_DEPENDENT = True
    OUTPUT_MAP = {
        "leg_command": "leg.command", "command_pose": "command.pose", "command_twist": "command.velocity",
        "command_twist_dot": "command.acceleration", "safety_ok": "safety.ok", "safety_code": "safety.code",
        "wrench_measured_S": "wrench.measured_S", "wrench_measured": "wrench.measured",
        "wrench_gravity": "wrench.gravity", "wrench_dynamic": "wrench.dynamic",
        "calibration_mean": "calibration.mean", "calibration_std": "calibration.std",
        "calibration_done": "calibration.done",
    }

    def parameters(self, period_s: float) -> core.ControllerParams:
        given = lambda name: self.scalar(name) or None  # noqa: E731 (0: derive)
        return setup.controller_params(
            geometry=geometry_of(self), period_s=period_s, mode=self.string("mode"),
            round_commands=self.boolean("round_commands"), initial_offset=self.vec("initial.offset", 6),
            admittance_file=self.string("admittance.file"), admittance_form=self.string("admittance.form"),
            admittance_initial_velocity=self.vec("admittance.initial_velocity", 6),
            sensor_file=self.string("sensor.file"), calibration_file=self.string("calibration.file"),
            calibration_bias=self.vec("calibration.bias", 6),
            calibration_samples=self.integer("calibration.samples"), robot=self.string("robot"),
            payload_mass_kg=self.scalar("payload.mass"), payload_distance_m=self.scalar("payload.distance"),
            gravity=self.boolean("gravity"), mounting_file=self.string("mounting.file"),
            ramp_displacement=self.vec("trajectory.ramp.displacement", 6),
            ramp_start_s=self.scalar("trajectory.ramp.start"),
            ramp_duration_s=self.scalar("trajectory.ramp.duration"),
            sine_amplitude=self.vec("trajectory.sine.amplitude", 6),
            sine_frequency_hz=self.vec("trajectory.sine.frequency", 6),
            leg_kp=self.scalar("leg.kp"), leg_speed_limit_m_s=given("safety.leg_speed_limit"),
            position_error_limit_m=given("safety.position_error_limit"),
            piston_area_m2=given("safety.piston_area"), rated_flow_m3_s=given("safety.rated_flow"),
            actuator_margin_m=self.scalar("safety.actuator_margin"),
            emulated=ModalSelection(ModalSource(self.string("modal.configuration"), self.string("modal.file")),
                                    self.integer("modal.modes"), self.scalar("modal.max_frequency")),
            compensate_plates=self.boolean("compensate.plates"),
            compensate_robot=self.boolean("compensate.robot"),
            compensate_lead=self.boolean("compensate.lead"), compensate_predict=self.boolean("compensate.predict"),
            leg_model_gain_scale=self.scalar("compensate.leg_model.gain_scale"),
            leg_model_delay_s=self.scalar("compensate.leg_model.delay"),
            leg_model_gains_per_s=(given("compensate.leg_model.loop_gain_extend"),
                                   given("compensate.leg_model.loop_gain_retract")),
            lead_cutoff_hz=self.scalar("compensate.lead.cutoff"), lead_limit_m=given("compensate.lead.limit"),
            lead_adapt=self.boolean("compensate.lead.adapt"),
            lead_adapt_tuning=self.scalar("compensate.lead.adapt.tuning"),
            lead_adapt_forgetting_s=self.scalar("compensate.lead.adapt.forgetting"))

    @classmethod
    def wiring_problems(cls, params: core.ControllerParams, connected_inputs) -> list[str]:
        """``compensate.robot`` carries the robot in the admittance's modal mass at its joint
        angles: every ``robot.q[i]`` of the robot's joints must be connected."""
        n = params.gravity.n_joints if params.compensate_robot else 0
        missing = [f"robot.q[{i}]" for i in range(1, n + 1) if f"robot.q[{i}]" not in connected_inputs]
        if not missing:
            return []
        return [f"compensate.robot (the robot's inertia in the admittance's modal mass) needs the robot's {n} "
                f"joint angles connected to robot.q (not connected: {', '.join(missing)})"]

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # where the inputs live in the value array, looked up once (read every control step)
        self._leg_counts_at = self._index["leg.counts[1]"]
        self._panic_at = self._index["panic"]
        self._adc_at = self._index["adc[1]"]
        self._q_at = self._index["robot.q[1]"]

    def _own(self, i: int, n: int):
        """A read-only copy of n values from value reference i on (an array of its own)."""
        a = self._x[i:i + n].copy()
        a.setflags(write=False)
        return a

    def inputs(self, t: float) -> core.ControllerInputs:
        n_joints = self.params.gravity.n_joints
        return core.ControllerInputs.of_own_arrays(
            leg_counts=self._own(self._leg_counts_at, 6), panic=bool(self._x[self._panic_at]),
            adc_counts=self._own(self._adc_at, 6), q=self._own(self._q_at, n_joints) if n_joints else None)

    def initialize(self) -> None:
        self._written = False
        super().initialize()
        for name, field, _, _ in _EFFECTIVE_LIMITS:
            self.put(f"safety.effective.{name}", getattr(self.params.safety, field))
        self._put_identified()

    def _put_identified(self) -> None:
        for name, value in identify.report(self.params.identify, self.state.identify).items():
            self.put(f"compensate.lead.adapt.{name}", value)

    def advance(self, t: float, h: float) -> None:
        super().advance(t, h)
        self._put_identified()
        out = self.last_outputs
        if out.calibration_done and not self._written and self.string("calibration.output"):
            # the mean of the unloaded samples is the bias later runs subtract (report 2.3)
            calibration.write_calibration(self.string("calibration.output"), calibration.Calibration(
                bias_counts=out.calibration_mean, std_counts=out.calibration_std,
                samples=self.params.calibration_samples,
                note=f"calibration run of instance {self.instance_name!r}, unloaded sensor"))
            self._written = True
