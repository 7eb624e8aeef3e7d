"""The direct simulation of report ch. 3 (fig 3.1) as one loop of cores, no FMUs: the
robot's Newton-Euler on a still base gives its wrench and mass properties, the modal
plant (:mod:`.plant`) integrates the end effector's motion.

It reproduces the co-simulation of ``scenarios/srms_*_direct.toml`` step for step (the
robot's outputs at t_k drive the plant's step from t_k) and serves the analyses that need
many variants quickly (step size, modes, split error against :mod:`.coupled`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..manipulator.dynamics import newton_euler
from ..manipulator.model import RobotModel, mass_properties
from ..manipulator.trajectory import JointTrajectory, evaluate
from . import plant


@dataclass(frozen=True)
class DirectResult:
    time: np.ndarray       #: (k,) s, every ``sample_every`` steps
    pose: np.ndarray       #: (k, 6) end-effector displacement and small rotation in {E}
    eta: np.ndarray        #: (k, n)


def robot_inputs(model: RobotModel, trajectory: JointTrajectory, t: float) -> plant.PlantInputs:
    """The robot on a still base at time t: its wrench on the flange and its mass
    properties, in the flange frame (= {E}), gravity off."""
    return _inputs_at(model, *evaluate(trajectory, t))


def _inputs_at(model: RobotModel, q, qd, qdd) -> plant.PlantInputs:
    _, wrench = newton_euler(model, q, qd, qdd, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    m, c, inertia = mass_properties(model, q)
    return plant.PlantInputs(np.asarray(wrench, dtype=float), m, c,
                             np.array([inertia[0, 0], inertia[1, 1], inertia[2, 2],
                                       inertia[0, 1], inertia[0, 2], inertia[1, 2]]))


def simulate(params: plant.PlantParams, model: RobotModel, trajectory: JointTrajectory, t_end: float,
             h: float, sample_every: int = 1) -> DirectResult:
    """Run the direct simulation with step ``h`` [s] to ``t_end``, sampling every
    ``sample_every`` steps (t_k = k h from the integer k)."""
    n_steps = int(round(t_end / h))
    joints = evaluate(trajectory, 0.0)
    inputs = _inputs_at(model, *joints)
    state, out = plant.initial_state(params, inputs)
    times, poses, etas = [0.0], [out.pose], [out.eta]
    for k in range(n_steps):
        now = evaluate(trajectory, k * h)
        # the same joint angles, rates and accelerations give the same inputs: once the
        # motion has ended (most of a run with a residual) the robot is not recomputed
        if not all(np.array_equal(a, b) for a, b in zip(now, joints)):
            joints, inputs = now, _inputs_at(model, *now)
        state, out = plant.step(params, state, inputs, h)
        if (k + 1) % sample_every == 0:
            times.append((k + 1) * h)
            poses.append(out.pose)
            etas.append(out.eta)
    return DirectResult(np.array(times), np.array(poses), np.array(etas))
