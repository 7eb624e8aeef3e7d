"""Tests of components/stewart/kinematics.py.

References: FK against IK (round trip), velocity and acceleration kinematics
against high-order finite differences of IK along analytic smooth motions with
the exact (pdot, omega) and (pddot, omega_dot) from components/frames.py, joint
angles and segment distances against independent constructions.
"""

import math

import numpy as np
import pytest

from components import frames as fr
from components.stewart import kinematics as kin
from components.stewart import load_geometry

GEOM = load_geometry()
HOME = GEOM.home_pose
SPAN = np.array([0.305] * 3 + [math.radians(30.0)] * 3)  # report C, Motion Limits

# 8th-order central stencils on offsets -4..4 (Fornberg weights).
D1_8 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
D2_8 = np.array(
    [-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560]
)

# Finite-difference step and the tolerances it implies.
# Motions: X(t) = X0 + A sin(w t + phi), |A| <= 0.15 m / 0.25 rad, f <= 1 Hz.
# Rounding: each IK value carries ~eps |L| (|L| <= 2 m), so
#   Ldot:  eps * 2 * sum|D1_8| / h   = 2.2e-16 * 2 * 2.08 / 5e-3   = 1.9e-13 m/s
#   Lddot: eps * 2 * sum|D2_8| / h^2 = 2.2e-16 * 2 * 6.50 / 2.5e-5 = 1.2e-10 m/s^2
# Truncation: O(h^8); measured on these motions as 1.2e-8 (vel) and 6.6e-8 (acc)
# at h = 0.02 s, so (1/4)^8 of that at h = 5e-3 s: 1.8e-13 and 1.0e-12.
# Tolerances: about 25x (vel) and 8x (acc) the sum of both bounds.
FD_H = 5e-3
TOL_LDOT = 1e-11  # m/s
TOL_LDDOT = 1e-9  # m/s^2
# Forward maps solve J^-1 x = b: errors grow by at most ||J||_2 = ||(J^-1)^-1||_2,
# asserted below to be <= 2.5 on these motions; the velocity-product term of the
# acceleration depends on the twist error (1e-12) with O(1) gain, negligible.
J_NORM_MAX = 2.5
TOL_TWIST = J_NORM_MAX * TOL_LDOT  # m/s, rad/s
TOL_TWIST_DOT = J_NORM_MAX * TOL_LDDOT  # m/s^2, rad/s^2


def _box_pose(rng):
    return HOME + rng.uniform(-1.0, 1.0, 6) * SPAN


def _within_end_stops(lengths):
    return lengths.min() >= GEOM.leg_min_m and lengths.max() <= GEOM.leg_max_m


def test_inverse_kinematics_matches_loop_closure():
    # report eq (2.18) built here with scipy-independent explicit rotation product.
    rng = np.random.default_rng(1)
    for _ in range(200):
        x = _box_pose(rng)
        R = fr.rotation_z(x[5]) @ fr.rotation_y(x[4]) @ fr.rotation_x(x[3])
        l = np.array([x[:3] + R @ P - B for B, P in zip(GEOM.base_joints, GEOM.platform_joints)])
        np.testing.assert_allclose(kin.leg_vectors(GEOM, x), l, rtol=0, atol=1e-15)
        np.testing.assert_allclose(
            kin.inverse_kinematics(GEOM, x), np.linalg.norm(l, axis=1), rtol=0, atol=1e-15
        )


@pytest.mark.slow
def test_forward_kinematics_round_trip_reachable_workspace():
    """FK(IK(x)) = x to 1e-9 m / 1e-9 rad from guess = home.

    3000 poses uniform in the +-0.305 m / +-30 deg box about home, kept when all
    legs are within the actuator end stops (about 10 % of the box). Newton
    converges quadratically and stops at a step <= 1e-12, so the pose error is at
    rounding level (~1e-15); 1e-9 is the requirement.
    """
    rng = np.random.default_rng(2)
    n = 0
    worst = 0.0
    while n < 3000:
        x = _box_pose(rng)
        L = kin.inverse_kinematics(GEOM, x)
        if not _within_end_stops(L):
            continue
        n += 1
        y = kin.forward_kinematics(GEOM, L)
        worst = max(worst, float(np.max(np.abs(y - x))))
    assert worst <= 1e-9


