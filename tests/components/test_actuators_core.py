"""The actuators core (components/actuators/core.py): the six leg loops of servo.py with
the forward kinematics of the platform, composed here from those building blocks.

References: servo.rest_state / servo_step and stewart.kinematics run tick by tick in the
test (the composition the core must be, bit for bit: same operations in the same order),
inverse kinematics for the rest command (FK(IK(x)) = x to 1e-12 m / rad).
"""
from __future__ import annotations

import numpy as np
import pytest

from components.actuators import core, servo
from components.stewart.geometry import load_geometry
from components.stewart.kinematics import (forward_acceleration, forward_kinematics, forward_velocity,
                                           inverse_kinematics, pose_solution, twist_dot_from_leg_accels)

GEOM = load_geometry()
SERVO = servo.ServoParams.from_geometry(GEOM)
PARAMS = core.ActuatorParams(SERVO, GEOM)
H = SERVO.sample_period_s


def test_initial_state_is_at_rest_at_the_commanded_pose():
    pose = GEOM.home_pose + np.array([0.02, -0.01, 0.05, 0.03, -0.02, 0.04])
    cmd = core.command_counts(PARAMS, pose)
    # whole counts within half a count of the legs the pose needs (report C.12, eq 2.7b)
    assert np.all(cmd == np.round(cmd))
    L = GEOM.leg_offset_m + cmd / SERVO.counts_per_m
    assert np.all(np.abs(L - inverse_kinematics(GEOM, pose)) <= 0.5 / SERVO.counts_per_m + 1e-12)
    state, out = core.initial_state(PARAMS, core.ActuatorInputs(cmd))
    # whole counts: up to half a count (35 um) per leg, through the inverse Jacobian
    np.testing.assert_allclose(out.platform_pose, pose, rtol=0, atol=1e-4)
    np.testing.assert_array_equal(out.leg_counts, cmd)
    assert not np.any(out.leg_velocity) and not np.any(out.leg_current_mA)
    np.testing.assert_allclose(out.platform_twist, 0.0, atol=1e-15)
    np.testing.assert_allclose(out.platform_twist_dot, 0.0, atol=1e-12)
    # held: nothing moves (quantization on, the rest state is exact)
    s = state
    for _ in range(30):
        s, o = core.step(PARAMS, s, core.ActuatorInputs(cmd), H)
    np.testing.assert_array_equal(o.platform_pose, out.platform_pose)


def test_a_step_is_the_servo_ticks_with_the_pose_guess_carried():
    home_cmd = core.command_counts(PARAMS, GEOM.home_pose)
    target = home_cmd + np.array([300.0, -200.0, 150.0, 0.0, -50.0, 400.0])
    state, _ = core.initial_state(PARAMS, core.ActuatorInputs(home_cmd))
    sv = servo.rest_state(SERVO, home_cmd)
    pose = forward_kinematics(GEOM, sv.length, guess=GEOM.home_pose)
    for d in (1, 3, 29, 290):               # one tick, the PD cycle, 100 Hz, 0.1 s
        state, out = core.step(PARAMS, state, core.ActuatorInputs(target), d * H)
        for _ in range(d):
            sv, so = servo.servo_step(SERVO, sv, target)
            pose = forward_kinematics(GEOM, so.length, guess=pose)
        twist = forward_velocity(GEOM, pose, so.velocity_fk)
        np.testing.assert_array_equal(out.leg_length, so.length)
        np.testing.assert_array_equal(out.leg_da_word, so.da_word)
        np.testing.assert_array_equal(out.platform_pose, pose)
        np.testing.assert_array_equal(state.pose, pose)
        np.testing.assert_array_equal(out.platform_twist, twist)
        # the core passes the leg rates the twist was solved from (J^-1 twist to round-off)
        np.testing.assert_array_equal(out.platform_twist_dot, twist_dot_from_leg_accels(
            pose_solution(GEOM, pose), twist, so.acceleration_fk, so.velocity_fk))
        np.testing.assert_allclose(out.platform_twist_dot, forward_acceleration(GEOM, pose, twist, so.acceleration_fk),
                                   rtol=1e-12, atol=1e-15)
    assert np.all((out.leg_counts - home_cmd) * (target - home_cmd) >= 0)   # on their way
    assert np.any(out.leg_counts != home_cmd)


def test_steps_must_be_whole_ticks():
    state, _ = core.initial_state(PARAMS, core.ActuatorInputs(core.command_counts(PARAMS, GEOM.home_pose)))
    core.step(PARAMS, state, core.ActuatorInputs(np.full(6, 3726.0)), 344_827e-9)   # libcosim's ns tick
    with pytest.raises(ValueError, match="whole number of servo ticks"):
        core.step(PARAMS, state, core.ActuatorInputs(np.full(6, 3726.0)), 1.5 * H)
