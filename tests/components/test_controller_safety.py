"""Safety checks (report appendix C): boundaries, order, derived limits."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from components.controller.safety import (
    CHECK_ORDER,
    SafetyCode,
    SafetyInputs,
    check,
    derive_limits,
    pose_quantities,
)
from components.actuators.servo import ServoParams
from components.stewart.geometry import load_geometry

GEOM = load_geometry()
SERVO = ServoParams.from_geometry(GEOM)
LIM = derive_limits(SERVO)
#: The D/A's largest word gives 32767/32768 of its 10 V full scale (report 2.4).
FULL_WORD = 32767 / 32768
H = 0.01  # report 2.3: 100 Hz
# Relative step across each boundary: far above the 2e-16 rounding of the
# compared numbers, far below any limit.
EPS = 1e-6


def _home_inputs(**kw) -> SafetyInputs:
    """Everything at rest at home: passes every check."""
    q = pose_quantities(GEOM, GEOM.home_pose)
    L = q.leg_lengths_m
    base = dict(
        command=q,
        previous_leg_lengths_m=L.copy(),
        active_command_lengths_m=L.copy(),
        measured_lengths_m=L.copy(),
        previous_measured_lengths_m=L.copy(),
        panic=False,
    )
    base.update(kw)
    return SafetyInputs(**base)


def _run(inputs):
    return check(LIM, GEOM, inputs, H)


def _leg(value, i=2):
    """Home leg lengths with leg i replaced."""
    L = pose_quantities(GEOM, GEOM.home_pose).leg_lengths_m.copy()
    L[i] = value
    return L


def test_home_at_rest_is_ok():
    r = _run(_home_inputs())
    assert r.ok and r.code == SafetyCode.OK and r.tripped == ()


def test_codes_numbering_is_the_documented_one():
    assert [c.name for c in sorted(SafetyCode)] == [
        "OK", "VELOCITY", "POSITION_ERROR", "COLLIDE", "MOTION_LIMITS",
        "ACTUATOR_LIMITS", "JOINT_LIMITS", "FLOW_LIMITS", "PANIC", "KINEMATICS",
    ]
    assert [int(c) for c in sorted(SafetyCode)] == list(range(10))


def test_derived_limits_match_the_hand_derivation():
    # report 2.4: 40 mA x 1.18 / 0.77 in/s/mA, 0.0254 m/in.
    assert LIM.leg_speed_limit_m_s == pytest.approx(0.77 * 40 * FULL_WORD * 0.0254, rel=1e-12)
    # 2 x 32767 * 256 / 8500 counts at 363.6 counts/in.
    assert LIM.position_error_limit_m == pytest.approx(
        2 * 32767 * 256 / 8500 / 363.6 * 0.0254, rel=1e-12
    )
    assert LIM.position_error_limit_m == pytest.approx(0.13788, abs=1e-5)
    # Flow trips above 1.1 x the extension saturation speed.
    assert LIM.flow_speed_limit_m_s == pytest.approx(1.1 * 1.18 * 40 * FULL_WORD * 0.0254, rel=1e-12)
    assert LIM.piston_area_m2 == pytest.approx(math.pi * 0.0254**2, rel=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_velocity_boundary(sign):
    step = LIM.leg_speed_limit_m_s * H
    L = pose_quantities(GEOM, GEOM.home_pose).leg_lengths_m
    prev_in = L.copy()
    prev_in[4] -= sign * step * (1 - EPS)
    prev_out = L.copy()
    prev_out[4] -= sign * step * (1 + EPS)
    assert _run(_home_inputs(previous_leg_lengths_m=prev_in)).ok
    r = _run(_home_inputs(previous_leg_lengths_m=prev_out))
    assert r.code == SafetyCode.VELOCITY and r.tripped == (SafetyCode.VELOCITY,)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_position_error_boundary(sign):
    lim = LIM.position_error_limit_m
    L = pose_quantities(GEOM, GEOM.home_pose).leg_lengths_m
    inside = _leg(L[0] + sign * lim * (1 - EPS), 0)
    outside = _leg(L[0] + sign * lim * (1 + EPS), 0)
    assert _run(_home_inputs(active_command_lengths_m=inside)).ok
    r = _run(_home_inputs(active_command_lengths_m=outside))
    assert r.code == SafetyCode.POSITION_ERROR and r.tripped == (SafetyCode.POSITION_ERROR,)


def test_nan_measurement_trips_position_error():
    meas = _leg(np.nan, 1)
    r = _run(_home_inputs(measured_lengths_m=meas, previous_measured_lengths_m=None))
    assert r.code == SafetyCode.POSITION_ERROR


def test_collide_boundary():
    q = pose_quantities(GEOM, GEOM.home_pose)
    d_in = q.adjacent_distances_m.copy()
    d_in[3] = GEOM.leg_diameter_m * (1 + EPS)
    d_out = q.adjacent_distances_m.copy()
    d_out[3] = GEOM.leg_diameter_m * (1 - EPS)
    assert _run(_home_inputs(command=replace(q, adjacent_distances_m=d_in))).ok
    r = _run(_home_inputs(command=replace(q, adjacent_distances_m=d_out)))
    assert r.code == SafetyCode.COLLIDE and r.tripped == (SafetyCode.COLLIDE,)


def test_collide_on_a_real_pose():
    # Yawing the platform far crosses the legs (geometry file: yaw 120 deg puts
    # two axes 0.119 m apart); the leg check must see it from the kinematics.
    pose = GEOM.home_pose + np.array([0, 0, 0, 0, 0, math.radians(120.0)])
    r = check(LIM, GEOM, SafetyInputs(command=pose_quantities(GEOM, pose)), H, only=(SafetyCode.COLLIDE,))
    assert r.code == SafetyCode.COLLIDE


@pytest.mark.parametrize("axis", range(6))
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_motion_limits_boundary(axis, sign):
    lim = GEOM.workspace_translation_m if axis < 3 else GEOM.workspace_rotation_rad
    e = np.zeros(6)
    e[axis] = sign
    at_edge = GEOM.home_pose + lim * e
    inside = GEOM.home_pose + lim * (1 - EPS) * e
    outside = GEOM.home_pose + lim * (1 + EPS) * e
    # At and just inside the edge everything passes (the single-axis workspace
    # extremes are inside the leg, joint and collision limits).
    for pose in (at_edge, inside):
        assert _run(_home_inputs(command=pose_quantities(GEOM, pose), previous_leg_lengths_m=None)).ok
    r = _run(_home_inputs(command=pose_quantities(GEOM, outside), previous_leg_lengths_m=None))
    assert r.code == SafetyCode.MOTION_LIMITS and r.tripped == (SafetyCode.MOTION_LIMITS,)


@pytest.mark.parametrize("end", ["min", "max"])
def test_actuator_limits_boundary(end):
    lo, hi = LIM.actuator_range_m(GEOM)
    assert lo == GEOM.leg_min_m + 0.010 and hi == GEOM.leg_max_m - 0.010
    edge, inward = (lo, 1.0) if end == "min" else (hi, -1.0)
    q = pose_quantities(GEOM, GEOM.home_pose)
    ok_q = replace(q, leg_lengths_m=_leg(edge + inward * 1e-6, 5))
    bad_q = replace(q, leg_lengths_m=_leg(edge - inward * 1e-6, 5))
    kw = dict(previous_leg_lengths_m=None, active_command_lengths_m=None)
    assert _run(_home_inputs(command=ok_q, **kw)).ok
    r = _run(_home_inputs(command=bad_q, **kw))
    assert r.code == SafetyCode.ACTUATOR_LIMITS and r.tripped == (SafetyCode.ACTUATOR_LIMITS,)


@pytest.mark.parametrize("joint", ["universal_rad", "spherical_rad"])
def test_joint_limits_boundary(joint):
    maximum = {
        "universal_rad": GEOM.universal_joint_max_rad,
        "spherical_rad": GEOM.spherical_joint_max_rad,
    }[joint]
    q = pose_quantities(GEOM, GEOM.home_pose)
    a_in = getattr(q, joint).copy()
    a_in[1] = maximum * (1 - EPS)
    a_out = getattr(q, joint).copy()
    a_out[1] = maximum * (1 + EPS)
    assert _run(_home_inputs(command=replace(q, **{joint: a_in}))).ok
    r = _run(_home_inputs(command=replace(q, **{joint: a_out})))
    assert r.code == SafetyCode.JOINT_LIMITS and r.tripped == (SafetyCode.JOINT_LIMITS,)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_flow_limits_boundary(sign):
    # Flow = A_e * speed (report eq (2.15)) against the rated flow.
    dl = LIM.rated_flow_m3_s / LIM.piston_area_m2 * H
    L = pose_quantities(GEOM, GEOM.home_pose).leg_lengths_m
    prev_in = L.copy()
    prev_in[3] -= sign * dl * (1 - EPS)
    prev_out = L.copy()
    prev_out[3] -= sign * dl * (1 + EPS)
    assert _run(_home_inputs(previous_measured_lengths_m=prev_in)).ok
    r = _run(_home_inputs(previous_measured_lengths_m=prev_out))
    assert r.code == SafetyCode.FLOW_LIMITS and r.tripped == (SafetyCode.FLOW_LIMITS,)


def test_flow_is_skipped_without_a_previous_measurement():
    assert _run(_home_inputs(previous_measured_lengths_m=None)).ok


def test_panic():
    r = _run(_home_inputs(panic=True))
    assert r.code == SafetyCode.PANIC and r.tripped == (SafetyCode.PANIC,)
    assert not r.ok


def test_non_finite_pose_trips_kinematics():
    pose = GEOM.home_pose.copy()
    pose[2] = np.nan
    q = pose_quantities(GEOM, pose)
    assert not q.ok and q.leg_lengths_m is None
    r = _run(_home_inputs(command=q))
    assert r.code == SafetyCode.KINEMATICS
    # Panic still comes first.
    r = _run(_home_inputs(command=q, panic=True))
    assert r.code == SafetyCode.PANIC
    assert r.tripped[:2] == (SafetyCode.PANIC, SafetyCode.KINEMATICS)


def _everything_tripped() -> SafetyInputs:
    """Every check but KINEMATICS tripped at once (KINEMATICS hides the leg checks)."""
    pose = GEOM.home_pose + np.array([0, 0, 0.4, 0, 0, 0])  # beyond +0.305 m
    q = pose_quantities(GEOM, pose)
    L = q.leg_lengths_m.copy()
    L[0] = GEOM.leg_max_m + 0.1
    uj = q.universal_rad.copy()
    uj[0] = GEOM.universal_joint_max_rad + 0.1
    d = q.adjacent_distances_m.copy()
    d[0] = 0.5 * GEOM.leg_diameter_m
    q = replace(q, leg_lengths_m=L, universal_rad=uj, adjacent_distances_m=d)
    return SafetyInputs(
        command=q,
        previous_leg_lengths_m=L - 1.0,  # 100 m/s
        active_command_lengths_m=L,
        measured_lengths_m=L - 1.0,  # 1 m error
        previous_measured_lengths_m=L - 2.0,  # 100 m/s measured
        panic=True,
    )


def test_check_order_reports_the_first_and_lists_all():
    inputs = _everything_tripped()
    r = _run(inputs)
    expected = tuple(c for c in CHECK_ORDER if c != SafetyCode.KINEMATICS)
    assert r.tripped == expected and r.code == SafetyCode.PANIC
    assert len(r.details) == len(r.tripped)
    # Remove the causes one by one, in the documented order: the reported code
    # moves to the next check each time.
    home = pose_quantities(GEOM, GEOM.home_pose)
    q = inputs.command
    Lh = home.leg_lengths_m
    stages = [
        (SafetyCode.MOTION_LIMITS, dict(panic=False)),
        (SafetyCode.ACTUATOR_LIMITS, dict(command=replace(q, pose=GEOM.home_pose))),
        (SafetyCode.JOINT_LIMITS, dict(command=replace(q, pose=GEOM.home_pose, leg_lengths_m=Lh))),
        (SafetyCode.COLLIDE, dict(command=replace(q, pose=GEOM.home_pose, leg_lengths_m=Lh, universal_rad=home.universal_rad))),
        (SafetyCode.VELOCITY, dict(command=home)),
        (SafetyCode.POSITION_ERROR, dict(previous_leg_lengths_m=Lh)),
        (SafetyCode.FLOW_LIMITS, dict(active_command_lengths_m=Lh, measured_lengths_m=Lh)),
        (SafetyCode.OK, dict(previous_measured_lengths_m=Lh)),
    ]
    for code, change in stages:
        inputs = replace(inputs, **change)
        r = _run(inputs)
        assert r.code == code, (code, r.tripped)
        # Every later cause is still present, so all later checks still trip.
        rest = expected[expected.index(code):] if code != SafetyCode.OK else ()
        assert r.tripped == rest


def test_only_restricts_the_checks():
    r = check(LIM, GEOM, _everything_tripped(), H, only=(SafetyCode.VELOCITY, SafetyCode.FLOW_LIMITS))
    assert r.tripped == (SafetyCode.VELOCITY, SafetyCode.FLOW_LIMITS)


def test_bad_limits_are_refused():
    with pytest.raises(ValueError, match="leg_speed_limit_m_s"):
        replace(LIM, leg_speed_limit_m_s=0.0)
    with pytest.raises(ValueError, match="actuator_margin_m"):
        derive_limits(SERVO, actuator_margin_m=-0.01)
    assert derive_limits(SERVO, position_error_limit_m=0.05).position_error_limit_m == 0.05


def test_the_position_error_limit_scales_with_the_legs_gain():
    half = derive_limits(ServoParams.from_geometry(GEOM, kp=4250.0))
    assert half.position_error_limit_m == pytest.approx(2 * LIM.position_error_limit_m, rel=1e-12)
    assert half.leg_speed_limit_m_s == LIM.leg_speed_limit_m_s


def test_the_all_pass_test_agrees_with_the_checks_one_by_one():
    """check() first tests every check at once on floats and runs them one by one only when
    that fails; ``only=CHECK_ORDER`` always runs them one by one. Commands and lengths
    straddling every limit (and NaN, and the controller's tuples of floats for the lengths)
    must give the same result both ways: a fast test that passed something a check trips
    would show as OK against a tripped code."""
    rng = np.random.default_rng(7)
    home = pose_quantities(GEOM, GEOM.home_pose).leg_lengths_m
    speed, err, flow = LIM.leg_speed_limit_m_s * H, LIM.position_error_limit_m, LIM.rated_flow_m3_s
    step_flow = flow / LIM.piston_area_m2 * H
    tripped, passed = set(), 0
    for k in range(3000):
        # poses up to 1.2 x the workspace (translation and rotation), lengths within about
        # 1.2 x each limit of their reference
        pose = GEOM.home_pose + rng.uniform(-1.2, 1.2, 6) * np.r_[[GEOM.workspace_translation_m] * 3,
                                                                   [GEOM.workspace_rotation_rad] * 3] * rng.uniform(0, 1)
        cmd = pose_quantities(GEOM, pose)
        L = home if cmd.leg_lengths_m is None else cmd.leg_lengths_m
        previous = L + rng.uniform(-1.2, 1.2, 6) * speed
        measured = home + rng.uniform(-0.01, 0.01, 6)
        active = measured + rng.uniform(-1.2, 1.2, 6) * err
        previous_measured = measured + rng.uniform(-1.2, 1.2, 6) * step_flow
        if k % 97 == 0:
            measured[k % 6] = np.nan
        lengths = [previous, active, measured, previous_measured]
        if k % 2:
            lengths = [tuple(v.tolist()) for v in lengths]
        inputs = SafetyInputs(command=cmd, previous_leg_lengths_m=lengths[0], active_command_lengths_m=lengths[1],
                              measured_lengths_m=lengths[2], previous_measured_lengths_m=lengths[3],
                              panic=k % 211 == 0)
        fast, one_by_one = check(LIM, GEOM, inputs, H), check(LIM, GEOM, inputs, H, only=CHECK_ORDER)
        assert fast == one_by_one, (k, fast, one_by_one)
        tripped.update(fast.tripped)
        passed += fast.ok
    # the draw reaches every check, and passes too
    assert tripped == set(CHECK_ORDER) - {SafetyCode.KINEMATICS} and passed >= 20
