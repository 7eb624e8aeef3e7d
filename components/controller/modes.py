"""The modes of testPlatform.c (report 2.3): where each control step's command comes from.

A mode gives the command at t_0 and, at each step t_n -> t_{n+1}, the command valid from
t_{n+1} (a :class:`~.trajectory.TrajectorySample`) with the state fields it carries; from
the pose on every mode shares the controller's path (inverse kinematics, safety checks,
leg communication; :mod:`.core`). ``ControllerParams.mode`` names one of :data:`MODES`.

``trajectory`` (report fig 2.13)
    the ramp and sine of report C.8-C.10 at t_{n+1}.
``admittance`` (report fig 2.12)
    the admittance model (report C.2-C.7, :mod:`.admittance`) stepped under the dynamic
    wrench measured at t_n: pose = home + x_{n+1}, its rates and accelerations (the core's
    module doc has the timing). With ``compensate_robot`` the model in use follows the
    robot's joint angles (:func:`admittance_for`).
``calibration``, ``collection`` (report 2.3)
    the initial pose, held; calibration samples the A/D channels meanwhile (:mod:`.calibration`).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import frames
from ..arrays import freeze, read_only
from . import admittance as adm
from .emulation import augmented_modal_mass, robot_rigid_body
from .records import built
from .trajectory import TrajectorySample, evaluate

__all__ = ["MODES", "Command", "mode_of", "admittance_for", "joint_angles"]

_ZERO6 = read_only(np.zeros(6))


class Command(NamedTuple):
    """A mode's command and the state fields that go with it."""

    sample: TrajectorySample
    fields: dict


def _held(pose) -> TrajectorySample:
    pose = read_only(pose)
    return TrajectorySample(time_s=0.0, pose=pose, pose_rates=_ZERO6, pose_accels=_ZERO6,
                            twist=_ZERO6, twist_dot=_ZERO6)


class Trajectory:
    """Report C.8-C.10 at the step's end time."""

    @staticmethod
    def initial(params, q) -> Command:
        return Command(evaluate(params.trajectory, params.initial_pose, 0, params.period_s), {})

    @staticmethod
    def advance(params, state, inputs, wrench_dynamic) -> Command:
        return Command(evaluate(params.trajectory, params.initial_pose, state.n + 1, params.period_s), {})


class Admittance:
    """The admittance model under the dynamic wrench (report C.2-C.7, appendix D)."""

    @staticmethod
    def initial(params, q) -> Command:
        admittance, admittance_q = admittance_for(params, None, q)
        # nothing is sampled before t_0: the initial acceleration is under zero wrench
        model, out = adm.initial_state(admittance, adm.AdmittanceInputs(_ZERO6))
        fields = dict(model=model)
        if params.compensate_robot:
            fields.update(admittance=admittance, admittance_q=admittance_q)
        return Command(_admittance_sample(params, out), fields)

    @staticmethod
    def advance(params, state, inputs, wrench_dynamic) -> Command:
        # the model is discretised at the control period, and the dynamic wrench is the (6,)
        # array the step measured: adm.step's checks would repeat nothing
        if not params.compensate_robot:
            model, out = adm.held_step(params.admittance, state.model, wrench_dynamic)
            return Command(_admittance_sample(params, out), {"model": model})
        admittance, admittance_q = admittance_for(params, state, inputs.q)
        model, out = adm.held_step(admittance, state.model, wrench_dynamic)
        return Command(_admittance_sample(params, out),
                       {"model": model, "admittance": admittance, "admittance_q": admittance_q})


class Hold:
    """The initial pose, held (calibration and collection)."""

    @staticmethod
    def initial(params, q) -> Command:
        return Command(_held(params.initial_pose), {})

    @staticmethod
    def advance(params, state, inputs, wrench_dynamic) -> Command:
        return Command(_held(params.initial_pose), {})


_MODES = {"trajectory": Trajectory, "admittance": Admittance, "calibration": Hold, "collection": Hold}
#: Modes of testPlatform.c (report 2.3), all implemented.
MODES = tuple(_MODES)


def mode_of(name: str):
    """The mode called ``name`` (one of :data:`MODES`)."""
    return _MODES[name]


def _admittance_sample(params, out: adm.AdmittanceOutputs) -> TrajectorySample:
    pose = params.geometry.home_pose + out.x        # the geometry's home pose: a float array
    # frames.twist_from_pose_rates and twist_dot_from_pose_accels on the same floats, the
    # pose's trigonometry once (every control step)
    twist, twist_dot = frames.twist_and_twist_dot_lists(pose.tolist(), out.xd.tolist(), out.xdd.tolist())
    return built(TrajectorySample, {
        "time_s": 0.0, "pose": freeze(pose), "pose_rates": out.xd, "pose_accels": out.xdd,
        "twist": freeze(np.array(twist)), "twist_dot": freeze(np.array(twist_dot))})


def admittance_for(params, state, q) -> tuple:
    """(AdmittanceParams, q) for a step at joint angles q: the model as discretised, or with
    ``compensate_robot`` the one of the augmented modal mass A(q), rebuilt only when q
    differs from the angles the state's was built for (the core's module doc)."""
    if not params.compensate_robot:
        return params.admittance, None
    q = joint_angles(params, q)
    if state is not None and state.admittance is not None and np.array_equal(q, state.admittance_q):
        return state.admittance, state.admittance_q
    body = robot_rigid_body(params.gravity.robot, q, params.gravity.mounting.flange_origin_P)
    mass = augmented_modal_mass(params.admittance.Phi, body)
    return adm.with_modal_mass(params.admittance, mass), q


def joint_angles(params, q) -> np.ndarray:
    """The robot's joint angles as the compensations need them (exactly its joints, finite)."""
    n = params.gravity.n_joints
    qa = None if q is None else np.asarray(q, dtype=float).reshape(-1)
    if qa is None or qa.shape != (n,) or not np.all(np.isfinite(qa)):
        raise ValueError(f"compensate_robot needs the robot's {n} joint angles (robot.q), got "
                         f"{None if qa is None else qa.tolist()}")
    return read_only(qa.copy())