@pytest.mark.slow
def test_forward_kinematics_full_box_solves_constraints():
    """Over the whole box (corners included) FK always returns an exact solution.

    The box corners combine all six extremes; some have the platform plane
    crossing a leg (spherical angle > 90 deg) next to a singularity, where other
    assembly modes lie close by and Newton from home may land on one of them
    (about 2 in 10^4 box poses). There we require IK(FK(L)) = L to 1e-12 m
    (rounding of |l|, ~1e-15) and that the pose found is a different assembly
    mode only in that physically impossible region.
    """
    rng = np.random.default_rng(3)
    exact = 0
    n = 3000
    for _ in range(n):
        x = _box_pose(rng)
        L = kin.inverse_kinematics(GEOM, x)
        y = kin.forward_kinematics(GEOM, L)
        np.testing.assert_allclose(kin.inverse_kinematics(GEOM, y), L, rtol=0, atol=1e-12)
        if np.max(np.abs(y - x)) <= 1e-9:
            exact += 1
        else:
            assert not _within_end_stops(L)
            _, sph = kin.joint_angles(GEOM, x)
            assert np.max(sph) > math.radians(85.0)
    assert exact >= n - 10


def test_forward_kinematics_warm_start_and_tolerance():
    rng = np.random.default_rng(4)
    x = _box_pose(rng)
    L = kin.inverse_kinematics(GEOM, x)
    y = kin.forward_kinematics(GEOM, L, guess=x + 1e-4)
    np.testing.assert_allclose(y, x, rtol=0, atol=1e-12)


def test_forward_kinematics_is_idempotent():
    # a pose at rest must not jitter: from a converged guess FK returns it bit for bit
    rng = np.random.default_rng(5)
    for _ in range(200):
        L = kin.inverse_kinematics(GEOM, _box_pose(rng))
        if not _within_end_stops(L):
            continue
        x = kin.forward_kinematics(GEOM, L)
        assert np.array_equal(kin.forward_kinematics(GEOM, L, guess=x), x)


def _fast_motion(n_ticks):
    """Poses at 2900 Hz of a motion at up to 0.5 m/s and 1 rad/s (faster than the legs'
    saturated 1.2 / 0.78 m/s allow for long): sines on every axis."""
    t = np.arange(n_ticks)[:, None] / 2900.0
    amp = np.array([0.08, 0.06, 0.05, 0.15, 0.12, 0.18])
    freq = np.array([1.0, 1.3, 1.6, 0.9, 1.1, 0.8])
    return HOME + amp * np.sin(2 * np.pi * freq * t + np.arange(6))


def test_solve_forward_carried_through_a_fast_motion_is_the_pose_to_round_off(monkeypatch):
    """A 2900 Hz loop that carries the PoseSolution: the first step of every tick uses the
    previous tick's factors and later ones keep them (chord steps) while they contract by
    1e-3; the result is the pose whose lengths it was given to 2e-14 m / rad. That bound:
    IK rounds the lengths to ~2e-16 m and FK amplifies it by ||J_NR^-1 2 L|| <~ 30 here;
    exact Newton from other guesses spreads over 1e-14 as well (its result depends on
    the guess in its last bits). One factorization per tick, at the solution."""
    poses = _fast_motion(2900)
    calls = {"getrf": 0}
    getrf = kin.lapack.dgetrf

    def counting(*a, **k):
        calls["getrf"] += 1
        return getrf(*a, **k)

    sol = kin.pose_solution(GEOM, poses[0])
    monkeypatch.setattr(kin.lapack, "dgetrf", counting)
    worst = 0.0
    for x in poses[1:]:
        sol = kin.solve_forward(GEOM, kin.inverse_kinematics(GEOM, x), sol)
        worst = max(worst, float(np.max(np.abs(sol.pose - x))))
    assert worst <= 2e-14
    assert calls["getrf"] <= len(poses) - 1
    # the same lengths again: the solution itself, unchanged (a pose at rest does not jitter)
    assert kin.solve_forward(GEOM, kin.inverse_kinematics(GEOM, sol.pose), sol) is sol


