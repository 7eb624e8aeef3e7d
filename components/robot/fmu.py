"""FMU adapter of the robot on the VES (``robot``): joint motion, Newton-Euler, plates.

Maps FMI variables to :mod:`.core`; no physics here. One FMU serves every robot: it is
sized for seven joints (the DOSS); a robot with fewer joints uses the first n and the
rest must stay held at zero (their outputs are zero). The robot is a data file or a
built-in name (``robot = "puma560"``, ``"doss"``).

Timing: a step from t to t + h samples the platform motion (``base.*``) at t and outputs
the wrenches at t + h for the joint state at t + h and that sampled base motion; at
initialization the outputs use the initial inputs.
"""
from __future__ import annotations

from ..facts import FACTS
from ..fmu_adapter import (INERTIA_LABELS, POSE_LABELS, POSE_UNITS, START_TIME, TWIST_DOT_LABELS,
                           TWIST_DOT_UNITS, TWIST_LABELS, TWIST_UNITS, WRENCH_LABELS, WRENCH_UNITS,
                           XYZ_LABELS, CoreAdapter, Var, vector)
from ..stewart.mounting import DEFAULT_MOUNTING_FILE, load_mounting
from . import core
from ..manipulator import trajectory
from ..manipulator.model import PAYLOAD_DISTANCE_M, load_robot, payload_at

MAX_JOINTS = 7
_MOUNTING = load_mounting()
_JOINTS = [str(i) for i in range(1, MAX_JOINTS + 1)]
_KINDS = ", ".join(trajectory.KINDS)
_JOINT_TABLE = ("initial", "final", "start", "duration", "amplitude", "frequency")


def _wrench(name: str, what: str) -> list[Var]:
    return vector(name, 6, "real", "output", what, WRENCH_UNITS, labels=WRENCH_LABELS)


def _joint_params(name: str, description: str, unit: str, start) -> list[Var]:
    return vector(f"joint.{name}", MAX_JOINTS, "real", "parameter", description, unit, start, _JOINTS)


