"""Exact zero-order-hold discretisation of modal dynamics (report appendix D,
components/modal/discrete.py) and the sampled free and forced response.

References are independent of scipy.linalg.expm: closed-form free and step responses of
a damped oscillator written out here for zeta < 1, = 1, > 1 (and zeta = 0), a free body
(x = x0 + v0 t + F t^2 / 2m), and the report's own closed forms D.6-D.8.

Tolerances. The discretisation is exact, so the only differences are rounding: expm is
accurate to a few ulp of its largest entry (~1e-15), the recursion s_{n+1} = phi s_n +
Gamma u adds ~1e-16 per step relative, so after 500 steps errors are ~1e-13 of the
response amplitude. 1e-9 leaves four orders of margin and still catches any wrong
formula: the report's printed D.8 inverse (-1/omega for -1/omega^2) or a forward-Euler
step at h = 0.01 s give errors of 1e-3 or more.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from components.modal import ModalModel, held_response, zoh

H = 0.01          # report 2.3: 100 Hz
N_STEPS = 500     # 5 s: several periods of every mode below
TOL = 1e-9        # see module docstring


# --- closed forms (independent of expm) -------------------------------------------

def free_response(x0, v0, w, z, t):
    """x(t), v(t) of x'' + 2 z w x' + w^2 x = 0, x(0) = x0, x'(0) = v0."""
    t = np.asarray(t, dtype=float)
    if w == 0.0:
        raise ValueError("no closed form needed here for w = 0")
    if z < 1.0:
        wd = w * math.sqrt(1.0 - z * z)
        e = np.exp(-z * w * t)
        A, B = x0, (v0 + z * w * x0) / wd
        x = e * (A * np.cos(wd * t) + B * np.sin(wd * t))
        v = e * (v0 * np.cos(wd * t) - (A * wd + z * w * B) * np.sin(wd * t))
    elif z == 1.0:
        e = np.exp(-w * t)
        c = v0 + w * x0
        x = e * (x0 + c * t)
        v = e * (v0 - w * c * t)
    else:
        s = math.sqrt(z * z - 1.0)
        r1, r2 = -w * (z - s), -w * (z + s)
        A = (v0 - r2 * x0) / (r1 - r2)
        B = x0 - A
        x = A * np.exp(r1 * t) + B * np.exp(r2 * t)
        v = A * r1 * np.exp(r1 * t) + B * r2 * np.exp(r2 * t)
    return x, v


def step_response(x0, v0, m, c, k, F, t):
    """x, v, a of m x'' + c x' + k x = F (constant) from x0, v0."""
    w = math.sqrt(k / m)
    z = c / (2.0 * math.sqrt(k * m))
    xs = F / k
    u, v = free_response(x0 - xs, v0, w, z, t)
    x = xs + u
    a = (F - c * v - k * x) / m
    return x, v, a


# One axis per damping case: (m, c, k), zeta in the comment. c = 2 sqrt(k m) exactly
# for the critical axes (sqrt(36) = 6, sqrt(400) = 20 are exact in binary).
AXES = [
    (500.0, 500.0, 1500.0),    # zeta 0.289 (report table 4.1, x)
    (4.0, 12.0, 9.0),          # zeta 1 exactly (critical)
    (250.0, 2500.0, 1000.0),   # zeta 2.5 (over-damped)
    (2.0, 0.0, 50.0),          # zeta 0 (undamped)
    (10.0, 40.0, 40.0),        # zeta 1 exactly (critical), second case
    (3.0, 60.0, 12.0),         # zeta 5 (heavily over-damped)
]
M_D = np.array([a[0] for a in AXES])
C_D = np.array([a[1] for a in AXES])
K_D = np.array([a[2] for a in AXES])
X0 = np.array([0.1, -0.05, 0.08, 0.02, -0.1, 0.03])
V0 = np.array([0.0, 0.2, -0.1, 0.05, 0.1, -0.3])


def _zeta(i):
    m, c, k = AXES[i]
    return c / (2.0 * math.sqrt(k * m))


def test_damping_cases_cover_under_critical_and_over():
    z = [_zeta(i) for i in range(6)]
    assert z[1] == 1.0 and z[4] == 1.0
    assert z[0] < 1 and z[3] == 0.0 and z[2] > 1 and z[5] > 1


def _decoupled():
    """Six decoupled axes as modes: omega = sqrt(k/m), Phi = diag(1/sqrt(m)) (Phi^T M Phi = I)."""
    return ModalModel(np.sqrt(K_D / M_D), [_zeta(i) for i in range(6)], np.diag(1.0 / np.sqrt(M_D)))


def _sampled(model, x0, v0, F, n=N_STEPS):
    """x, xd, xdd at t_1..t_n under the wrench F held from t_0."""
    ss = model.state_space()
    phi, Gamma = zoh(ss.A, ss.B, H)
    Phi_inv = np.linalg.inv(model.Phi)
    s = held_response(phi, Gamma, np.concatenate([Phi_inv @ x0, Phi_inv @ v0]), np.tile(F, (n, 1)))[1:]
    return s @ ss.Cx.T, s @ ss.Cv.T, s @ ss.Ca.T + ss.Da @ F


