"""The six leg actuators and the platform they move: the core of the actuators FMU.

Report 2.4 (the leg loops, :mod:`.servo`) and 2.5 (forward kinematics,
:mod:`..stewart.kinematics`). The servo runs at its own 2900 Hz tick: a step of
d/2900 s runs d ticks with the leg command held. After every tick the platform pose is
solved from the leg lengths by Newton-Raphson from the previous tick's pose (report eqs
2.22-2.23); the previous pose is part of the state, because the converged pose depends
on the guess in its last bits and a guess near the solution takes 2-3 iterations, and
so are its legs and factorized Jacobian, with which the first iteration starts. At the
end of a step the twist follows from the leg rates after the "velocity" filters
(eqs 2.24-2.29) and its derivative from the leg accelerations after the "acceleration"
filters (eqs 2.30-2.34), with angular rates in {I}.

Calling convention (docs/CONVENTIONS.md): :func:`initial_state` puts the legs at rest at
the lengths the initial leg command asks for (so no start-up transient appears; FMI
initialization propagates the controller's initial command here) and the pose at their
forward kinematics from the home pose; :func:`step` advances by whole ticks. The state
carries the forward-kinematics solution (:class:`..stewart.kinematics.PoseSolution`),
whose factorized inverse Jacobian serves the twist of this step and the first Newton step
of the next tick.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..stewart.geometry import StewartGeometry
from ..stewart.kinematics import (PoseSolution, inverse_kinematics, pose_solution, solve_forward,
                                  twist_dot_from_leg_accels, twist_from_leg_rates)
from . import servo

__all__ = ["ActuatorParams", "ActuatorInputs", "ActuatorState", "ActuatorOutputs", "command_counts",
           "initial_state", "step"]


@dataclass(frozen=True)
class ActuatorParams:
    """Parameters of the actuators (SI units).

    Attributes
    ----------
    servo : ServoParams
        The six leg loops (report 2.4; :class:`.servo.ServoParams`), their leg numbers
        from the geometry file.
    geometry : StewartGeometry
        The platform whose forward kinematics turns leg lengths into the pose (the one
        geometry file, docs/CONVENTIONS.md).
    """

    # report 2.4 (servo.py: a source per field); leg numbers from the geometry file
    servo: servo.ServoParams
    # components/stewart/geometry.toml (or a user file): joints, home pose
    geometry: StewartGeometry


class ActuatorInputs(NamedTuple):
    """Input of the actuators.

    Attributes
    ----------
    leg_command : array_like, (6,)
        Leg commands, counts (report C.13), held over a step.
    """

    leg_command: np.ndarray


@dataclass(slots=True)
class ActuatorState:
    """State of the actuators at t_n (a new one every step; never modified).

    Attributes
    ----------
    servo : ServoState
        The six leg loops (:class:`.servo.ServoState`).
    solution : PoseSolution
        Forward kinematics of the legs at t_n: the platform pose with its legs and the
        factorized inverse Jacobian (:class:`..stewart.kinematics.PoseSolution`), the
        start of the next tick's Newton-Raphson and the Jacobian of the twist.
    """

    servo: servo.ServoState
    solution: PoseSolution

    @property
    def pose(self) -> np.ndarray:
        """Platform pose (6,) at t_n, m and rad."""
        return self.solution.pose


class ActuatorOutputs(NamedTuple):
    """Outputs at the end of a step (every array (6,)).

    Attributes
    ----------
    leg_counts : Temposonics reading of the leg lengths, counts
    leg_length : leg lengths between the joint centres, m
    leg_velocity : leg velocities (raw), m/s
    leg_acceleration : leg accelerations (raw), m/s^2
    leg_da_word : D/A word applied over the last tick (report eq 2.7a), digits
    leg_current_mA : servo-valve current over the last tick, mA
    platform_pose : (x, y, z, alpha, beta, gamma) of {P} in {I}, m and rad
    platform_twist : (v, omega) in {I} from the filtered leg rates, m/s and rad/s
    platform_twist_dot : (a, omega_dot) in {I} from the filtered leg accelerations,
        m/s^2 and rad/s^2
    """

    leg_counts: np.ndarray
    leg_length: np.ndarray
    leg_velocity: np.ndarray
    leg_acceleration: np.ndarray
    leg_da_word: np.ndarray
    leg_current_mA: np.ndarray
    platform_pose: np.ndarray
    platform_twist: np.ndarray
    platform_twist_dot: np.ndarray


def command_counts(params: ActuatorParams, pose) -> np.ndarray:
    """The whole-count leg commands that hold the platform at ``pose`` (6,), counts.

    Inverse kinematics (report C.11-C.12) through the transducer scale (report eq 2.7b),
    rounded to the nearest count.
    """
    return np.rint((inverse_kinematics(params.geometry, pose) - params.geometry.leg_offset_m)
                   * params.servo.counts_per_m)


def initial_state(params: ActuatorParams, inputs: ActuatorInputs) -> tuple[ActuatorState, ActuatorOutputs]:
    """The legs at rest holding the initial command, and the platform they hold.

    Parameters
    ----------
    params : ActuatorParams
    inputs : ActuatorInputs
        The initial leg command, counts.

    Returns
    -------
    state : ActuatorState
    outputs : ActuatorOutputs
        Rest: zero leg rates, accelerations, D/A words and currents; the pose by forward
        kinematics from the home pose, its twist and twist derivative (zero at rest).

    Raises
    ------
    ValueError
        If the command puts a leg outside its end stops (:func:`.servo.rest_state`).
    """
    sv = servo.rest_state(params.servo, inputs.leg_command)
    geom = params.geometry
    sol = solve_forward(geom, sv.length, pose_solution(geom, geom.home_pose))
    zeros = np.zeros(6)
    twist = twist_from_leg_rates(sol, zeros)
    twist_dot = twist_dot_from_leg_accels(sol, twist, zeros)
    return ActuatorState(sv, sol), ActuatorOutputs(sv.counts, sv.length, zeros, zeros, zeros, zeros,
                                                   sol.pose, twist, twist_dot)


def step(params: ActuatorParams, state: ActuatorState, inputs: ActuatorInputs,
         h: float) -> tuple[ActuatorState, ActuatorOutputs]:
    """Advance by h, a whole number of servo ticks, with the leg command held.

    Parameters
    ----------
    params : ActuatorParams
    state : ActuatorState
        State at t (not modified).
    inputs : ActuatorInputs
        Leg command, counts, held over [t, t + h).
    h : float
        Step, s: d ticks of ``params.servo.sample_period_s`` (1/2900 s).

    Returns
    -------
    state : ActuatorState
        At t + h.
    outputs : ActuatorOutputs
        At t + h; D/A word and current of the last tick.

    Raises
    ------
    ValueError
        A step that is not a whole number of ticks.
    """
    tick = params.servo.sample_period_s
    ticks = round(h / tick)
    # masters that keep time in whole nanoseconds (libcosim) hand 344 827 ns for a tick
    if ticks < 1 or abs(ticks * tick - h) > 1e-9 * ticks:
        raise ValueError(f"actuators step {h} s is not a whole number of servo ticks "
                         f"({tick} s, 2900 Hz)")
    geom = params.geometry
    sp = params.servo
    command = servo.slave_command(sp, inputs.leg_command)     # held over the step: once
    sv, sol = state.servo, state.solution
    for _ in range(ticks):
        sv, out = servo.servo_step(sp, sv, command, held=True)
        sol = solve_forward(geom, out.length, sol)
    twist = twist_from_leg_rates(sol, out.velocity_fk)
    twist_dot = twist_dot_from_leg_accels(sol, twist, out.acceleration_fk, out.velocity_fk)
    return ActuatorState(sv, sol), ActuatorOutputs(out.counts, out.length, out.velocity, out.acceleration,
                                                   out.da_word, out.current_mA, sol.pose, twist, twist_dot)
