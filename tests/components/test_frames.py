"""Tests of components/frames.py against independent constructions.

Independent references: scipy.spatial.transform.Rotation (extrinsic "xyz" Euler
angles = Rz Ry Rx), elementary rotations written out here, and numerical
derivatives of R(t) and omega(t) along smooth angle paths.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from components import frames as fr

RNG_SEED = 12345

# 4th-order central first-derivative stencil (offsets -2..2).
D1_4 = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / 12.0


def _rx(a):
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def _ry(b):
    return np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])


def _rz(g):
    return np.array([[math.cos(g), -math.sin(g), 0], [math.sin(g), math.cos(g), 0], [0, 0, 1]])


def _random_angles(rng, n, beta_max_deg=85.0):
    out = np.empty((n, 3))
    out[:, 0] = rng.uniform(-math.pi, math.pi, n)
    out[:, 1] = rng.uniform(-1, 1, n) * math.radians(beta_max_deg)
    out[:, 2] = rng.uniform(-math.pi, math.pi, n)
    return out


def test_rotation_matches_elementary_product_and_scipy():
    # Tolerance 1e-14: both sides are a few products of cos/sin (each within 1 ulp),
    # so the difference is a few eps.
    rng = np.random.default_rng(RNG_SEED)
    for ang in _random_angles(rng, 500):
        R = fr.rotation_xyz(ang)
        expected = _rz(ang[2]) @ _ry(ang[1]) @ _rx(ang[0])
        np.testing.assert_allclose(R, expected, rtol=0, atol=1e-14)
        # scipy lower-case "xyz" = extrinsic (fixed-axis) x, then y, then z.
        np.testing.assert_allclose(
            R, Rotation.from_euler("xyz", ang).as_matrix(), rtol=0, atol=1e-14
        )


def test_rotation_orthonormal_det_one():
    # R^T R = I and det R = 1 to 1e-14 (rounding of 3-term sums of products <= 1).
    rng = np.random.default_rng(RNG_SEED + 1)
    for ang in _random_angles(rng, 500):
        R = fr.rotation_xyz(ang)
        np.testing.assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-14)
        assert abs(np.linalg.det(R) - 1.0) < 1e-14


def test_rotation_element_22_sign_corrects_report_eq_2_19():
    # Report eq (2.19) prints R(2,2) = sg sb sa - cg ca; the product gives +.
    a, b, g = 0.3, -0.2, 0.4
    R = fr.rotation_xyz([a, b, g])
    correct = math.sin(g) * math.sin(b) * math.sin(a) + math.cos(g) * math.cos(a)
    printed = math.sin(g) * math.sin(b) * math.sin(a) - math.cos(g) * math.cos(a)
    assert R[1, 1] == pytest.approx(correct, abs=1e-15)
    assert abs(R[1, 1] - printed) > 1.0


def test_angles_from_rotation_round_trip():
    # |beta| <= 85 deg keeps the atan2 arguments well conditioned: error ~ eps/cos(beta)
    # ~ 3e-15, tolerance 1e-12.
    rng = np.random.default_rng(RNG_SEED + 2)
    for ang in _random_angles(rng, 1000):
        back = fr.angles_from_rotation(fr.rotation_xyz(ang))
        np.testing.assert_allclose(back, ang, rtol=0, atol=1e-12)


def test_skew_is_cross_product():
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(100):
        v, w = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(fr.skew(v) @ w, np.cross(v, w), rtol=0, atol=1e-14)
        np.testing.assert_array_equal(fr.skew(v), -fr.skew(v).T)


def test_euler_rate_matrix_gives_omega_in_inertial_frame():
    """skew(E theta_dot) == Rdot R^T, Rdot by 4th-order central differences.

    Path theta(t) = theta0 + rates t, h = 1e-3: truncation h^4/30 |R^(5)| <= 3e-14
    |rates|^5 (|rates| <= 2 rad/s -> 1e-12), rounding eps * 1.5 / h ~ 3e-13;
    tolerance 1e-10. A frame mix-up ({P} instead of {I}, i.e. R^T Rdot) differs by O(1).
    """
    rng = np.random.default_rng(RNG_SEED + 4)
    h = 1e-3
    for ang in _random_angles(rng, 300, beta_max_deg=80.0):
        rates = rng.uniform(-2.0, 2.0, 3)
        Rs = [fr.rotation_xyz(ang + k * h * rates) for k in (-2, -1, 0, 1, 2)]
        Rdot = sum(c * R for c, R in zip(D1_4, Rs)) / h
        W = Rdot @ Rs[2].T
        omega = fr.omega_from_angle_rates(ang, rates)
        np.testing.assert_allclose(fr.skew(omega), W, rtol=0, atol=1e-10)
        np.testing.assert_allclose(fr.euler_rate_matrix(ang) @ rates, omega, rtol=0, atol=1e-15)


def test_euler_rate_matrix_determinant_is_cos_beta():
    rng = np.random.default_rng(RNG_SEED + 5)
    for ang in _random_angles(rng, 100):
        assert np.linalg.det(fr.euler_rate_matrix(ang)) == pytest.approx(
            math.cos(ang[1]), abs=1e-14
        )


def _angle_path(t, theta0, amp, w, phi):
    s, c = np.sin(w * t + phi), np.cos(w * t + phi)
    return theta0 + amp * s, amp * w * c, -amp * w * w * s


def test_omega_dot_matches_numerical_derivative_of_omega():
    """omega_dot_from_angle_accels vs d/dt of omega(t) = E(theta) theta_dot.

    theta(t) = theta0 + A sin(w t + phi), w <= 2 rad/s, A <= 1 rad; 4th-order
    stencil, h = 1e-3: truncation h^4/30 |omega^(5)| ~ 1e-12 * O(10), rounding
    eps |omega| * 1.5 / h ~ 1e-12; tolerance 1e-9 rad/s^2. Dropping Edot theta_dot
    would err by O(|theta_dot|^2) ~ 1.
    """
    rng = np.random.default_rng(RNG_SEED + 6)
    h = 1e-3
    edot_terms = []
    for _ in range(200):
        theta0 = rng.uniform(-0.5, 0.5, 3)
        amp = rng.uniform(-1.0, 1.0, 3) * np.array([1.0, 0.5, 1.0])
        w = rng.uniform(0.3, 2.0, 3)
        phi = rng.uniform(0, 2 * math.pi, 3)
        t0 = rng.uniform(0, 5)
        oms = []
        for k in (-2, -1, 0, 1, 2):
            th, thd, _ = _angle_path(t0 + k * h, theta0, amp, w, phi)
            oms.append(fr.omega_from_angle_rates(th, thd))
        omega_dot_num = sum(c * o for c, o in zip(D1_4, oms)) / h
        th, thd, thdd = _angle_path(t0, theta0, amp, w, phi)
        omega_dot = fr.omega_dot_from_angle_accels(th, thd, thdd)
        np.testing.assert_allclose(omega_dot, omega_dot_num, rtol=0, atol=1e-9)
        edot_terms.append(np.linalg.norm(fr.euler_rate_matrix_dot(th, thd) @ thd))
    # The Edot term is really exercised (otherwise the test could not fail): it
    # reaches O(1) rad/s^2, 1e8 times the tolerance.
    assert max(edot_terms) > 0.1


def test_rate_and_acceleration_round_trips():
    # Inverse of a 3x3 with det cos(beta) >= cos(80 deg) = 0.17: error <= ~ 10 eps
    # * |value|; tolerance 1e-12 for |values| <= ~10.
    rng = np.random.default_rng(RNG_SEED + 7)
    for ang in _random_angles(rng, 500, beta_max_deg=80.0):
        rates = rng.uniform(-2, 2, 3)
        accels = rng.uniform(-5, 5, 3)
        om = fr.omega_from_angle_rates(ang, rates)
        np.testing.assert_allclose(fr.angle_rates_from_omega(ang, om), rates, rtol=0, atol=1e-12)
        omd = fr.omega_dot_from_angle_accels(ang, rates, accels)
        np.testing.assert_allclose(
            fr.angle_accels_from_omega_dot(ang, rates, omd), accels, rtol=0, atol=1e-12
        )


def test_twist_round_trips_and_linear_pass_through():
    rng = np.random.default_rng(RNG_SEED + 8)
    for _ in range(300):
        pose = np.concatenate([rng.uniform(-1, 1, 3), _random_angles(rng, 1, 80.0)[0]])
        rates = rng.uniform(-2, 2, 6)
        accels = rng.uniform(-5, 5, 6)
        tw = fr.twist_from_pose_rates(pose, rates)
        twd = fr.twist_dot_from_pose_accels(pose, rates, accels)
        np.testing.assert_array_equal(tw[:3], rates[:3])
        np.testing.assert_array_equal(twd[:3], accels[:3])
        np.testing.assert_allclose(tw[3:], fr.omega_from_angle_rates(pose[3:], rates[3:]), atol=0)
        np.testing.assert_allclose(fr.pose_rates_from_twist(pose, tw), rates, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            fr.pose_accels_from_twist_dot(pose, rates, twd), accels, rtol=0, atol=1e-12
        )


def test_gimbal_lock_refused():
    with pytest.raises(ValueError, match="beta"):
        fr.angle_rates_from_omega([0.0, math.pi / 2, 0.0], [0.0, 0.0, 1.0])


# --- wrenches ---------------------------------------------------------------------------

def test_shift_wrench_moves_the_moment_point():
    # A force F at a point P (a pure force about P): about any point B its moment is
    # (P - B) x F, written out component by component here. The power of a wrench on a
    # rigid-body twist (v_B, omega) is F . v_B + M_B . omega whichever point it is taken
    # about (v_B = v_A + omega x (B - A)): the invariant the shift must keep.
    rng = np.random.default_rng(RNG_SEED + 20)
    for _ in range(100):
        F = rng.normal(size=3)
        P, B = rng.normal(size=3), rng.normal(size=3)
        W_P = np.concatenate([F, np.zeros(3)])
        r = P - B
        expected = [r[1] * F[2] - r[2] * F[1], r[2] * F[0] - r[0] * F[2], r[0] * F[1] - r[1] * F[0]]
        W_B = fr.shift_wrench(W_P, r)
        np.testing.assert_array_equal(W_B[:3], F)
        np.testing.assert_allclose(W_B[3:], expected, rtol=0, atol=1e-14)
        M_A = rng.normal(size=3)
        A = rng.normal(size=3)
        W_A = np.concatenate([F, M_A])
        v_A, w = rng.normal(size=3), rng.normal(size=3)
        v_B = v_A + np.cross(w, B - A)
        W_B = fr.shift_wrench(W_A, A - B)
        assert W_B[:3] @ v_B + W_B[3:] @ w == pytest.approx(W_A[:3] @ v_A + W_A[3:] @ w, abs=1e-12)
        # back again
        np.testing.assert_allclose(fr.shift_wrench(W_B, B - A), W_A, rtol=0, atol=1e-14)


def test_rotate_wrench_changes_the_axes_of_force_and_moment():
    rng = np.random.default_rng(RNG_SEED + 21)
    for _ in range(50):
        R = Rotation.random(random_state=rng).as_matrix()
        W = rng.normal(size=6)
        out = fr.rotate_wrench(R, W)
        np.testing.assert_allclose(out, np.concatenate([R @ W[:3], R @ W[3:]]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(fr.rotate_wrench(R.T, out), W, rtol=0, atol=1e-14)
        # a change of frame: rotating then shifting by r expressed in the new axes is
        # shifting by R^T r in the old axes, then rotating
        r = rng.normal(size=3)
        np.testing.assert_allclose(fr.shift_wrench(fr.rotate_wrench(R, W), r),
                                   fr.rotate_wrench(R, fr.shift_wrench(W, R.T @ r)), rtol=0, atol=1e-13)


def test_tuple_and_array_wrench_transforms_agree():
    # the 2900 Hz robot core uses the tuple path: it must be the same operation (the shift
    # bit for bit; numpy's matrix product may sum the rotation in another order: 1e-13)
    rng = np.random.default_rng(RNG_SEED + 22)
    for _ in range(200):
        R = Rotation.random(random_state=rng).as_matrix()
        W, r = rng.normal(size=6) * 100.0, rng.normal(size=3)
        Rt = tuple(tuple(float(x) for x in row) for row in R)
        np.testing.assert_array_equal(np.array(fr.shift_wrench_tuple(W.tolist(), r.tolist())), fr.shift_wrench(W, r))
        np.testing.assert_allclose(np.array(fr.rotate_wrench_tuple(Rt, W.tolist())), fr.rotate_wrench(R, W),
                                   rtol=0, atol=1e-13)