class Robot(CoreAdapter):
    MODEL_NAME = "robot"
    DESCRIPTION = ("Robot on the VES force sensor (report 2.1, ch. 3, appendix A): joint motion, Newton-Euler "
                   "with the moving platform, adapter and sensor top plates; wrench on the sensor")
    DEFAULT_STEP = "1/2900"
    VARIABLES = [
        Var("robot", "string", "parameter",
            "Robot data file (TOML) or built-in name: puma560, doss", start="puma560", fact=FACTS["robot"]),
        Var("mounting.file", "string", "parameter",
            "Mounting file (sensor frame, plates, flange); empty: components/stewart/mounting.toml", start="",
            fact=FACTS["mounting_file"]),
        Var("gravity", "boolean", "parameter", "Gravity 9.81 m/s2 along -Z of {I}; false for space", start=True,
            fact=FACTS["gravity"]),
        Var("payload.mass", "real", "parameter",
            "Payload at the tool flange, a point mass added to the robot file's own (0: none)", "kg", 0.0,
            fact=FACTS["payload_mass"]),
        Var("payload.distance", "real", "parameter",
            "Payload's distance from the last link frame's origin along the last joint axis (assumed)", "m",
            PAYLOAD_DISTANCE_M, fact=FACTS["payload_distance"]),
        Var("top_plate.mass", "real", "parameter", "Sensor top plate mass (carried by the load cells)", "kg",
            _MOUNTING.top_plate.mass_kg),
        Var("adapter_plate.mass", "real", "parameter", "Robot adapter plate mass", "kg",
            _MOUNTING.adapter_plate.mass_kg),
        Var("joint.motion", "string", "parameter",
            f"Motion of every joint, or one per joint separated by commas: {_KINDS} (report ch. 3: quintic)",
            start="hold"),
        *_joint_params("initial", "Initial angle (hold, quintic, ramp) or offset (sine)", "rad", 0.0),
        *_joint_params("final", "Final angle (quintic, ramp)", "rad", 0.0),
        *_joint_params("start", "Start time of the motion", "s", 0.0),
        *_joint_params("duration", "Duration of the quintic or ramp", "s", 1.0),
        *_joint_params("amplitude", "Sine amplitude", "rad", 0.0),
        *_joint_params("frequency", "Sine frequency", "Hz", 0.0),
        *vector("base.pose", 6, "real", "input", "Platform pose {P} in {I}", POSE_UNITS,
                [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], POSE_LABELS),
        *vector("base.velocity", 6, "real", "input", "Platform velocity (v, omega) in {I}", TWIST_UNITS, 0.0,
                TWIST_LABELS),
        *vector("base.acceleration", 6, "real", "input", "Platform acceleration (a, omega_dot) in {I}",
                TWIST_DOT_UNITS, 0.0, TWIST_DOT_LABELS),
        *_wrench("wrench.sensor", "Wrench of the robot and the plates on the sensor load cells, about the "
                                  "{S} origin, in {S}"),
        *_wrench("wrench.base", "Wrench of the robot on its mounting flange, about the flange origin, in {F} (the robot base frame)"),
        *_wrench("wrench.static", "Gravity-only wrench on the sensor (robot and plates at rest), about the "
                                  "{S} origin, in {S}"),
        *vector("q", MAX_JOINTS, "real", "output", "Joint angle", "rad", labels=_JOINTS),
        *vector("qd", MAX_JOINTS, "real", "output", "Joint rate", "rad/s", labels=_JOINTS),
        *vector("qdd", MAX_JOINTS, "real", "output", "Joint acceleration", "rad/s2", labels=_JOINTS),
        *vector("tau", MAX_JOINTS, "real", "output", "Joint torque (Newton-Euler)", "N.m", labels=_JOINTS),
        Var("mass", "real", "output", "Robot mass (links and payload)", "kg"),
        *vector("com", 3, "real", "output", "Robot centre of mass in the robot base frame", "m",
                labels=XYZ_LABELS),
        *vector("inertia", 6, "real", "output", "Robot inertia about its centre of mass, robot base frame axes",
                "kg.m2", labels=INERTIA_LABELS),
    ]
    CORE = core
    INPUTS = core.RobotInputs
    INPUT_MAP = {"time_s": START_TIME, "base_pose": "base.pose", "base_twist": "base.velocity",
                 "base_twist_dot": "base.acceleration"}
    OUTPUT_MAP = {"wrench_sensor": "wrench.sensor", "wrench_base": "wrench.base",
                  "wrench_static": "wrench.static", "q": "q", "qd": "qd", "qdd": "qdd", "tau": "tau",
                  "mass": "mass", "com": "com", "inertia": "inertia"}

    def parameters(self, period_s: float) -> core.RobotParams:
        model = payload_at(load_robot(self.string("robot")), self.scalar("payload.mass"),
                           self.scalar("payload.distance"))
        if model.n > MAX_JOINTS:
            raise ValueError(f"robot '{model.name}' has {model.n} joints; this FMU is sized for {MAX_JOINTS}")
        mounting_file = self.string("mounting.file")
        mounting = _MOUNTING if not mounting_file or mounting_file == str(DEFAULT_MOUNTING_FILE) \
            else load_mounting(mounting_file)
        table = [self.vec(f"joint.{name}", MAX_JOINTS) for name in _JOINT_TABLE]
        motions = trajectory.motions_from_table(self.string("joint.motion"), model.n, *table)
        return core.RobotParams(
            model=model, trajectory=trajectory.make_trajectory(model, motions),
            mounting=mounting, top_plate_mass_kg=self.scalar("top_plate.mass"),
            adapter_plate_mass_kg=self.scalar("adapter_plate.mass"), gravity=self.boolean("gravity"))