@pytest.mark.parametrize("F", [np.zeros(6), np.array([300.0, -20.0, 150.0, 5.0, -80.0, 10.0])],
                         ids=["free", "forced"])
def test_free_and_forced_response_equal_the_closed_form_for_every_damping(F):
    x, v, a = _sampled(_decoupled(), X0, V0, F)
    t = H * np.arange(1, N_STEPS + 1)
    for i, (m, c, k) in enumerate(AXES):
        xe, ve, ae = step_response(X0[i], V0[i], m, c, k, F[i], t)
        np.testing.assert_allclose(x[:, i], xe, rtol=0, atol=TOL, err_msg=f"axis {i} x")
        np.testing.assert_allclose(v[:, i], ve, rtol=0, atol=TOL, err_msg=f"axis {i} xd")
        # xdd under the held force (left limit at the sample), report C.7
        np.testing.assert_allclose(a[:, i], ae, rtol=0, atol=TOL * max(1.0, k / m), err_msg=f"axis {i} xdd")


def test_zero_frequency_modes_are_exact():
    # omega = 0 (a free body): x = x0 + v0 t + F t^2 / (2 m) exactly. The report's D.4
    # needs A^-1, which does not exist here; the block exponential does not.
    m = np.array([500.0, 500.0, 500.0, 250.0, 250.0, 250.0])
    F = np.array([10.0, -5.0, 2.0, 1.0, 0.5, -2.0])
    x, v, a = _sampled(ModalModel(np.zeros(6), np.zeros(6), np.diag(1.0 / np.sqrt(m))), X0, V0, F, n=100)
    t = H * np.arange(1, 101)[:, None]
    np.testing.assert_allclose(x, X0 + V0 * t + F / m * t ** 2 / 2, rtol=0, atol=TOL)
    np.testing.assert_allclose(v, V0 + F / m * t, rtol=0, atol=TOL)
    np.testing.assert_allclose(a, np.broadcast_to(F / m, a.shape), rtol=0, atol=TOL)


def test_held_response_is_the_recursion_and_zoh_the_exponential():
    # phi = e^{A h} for a rotation generator (exact: cos, sin), Gamma its integral
    w = 3.0
    A = np.array([[0.0, w], [-w, 0.0]])
    B = np.array([[0.0], [1.0]])
    phi, Gamma = zoh(A, B, H)
    c, s = math.cos(w * H), math.sin(w * H)
    np.testing.assert_allclose(phi, [[c, s], [-s, c]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(Gamma[:, 0], [(1 - c) / w, s / w], rtol=0, atol=1e-15)
    u = np.array([[1.0], [-2.0], [0.5]])
    out = held_response(phi, Gamma, [1.0, 0.0], u)
    assert out.shape == (4, 2)
    s_ = np.array([1.0, 0.0])
    for j in range(3):
        s_ = phi @ s_ + Gamma @ u[j]
        np.testing.assert_array_equal(out[j + 1], s_)


# --- the report's closed forms (appendix D) --------------------------------------------

def test_report_d7_closed_form_matches_expm_for_zeta_below_one():
    # Report D.6-D.7 for one mode; valid for 0 <= zeta < 1 only.
    w, z, T = 2.3, 0.3, 0.01
    rz = math.sqrt(1 - z * z)
    e = math.exp(-z * w * T)
    s = math.sin(w * T * rz)
    phi1 = -1 / rz * e * math.sin(w * T * rz - math.acos(z))
    phi2 = 2 * z / rz * e * s
    phi3 = 1 / (w * rz) * e * s
    phi4 = -w / rz * e * s
    phi_report = np.array([[phi1 + phi2, phi3], [phi4, phi1]])
    ss = ModalModel([w], [z], np.eye(6)[:, :1]).state_space()
    phi, Gamma = zoh(ss.A, ss.B, T)
    np.testing.assert_allclose(phi, phi_report, rtol=0, atol=1e-14)
    # Gamma = -A^-1 (I - e^{AT}) B (report D.4 with T for the printed tau), with
    # A^-1 = [[-2 zeta / w, -1 / w^2], [1, 0]]; B = (0, 1) for a unit modal force.
    A_inv = np.array([[-2 * z / w, -1 / w ** 2], [1.0, 0.0]])
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    np.testing.assert_allclose(A @ A_inv, np.eye(2), atol=1e-15)
    gamma = -A_inv @ (np.eye(2) - phi_report) @ np.array([0.0, 1.0])
    np.testing.assert_allclose(Gamma[:, 0], gamma, rtol=1e-9, atol=1e-15)
    # The printed D.8 (-1/omega in element (1,2)) is not the inverse unless omega = 1.
    A_inv_printed = np.array([[-2 * z / w, -1 / w], [1.0, 0.0]])
    assert not np.allclose(A @ A_inv_printed, np.eye(2), atol=1e-3)