def test_solve_forward_from_a_far_guess_refactorizes_and_converges():
    # From home to a pose 0.2 m and 0.3 rad away the chord steps contract slowly: the
    # solver refactorizes and converges as Newton does.
    x = HOME + np.array([0.2, -0.1, 0.1, 0.3, 0.2, -0.3])
    sol = kin.solve_forward(GEOM, kin.inverse_kinematics(GEOM, x), kin.pose_solution(GEOM, HOME))
    np.testing.assert_allclose(sol.pose, x, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(sol.J, kin.inverse_jacobian(GEOM, sol.pose))


def test_forward_kinematics_reports_non_convergence():
    L = kin.inverse_kinematics(GEOM, HOME + np.array([0.2, -0.1, 0.1, 0.3, 0.2, -0.3]))
    with pytest.raises(kin.KinematicsError, match="residual") as info:
        kin.forward_kinematics(GEOM, L, max_iter=1)
    assert info.value.residual > 1e-3
    assert isinstance(info.value, ValueError)


def test_forward_kinematics_reports_singular_jacobian():
    # Platform in the base plane: every leg horizontal, df/dz = 2 l_z = 0 exactly.
    guess = np.zeros(6)
    with pytest.raises(kin.KinematicsError, match="singular.*residual"):
        kin.forward_kinematics(GEOM, kin.inverse_kinematics(GEOM, HOME), guess=guess)


@pytest.mark.parametrize("bad", [[1.2] * 5 + [-1.0], [1.2] * 5 + [float("nan")], [1.2] * 5])
def test_forward_kinematics_rejects_bad_lengths(bad):
    with pytest.raises(kin.KinematicsError):
        kin.forward_kinematics(GEOM, bad)


def test_newton_raphson_jacobian_matches_finite_differences():
    # df/dX by 4th-order central differences, h = 1e-4: truncation ~h^4 |f^(5)| ~1e-16,
    # rounding eps * |f| (~2) * 1.5 / h ~ 7e-12; tolerance 1e-9.
    rng = np.random.default_rng(5)
    h = 1e-4
    stencil = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / 12.0
    for _ in range(50):
        x = _box_pose(rng)
        L = kin.inverse_kinematics(GEOM, x)

        def f(X):
            l = kin.leg_vectors(GEOM, X)
            return np.sum(l * l, axis=1) - L * L

        num = np.empty((6, 6))
        for j in range(6):
            e = np.zeros(6)
            e[j] = h
            num[:, j] = sum(c * f(x + k * e) for c, k in zip(stencil, (-2, -1, 0, 1, 2))) / h
        np.testing.assert_allclose(kin.newton_raphson_jacobian(GEOM, x), num, rtol=0, atol=1e-9)


def _motions(rng, count):
    """Random smooth motions of all six axes: X(t) = X0 + A sin(w t + phi)."""
    out = []
    for _ in range(count):
        X0 = HOME + rng.uniform(-1, 1, 6) * np.array([0.1, 0.1, 0.1, 0.2, 0.2, 0.2])
        A = rng.uniform(-1, 1, 6) * np.array([0.15, 0.15, 0.15, 0.25, 0.25, 0.25])
        w = 2 * math.pi * rng.uniform(0.2, 1.0, 6)
        phi = rng.uniform(0, 2 * math.pi, 6)
        out.append((X0, A, w, phi))
    return out


def _samples(n_motions=30, n_times=5, seed=6):
    """(pose, twist, twist_dot, Ldot_fd, Lddot_fd, L) along the random motions."""
    rng = np.random.default_rng(seed)
    for X0, A, w, phi in _motions(rng, n_motions):
        for t in rng.uniform(0.0, 3.0, n_times):
            Ls = np.array(
                [
                    kin.inverse_kinematics(GEOM, X0 + A * np.sin(w * (t + k * FD_H) + phi))
                    for k in range(-4, 5)
                ]
            )
            x = X0 + A * np.sin(w * t + phi)
            xd = A * w * np.cos(w * t + phi)
            xdd = -A * w * w * np.sin(w * t + phi)
            tw = fr.twist_from_pose_rates(x, xd)
            twd = fr.twist_dot_from_pose_accels(x, xd, xdd)
            yield x, tw, twd, D1_8 @ Ls / FD_H, D2_8 @ Ls / FD_H**2, Ls[4]


def test_inverse_velocity_and_acceleration_match_finite_differences():
    second_order = 0.0
    for x, tw, twd, Ld, Ldd, _ in _samples():
        np.testing.assert_allclose(kin.inverse_velocity(GEOM, x, tw), Ld, rtol=0, atol=TOL_LDOT)
        np.testing.assert_allclose(
            kin.inverse_acceleration(GEOM, x, tw, twd), Ldd, rtol=0, atol=TOL_LDDOT
        )
        # Size of the velocity-product terms (J^-1 twist_dot - Lddot): the test only
        # discriminates if they are far above the tolerance.
        first_order = kin.inverse_jacobian(GEOM, x) @ twd
        second_order = max(second_order, float(np.max(np.abs(first_order - Ldd))))
    assert second_order > 1e-2 > 1e6 * TOL_LDDOT


def test_forward_velocity_and_acceleration_match_finite_differences():
    """The actuator-FMU chain: L -> FK -> forward_velocity(Ldot) -> forward_acceleration."""
    for x, tw, twd, Ld, Ldd, L in _samples(seed=7):
        pose = kin.forward_kinematics(GEOM, L)
        np.testing.assert_allclose(pose, x, rtol=0, atol=1e-9)
        assert np.linalg.norm(np.linalg.inv(kin.inverse_jacobian(GEOM, pose)), 2) <= J_NORM_MAX
        tw_fk = kin.forward_velocity(GEOM, pose, Ld)
        np.testing.assert_allclose(tw_fk, tw, rtol=0, atol=TOL_TWIST)
        twd_fk = kin.forward_acceleration(GEOM, pose, tw_fk, Ldd)
        np.testing.assert_allclose(twd_fk, twd, rtol=0, atol=TOL_TWIST_DOT)


def test_forward_inverse_velocity_acceleration_round_trip():
    # Pure linear algebra on a well-conditioned 6x6 (cond <= ~10): 1e-12.
    rng = np.random.default_rng(8)
    for _ in range(200):
        x = _box_pose(rng) * 0.5 + HOME * 0.5
        tw = rng.normal(size=6)
        twd = rng.normal(size=6)
        Ld = kin.inverse_velocity(GEOM, x, tw)
        np.testing.assert_allclose(kin.forward_velocity(GEOM, x, Ld), tw, rtol=0, atol=1e-12)
        Ldd = kin.inverse_acceleration(GEOM, x, tw, twd)
        np.testing.assert_allclose(
            kin.forward_acceleration(GEOM, x, tw, Ldd), twd, rtol=0, atol=1e-12
        )


def test_inverse_jacobian_rows():
    rng = np.random.default_rng(9)
    x = _box_pose(rng)
    J = kin.inverse_jacobian(GEOM, x)
    l = kin.leg_vectors(GEOM, x)
    u = l / np.linalg.norm(l, axis=1)[:, None]
    r = GEOM.platform_joints @ fr.rotation_xyz(x[3:]).T
    np.testing.assert_allclose(J[:, :3], u, rtol=0, atol=1e-15)
    np.testing.assert_allclose(J[:, 3:], np.cross(r, u), rtol=0, atol=1e-15)


def test_joint_angles_home_analytic_and_random_against_arccos():
    # Home: every leg has horizontal run d = |B_i - P_i| and rise 1.0 m, and both
    # plates are horizontal, so both angles are atan(d / 1.0) = 33.58 deg.
    d = math.sqrt(1.0 + 0.36 - 1.2 * math.cos(math.radians(40.0)))
    uj, sj = kin.joint_angles(GEOM, HOME)
    np.testing.assert_allclose(uj, math.atan2(d, 1.0), rtol=0, atol=1e-14)
    np.testing.assert_allclose(sj, math.atan2(d, 1.0), rtol=0, atol=1e-14)
    # Random: arccos of the dot products. A dot product off by ~eps gives an angle
    # off by eps / sin(angle); the smallest angle in this sample is 1.1 deg, so
    # <= 1.2e-14 rad; tolerance 1e-12.
    rng = np.random.default_rng(10)
    for _ in range(200):
        x = _box_pose(rng)
        l = kin.leg_vectors(GEOM, x)
        u = l / np.linalg.norm(l, axis=1)[:, None]
        n = fr.rotation_xyz(x[3:])[:, 2]
        uj, sj = kin.joint_angles(GEOM, x)
        np.testing.assert_allclose(uj, np.arccos(u[:, 2]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(sj, np.arccos(u @ n), rtol=0, atol=1e-12)


def _segment_distance_reference(p1, q1, p2, q2):
    """Exact minimum of the convex quadratic |p1 + s d1 - p2 - t d2|^2 on [0,1]^2.

    Independent of Ericson's clamping: the minimum is at the interior stationary
    point (if inside) or on one of the four edges, each a 1-D clamped quadratic.
    """
    d1, d2 = q1 - p1, q2 - p2

    def dist(s, t):
        return np.linalg.norm(p1 + s * d1 - p2 - t * d2)

    cands = []
    A = np.array([[d1 @ d1, -(d1 @ d2)], [-(d1 @ d2), d2 @ d2]])
    rhs = np.array([-(d1 @ (p1 - p2)), d2 @ (p1 - p2)])
    if abs(np.linalg.det(A)) > 1e-12 * (d1 @ d1) * (d2 @ d2):
        s, t = np.linalg.solve(A, rhs)
        if 0 <= s <= 1 and 0 <= t <= 1:
            cands.append(dist(s, t))
    for s in (0.0, 1.0):  # edges s fixed: best t
        t = np.clip(((p1 + s * d1 - p2) @ d2) / (d2 @ d2), 0, 1)
        cands.append(dist(s, t))
    for t in (0.0, 1.0):
        s = np.clip(((p2 + t * d2 - p1) @ d1) / (d1 @ d1), 0, 1)
        cands.append(dist(s, t))
    return min(cands)


def test_segment_distances_against_reference():
    # Both are a few dot products and one sqrt: 1e-12 absolute for |p| ~ 1.
    rng = np.random.default_rng(11)
    P1, Q1, P2, Q2 = (rng.normal(size=(400, 3)) for _ in range(4))
    # Parallel, collinear-overlapping, crossing and touching cases.
    P1[0], Q1[0], P2[0], Q2[0] = [0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]
    P1[1], Q1[1], P2[1], Q2[1] = [0, 0, 0], [1, 0, 0], [0.5, 0, 0], [2, 0, 0]
    P1[2], Q1[2], P2[2], Q2[2] = [-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]
    P1[3], Q1[3], P2[3], Q2[3] = [0, 0, 0], [1, 0, 0], [2, 0, 0.5], [3, 0, 0.5]
    d = kin.segment_distances(P1, Q1, P2, Q2)
    ref = np.array([_segment_distance_reference(*a) for a in zip(P1, Q1, P2, Q2)])
    np.testing.assert_allclose(d, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d[:4], [1.0, 0.0, 0.0, math.hypot(1.0, 0.5)], atol=1e-15)


def test_adjacent_leg_distances_home_and_pairs():
    # At home the closest points of adjacent legs are their shared-pair joints:
    # base chord 2*1.0*sin(10 deg) for legs 1-2, 3-4, 5-6 and platform chord
    # 2*0.6*sin(10 deg) for legs 2-3, 4-5, 6-1.
    d = kin.adjacent_leg_distances(GEOM, HOME)
    base = 2 * 1.0 * math.sin(math.radians(10))
    plat = 2 * 0.6 * math.sin(math.radians(10))
    np.testing.assert_allclose(d, [base, plat] * 3, rtol=0, atol=1e-12)
    rng = np.random.default_rng(12)
    for _ in range(50):
        x = _box_pose(rng)
        top = GEOM.base_joints + kin.leg_vectors(GEOM, x)
        for i in range(6):
            j = (i + 1) % 6
            ref = _segment_distance_reference(GEOM.base_joints[i], top[i], GEOM.base_joints[j], top[j])
            assert kin.adjacent_leg_distances(GEOM, x)[i] == pytest.approx(ref, abs=1e-12)
