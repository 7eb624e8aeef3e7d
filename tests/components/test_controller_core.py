"""Controller core in trajectory mode (report 2.3, fig 2.13) and leg communication (C.13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from components.controller import legs
from components.controller.core import (
    ControllerInputs,
    ControllerParams,
    initial_state,
    step,
)
from components.controller.safety import SafetyCode
from components.controller.trajectory import TrajectoryParams, evaluate
from components.stewart.geometry import load_geometry
from components.stewart.kinematics import inverse_kinematics

GEOM = load_geometry()
#: Inputs at t = 0: the legs at home, nothing else sampled.
REST = ControllerInputs(leg_counts=legs.leg_commands(GEOM, inverse_kinematics(GEOM, GEOM.home_pose)))


def _axis(i, value):
    v = np.zeros(6)
    v[i] = value
    return v


Z_SINE = TrajectoryParams(sine_amplitude=_axis(2, 0.2), sine_frequency_hz=_axis(2, 0.5))
ALPHA_SINE = TrajectoryParams(
    sine_amplitude=_axis(3, math.radians(20.0)), sine_frequency_hz=_axis(3, 0.5)
)


def _run(params, n_steps, measured=None, panic=None):
    """Run n_steps; measured(k, state) gives the counts sampled at t_k (default:
    the command active during the step, i.e. perfect legs one period behind)."""
    state, out0 = initial_state(params, REST)
    outs = [out0]
    for k in range(n_steps):
        counts = state.leg_command if measured is None else measured(k, state)
        p = False if panic is None else panic(k)
        state, out = step(params, state, ControllerInputs(leg_counts=counts, panic=p), params.period_s)
        outs.append(out)
    return state, outs


def _expected_counts(params, n):
    pose = evaluate(params.trajectory, params.initial_pose, n, params.period_s).pose
    L = inverse_kinematics(GEOM, pose)
    return np.rint((L - GEOM.leg_offset_m) / (0.0254 / GEOM.counts_per_inch))


# --- legs (report C.13) ------------------------------------------------------------

def test_c13_against_hand_numbers():
    L = np.array([1.0, 1.1, 1.2, 1.3, 1.4, GEOM.leg_offset_m])
    scale = 0.0254 / 363.6  # report eq (2.7b): 363.6 counts/in
    assert GEOM.leg_scale_m == pytest.approx(scale, rel=1e-15)
    raw = legs.leg_commands(GEOM, L, round_commands=False)
    np.testing.assert_allclose(raw, (L - GEOM.leg_offset_m) / scale, rtol=1e-14, atol=1e-9)
    assert raw[5] == 0.0


def test_c13_round_trip_and_rounding():
    counts = np.array([0.0, 1.0, 3726.0, 5000.0, 7873.0, 12345.0])
    L = legs.lengths_from_counts(GEOM, counts)
    # Whole counts survive counts -> lengths -> counts exactly when rounded, and
    # to 1e-9 count (rounding of metres ~ 1e-16 m / 7e-5 m per count) unrounded.
    np.testing.assert_array_equal(legs.leg_commands(GEOM, L), counts)
    np.testing.assert_allclose(legs.leg_commands(GEOM, L, round_commands=False), counts, atol=1e-9)
    s = GEOM.leg_scale_m
    frac = np.array([0.3, 0.49, 0.51, 0.7, -0.3, -0.7])
    r = legs.leg_commands(GEOM, L + frac * s)
    np.testing.assert_array_equal(r, counts + np.array([0, 0, 1, 1, 0, -1]))
    np.testing.assert_allclose(
        legs.leg_commands(GEOM, L + frac * s, round_commands=False), counts + frac, atol=1e-9
    )


# --- params -------------------------------------------------------------------------

@pytest.mark.parametrize("mode, missing", [("admittance", "admittance model"),
                                           ("collection", "force measurement")])
def test_modes_that_measure_refuse_missing_parameters(mode, missing):
    # the other modes of testPlatform.c are in test_controller_modes.py
    with pytest.raises(ValueError, match=f"{mode} mode needs.*{missing}"):
        ControllerParams(mode=mode)


def test_unknown_mode_and_off_grid_ramp_are_refused():
    with pytest.raises(ValueError, match="unknown controller mode"):
        ControllerParams(mode="dance")
    with pytest.raises(ValueError, match="whole number"):
        ControllerParams(trajectory=TrajectoryParams(ramp_displacement=[0, 0, 0.1, 0, 0, 0],
                                                     ramp_duration_s=0.015))
    # without a ramp its timing means nothing and is not checked (libcosim's 9 999 983 ns
    # period is no divisor of the default 1 s duration)
    ControllerParams(trajectory=TrajectoryParams(ramp_duration_s=0.015))


def test_default_initial_pose_is_the_geometry_home():
    p = ControllerParams()
    np.testing.assert_array_equal(p.initial_pose, GEOM.home_pose)


# --- runs ---------------------------------------------------------------------------

@pytest.mark.parametrize("traj", [Z_SINE, ALPHA_SINE], ids=["z_sine", "alpha_sine"])
def test_report_sines_stay_ok_and_follow_the_timing(traj):
    # Report 4.2.1: z +-0.2 m and alpha +-20 deg at 0.5 Hz for 3 s (300 steps).
    p = ControllerParams(trajectory=traj)
    state, outs = _run(p, 300)
    assert all(o.safety_ok and o.safety_code == 0 for o in outs)
    for n in (0, 1, 37, 150, 299, 300):
        # Output n is the trajectory at t_n = n h, exactly (integer step counter).
        s = evaluate(traj, p.initial_pose, n, p.period_s)
        np.testing.assert_array_equal(outs[n].command_pose, s.pose)
        np.testing.assert_array_equal(outs[n].command_twist, s.twist)
        np.testing.assert_array_equal(outs[n].command_twist_dot, s.twist_dot)
        np.testing.assert_array_equal(outs[n].leg_command, _expected_counts(p, n))
    assert state.n == 300


def test_initial_outputs_are_the_trajectory_at_zero():
    p = ControllerParams(trajectory=Z_SINE)
    _, o = initial_state(p, REST)
    s = evaluate(Z_SINE, p.initial_pose, 0, p.period_s)
    np.testing.assert_array_equal(o.command_pose, GEOM.home_pose)
    np.testing.assert_array_equal(o.command_twist, s.twist)
    assert o.command_twist[2] == pytest.approx(0.2 * 2 * math.pi * 0.5, rel=1e-15)
    np.testing.assert_array_equal(o.leg_command, _expected_counts(p, 0))
    assert o.safety_ok and o.safety_code == 0


def test_initial_pose_outside_workspace_starts_tripped_at_home():
    p = ControllerParams(initial_pose=GEOM.home_pose + _axis(0, 0.4))
    _, o = initial_state(p, REST)
    assert not o.safety_ok and o.safety_code == SafetyCode.MOTION_LIMITS
    np.testing.assert_array_equal(o.command_pose, GEOM.home_pose)
    np.testing.assert_array_equal(o.command_twist, np.zeros(6))
    state, outs = _run(p, 5)
    assert all(x.safety_code == SafetyCode.MOTION_LIMITS for x in outs)
    assert all(np.array_equal(x.leg_command, o.leg_command) for x in outs)


def test_beyond_workspace_trips_motion_limits_and_holds_last_safe_command():
    # Ramp z by +0.4 m in 1 s (N = 100): z - z_home = 0.004 k m, inside
    # +0.305 m up to k = 76 (0.304 m), beyond from k = 77 (0.308 m).
    traj = TrajectoryParams(ramp_displacement=_axis(2, 0.4), ramp_duration_s=1.0)
    p = ControllerParams(trajectory=traj)
    state, outs = _run(p, 200)
    assert all(o.safety_ok for o in outs[:77])
    safe = outs[76]
    assert safe.command_pose[2] == pytest.approx(1.304, abs=1e-12)
    np.testing.assert_array_equal(safe.leg_command, _expected_counts(p, 76))
    for o in outs[77:]:
        assert not o.safety_ok and o.safety_code == SafetyCode.MOTION_LIMITS
        np.testing.assert_array_equal(o.leg_command, safe.leg_command)
        np.testing.assert_array_equal(o.command_pose, safe.command_pose)
        np.testing.assert_array_equal(o.command_twist, np.zeros(6))
        np.testing.assert_array_equal(o.command_twist_dot, np.zeros(6))
    assert state.tripped_codes == (SafetyCode.MOTION_LIMITS,)


def test_trip_latches_after_the_cause_goes_away():
    # A 0.35 m, 0.25 Hz z sine leaves the workspace near its crest and comes back
    # (legs below 0.46 m/s, inside the velocity limit); a panic pulse in another
    # run lasts one step. Both stay tripped.
    traj = TrajectoryParams(sine_amplitude=_axis(2, 0.35), sine_frequency_hz=_axis(2, 0.25))
    _, outs = _run(ControllerParams(trajectory=traj), 400)
    first = next(n for n, o in enumerate(outs) if not o.safety_ok)
    # 0.35 sin(pi t / 2) > 0.305 from t = asin(0.305 / 0.35) / (pi / 2) = 0.673 s,
    # the first sample after it is t = 0.68 s; back inside from t = 1.33 s.
    assert first == 68
    assert all(o.safety_code == SafetyCode.MOTION_LIMITS for o in outs[first:])
    assert all(np.array_equal(o.leg_command, outs[first - 1].leg_command) for o in outs[first:])

    _, outs = _run(ControllerParams(trajectory=Z_SINE), 100, panic=lambda k: k == 10)
    assert all(o.safety_ok for o in outs[:11])
    assert all(o.safety_code == SafetyCode.PANIC for o in outs[11:])
    assert all(np.array_equal(o.leg_command, outs[10].leg_command) for o in outs[11:])


def test_position_error_boundary_in_whole_counts():
    # Limit 2 * 32767 * 256 / 8500 = 1973.73 counts (safety module doc). Leg 3
    # measured a constant offset below the command from t = 0: 1973 counts
    # passes for the whole run, 1974 trips at the first step.
    limit_counts = ControllerParams().safety.position_error_limit_m / GEOM.leg_scale_m
    assert 1973 < limit_counts < 1974
    p = ControllerParams(trajectory=Z_SINE)
    for offset, trips in ((1973, False), (1974, True)):
        def measured(k, state, offset=offset):
            c = state.leg_command.copy()
            c[2] -= offset
            return c

        _, outs = _run(p, 300, measured=measured)
        if trips:
            assert outs[1].safety_code == SafetyCode.POSITION_ERROR
            assert all(o.safety_code == SafetyCode.POSITION_ERROR for o in outs[1:])
            np.testing.assert_array_equal(outs[-1].leg_command, outs[0].leg_command)
        else:
            assert all(o.safety_ok for o in outs)


def test_growing_position_error_trips_when_it_crosses_the_limit():
    # Leg 5 falls behind by 20 counts per step (1.4 mm per 0.01 s, far inside the
    # flow limit): error 20 k counts at step k crosses 1973.7 at k = 99.
    def measured(k, state):
        c = state.leg_command.copy()
        c[4] -= 20 * k
        return c

    _, outs = _run(ControllerParams(trajectory=Z_SINE), 150, measured=measured)
    assert all(o.safety_ok for o in outs[:100])
    assert outs[100].safety_code == SafetyCode.POSITION_ERROR
    assert all(o.safety_code == SafetyCode.POSITION_ERROR for o in outs[100:])


def test_unrounded_commands_are_fractional_counts():
    p = ControllerParams(trajectory=Z_SINE, round_commands=False)
    _, outs = _run(p, 10)
    pose = evaluate(Z_SINE, p.initial_pose, 10, p.period_s).pose
    expected = (inverse_kinematics(GEOM, pose) - GEOM.leg_offset_m) / GEOM.leg_scale_m
    np.testing.assert_allclose(outs[10].leg_command, expected, rtol=0, atol=1e-9)
    assert np.any(outs[10].leg_command != np.rint(outs[10].leg_command))


def test_step_does_not_modify_its_inputs():
    p = ControllerParams(trajectory=Z_SINE)
    s0, _ = initial_state(p, REST)
    cmd = s0.leg_command.copy()
    s1, _ = step(p, s0, ControllerInputs(leg_counts=s0.leg_command), p.period_s)
    assert s0.n == 0 and s1.n == 1
    np.testing.assert_array_equal(s0.leg_command, cmd)


def test_a_step_of_another_length_than_the_control_period_is_refused():
    # the trajectory's time is n h: a different h would silently run it at another speed
    p = ControllerParams(trajectory=Z_SINE)
    s0, _ = initial_state(p, REST)
    step(p, s0, REST, p.period_s * (1 + 1e-12))     # rounding of the caller's step is fine
    with pytest.raises(ValueError, match="control period must be constant"):
        step(p, s0, REST, 2 * p.period_s)


def test_the_leg_conversions_on_floats_give_the_array_forms_bits():
    """The controller converts its leg lengths as tuples of floats (legs.lengths_from_counts_tuple,
    legs.leg_commands of a tuple); each must give numpy's values of the same expressions on
    (6,) arrays bit for bit, the sign of a rounded zero included."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        counts = np.rint(rng.uniform(-3.0, 40000.0, 6))
        assert legs.lengths_from_counts_tuple(GEOM, counts) == tuple((GEOM.leg_offset_m + counts * GEOM.leg_scale_m).tolist())
        # lengths around count 0 too, where np.rint gives -0.0 for small negative counts
        lengths = GEOM.leg_offset_m + rng.uniform(-1.0, 1.0, 6) * rng.choice([GEOM.leg_scale_m, 0.5], 6)
        for rounded in (True, False):
            a = legs.leg_commands(GEOM, tuple(lengths.tolist()), rounded)
            b = legs.leg_commands(GEOM, lengths, rounded)
            assert a.tobytes() == b.tobytes()
