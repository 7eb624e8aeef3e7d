"""The modal model (components/modal/model.py): validation, the modes of a physical
M, C, K, the continuous state space and the augmented modal mass (report C.3-C.7, eqs
3.11-3.12).

References: numpy.linalg.eig of M^-1 K (independent of the scipy.linalg.eigh the module
uses), the characteristic polynomial of each mode, and a physical-coordinate solve of
(M - J) x'' = W0 - C x' - K x for the coupled accelerations. Tolerances 1e-9 relative
(rounding of 6 x 6 eigen-decompositions is ~1e-13; a wrong transpose or sign is O(1)).
"""
from __future__ import annotations

import numpy as np
import pytest

from components.modal import (ModalModel, accelerations, augmented_mass, from_physical, modal_state_space,
                              modes_of_physical)

RNG = np.random.default_rng(11)


def _spd(rng, scale, n=6):
    A = rng.normal(size=(n, n))
    return scale * (A @ A.T / n + np.eye(n))


M = _spd(RNG, 300.0)
K = _spd(RNG, 2000.0)
C = 0.3 * M + 0.02 * K          # Rayleigh damping: modal


def test_modes_of_physical_are_mass_normalised_eigenvectors():
    k, Phi, d, is_modal = modes_of_physical(M, C, K)
    assert is_modal
    np.testing.assert_allclose(Phi.T @ M @ Phi, np.eye(6), rtol=0, atol=1e-12)
    np.testing.assert_allclose(Phi.T @ K @ Phi, np.diag(k), rtol=0, atol=1e-9 * k.max())
    np.testing.assert_allclose(d, 0.3 + 0.02 * k, rtol=1e-9)
    lam = np.sort(np.real(np.linalg.eig(np.linalg.solve(M, K))[0]))    # independent of eigh
    np.testing.assert_allclose(k, lam, rtol=1e-9)
    coupled = C + 40.0 * np.outer(np.eye(6)[0], np.eye(6)[1])
    assert not modes_of_physical(M, coupled, K)[3]


def test_from_physical_reproduces_the_physical_matrices():
    model = from_physical(M, C, K)
    Pinv = np.linalg.inv(model.Phi)
    # M = Phi^-T Phi^-1, K = Phi^-T diag(omega^2) Phi^-1, C = Phi^-T diag(2 zeta omega) Phi^-1
    np.testing.assert_allclose(Pinv.T @ Pinv, M, rtol=1e-9)
    np.testing.assert_allclose(Pinv.T @ np.diag(model.omega ** 2) @ Pinv, K, rtol=1e-9)
    np.testing.assert_allclose(Pinv.T @ np.diag(2 * model.zeta * model.omega) @ Pinv, C, rtol=1e-9)
    with pytest.raises(ValueError, match="not modal"):
        from_physical(M, C + 40.0 * np.outer(np.eye(6)[0], np.eye(6)[1]), K)
    with pytest.raises(ValueError, match="zero-frequency mode is damped"):
        from_physical(np.eye(6), np.eye(6), np.zeros((6, 6)))


def test_state_space_poles_are_each_modes_roots():
    model = ModalModel([0.0, 1.5, 4.0], [0.0, 0.2, 1.5], RNG.normal(size=(6, 3)))
    ss = model.state_space()
    poles = np.sort_complex(np.linalg.eigvals(ss.A))
    roots = np.sort_complex(np.concatenate([np.roots([1.0, 2 * z * w, w * w])
                                            for w, z in zip(model.omega, model.zeta)]))
    np.testing.assert_allclose(poles, roots, rtol=0, atol=1e-12)
    # x = Phi eta, xd = Phi eta_dot, xdd = Phi eta_ddot with eta_ddot = Phi^T W - d eta_d - k eta
    s = RNG.normal(size=6)
    W = RNG.normal(size=6)
    eta_dd = model.Phi.T @ W - model.damping * s[3:] - model.stiffness * s[:3]
    np.testing.assert_allclose(ss.Cx @ s, model.Phi @ s[:3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ss.Cv @ s, model.Phi @ s[3:], rtol=0, atol=1e-15)
    np.testing.assert_allclose(ss.Ca @ s + ss.Da @ W, model.Phi @ eta_dd, rtol=0, atol=1e-12)
    np.testing.assert_allclose((ss.A @ s + ss.B @ W)[3:], eta_dd, rtol=0, atol=1e-12)
    # the model's state space is the one of its stiffness and damping
    other = modal_state_space(model.stiffness, model.damping, model.Phi)
    np.testing.assert_array_equal(other.A, ss.A)


def test_complete_modes_give_the_inverse_mass():
    model = from_physical(M, C, K)
    np.testing.assert_allclose(model.state_space().Da, np.linalg.inv(M), rtol=1e-9)


def test_augmented_mass_couples_the_modes_like_the_physical_equations():
    # report eq 3.12: a body with spatial inertia M_r on the coordinates adds
    # Phi^T M_r Phi to the modal mass; in physical coordinates (M + M_r) x'' = W0 - C x' - K x
    model = from_physical(M, C, K)
    Phi = model.Phi
    M_r = _spd(RNG, 50.0)
    np.testing.assert_allclose(augmented_mass(Phi, M_r), np.eye(6) + Phi.T @ M_r @ Phi, rtol=1e-15)
    eta, eta_d = RNG.normal(size=6), RNG.normal(size=6)
    W0 = RNG.normal(scale=100.0, size=6)
    x, xd = Phi @ eta, Phi @ eta_d
    xdd = np.linalg.solve(M + M_r, W0 - C @ xd - K @ x)
    np.testing.assert_allclose(Phi @ accelerations(model, eta, eta_d, W0, -M_r), xdd, rtol=1e-9)
    # without an attached body: M x'' = W0 - C x' - K x
    np.testing.assert_allclose(Phi @ accelerations(model, eta, eta_d, W0),
                               np.linalg.solve(M, W0 - C @ xd - K @ x), rtol=1e-9)


def test_bad_modal_data_are_refused_naming_every_field():
    with pytest.raises(ValueError) as err:
        ModalModel([1.0, -2.0], [0.1, -0.1], np.zeros((6, 2)))
    assert "omega" in str(err.value) and "zeta" in str(err.value)
    with pytest.raises(ValueError, match="6 x n"):
        ModalModel([1.0, 2.0], [0.1, 0.1], np.zeros((5, 2)))
    with pytest.raises(ValueError, match="finite"):
        ModalModel([np.nan], [0.1], np.zeros((6, 1)))
    m = ModalModel([1.0], [0.1], np.ones(6))       # one mode may be given as a 6-vector
    assert m.Phi.shape == (6, 1) and m.n_modes == 1 and not m.Phi.flags.writeable
