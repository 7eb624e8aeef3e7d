"""The modal model of a structure or an emulated base (report C.3-C.5; ch. 3).

Six coordinates x (for the VES base: x, y, z, alpha, beta, gamma displacements, m and
rad; for the SRMS: the end-effector pose, report 3) are described by n modes,

    x = Phi eta,     eta_i'' + 2 zeta_i omega_i eta_i' + omega_i^2 eta_i = (Phi^T W)_i

(report C.3-C.5), with natural frequencies omega_i [rad/s], damping ratios zeta_i [-] and
mass-normalised mode shapes Phi (6 x n; Phi^T M Phi = I for the physical mass M, so
translation rows are in 1/sqrt(kg) and rotation rows in rad/sqrt(kg m^2)). W is the
generalised force of the coordinates (forces, N, then moments, N m); the modal force is
Phi^T W.

State space (report C.5, C.7), s = (eta, eta_dot) (2n states)::

    s' = A s + B W,      A = [[0, I], [-diag(k), -diag(d)]],   B = [[0], [Phi^T]]
    x = Cx s,  x' = Cv s,  x'' = Ca s + Da W,   Cx = [Phi, 0], Cv = [0, Phi],
    Ca = Phi [-diag(k), -diag(d)],  Da = Phi Phi^T

with modal stiffness k_i = omega_i^2 [1/s^2] and damping d_i = 2 zeta_i omega_i [1/s]
(:func:`modal_state_space` takes k and d directly, so a zero-frequency mode with damping
needs no zeta).

With a modal mass A other than I (the augmented modal mass below, for a body the model
carries), ``A eta'' + diag(d) eta' + diag(k) eta = Phi^T W`` has

    A = [[0, I], [-A^-1 diag(k), -A^-1 diag(d)]],   B = [[0], [A^-1 Phi^T]],
    Ca = Phi [-A^-1 diag(k), -A^-1 diag(d)],         Da = Phi A^-1 Phi^T

(``modal_state_space(..., mass=A)``); Cx and Cv are unchanged.

A body attached to the coordinates whose reaction is linear in their acceleration,
W = W0 + J x'' (for a rigid body J = -M_r, its spatial inertia), couples the modes through
the augmented modal mass (report eqs 3.11-3.12, A = I + Phi^T M_r Phi)::

    (I - Phi^T J Phi) eta'' = Phi^T W0 - diag(d) eta' - diag(k) eta

(:func:`augmented_mass`, :func:`accelerations`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..arrays import read_only

__all__ = [
    "MODAL_TOL",
    "ModalModel",
    "ModalStateSpace",
    "modal_problems",
    "modal_state_space",
    "modes_of_physical",
    "from_physical",
    "augmented_mass",
    "accelerations",
]

#: Phi^T C Phi counts as diagonal when its largest off-diagonal entry is at most this
#: times its largest entry. Rounding in eigh leaves ~1e-15 for a well-conditioned M;
#: a coupling this small changes the response by no more than the same fraction.
MODAL_TOL = 1e-12


def modal_problems(omega, zeta, Phi) -> list[tuple[str, str]]:
    """Every problem of modal data (field, text); [] when they are a modal model.

    Parameters
    ----------
    omega, zeta : ndarray, (n,)
        Natural frequencies, rad/s, and damping ratios, -; both >= 0, n >= 1.
    Phi : ndarray, (6, n)
        Mode shapes, one column per mode.
    """
    out = []
    for name, a, nd in (("omega", omega, 1), ("zeta", zeta, 1), ("Phi", Phi, 2)):
        if a.ndim != nd or a.size == 0:
            out.append((name, f"must be a {'vector' if nd == 1 else '6 x n matrix'}, got shape {a.shape}"))
        elif not np.all(np.isfinite(a)):
            out.append((name, "must contain finite numbers only"))
    if out:
        return out
    n = omega.shape[0]
    if zeta.shape != (n,):
        out.append(("zeta", f"must have one entry per mode ({n}, as omega), got {zeta.shape[0]}"))
    if Phi.shape != (6, n):
        out.append(("Phi", f"must be 6 x n with n = {n} modes (rows x, y, z, alpha, beta, gamma; "
                           f"one column per mode), got shape {Phi.shape}"))
    if np.any(omega < 0):
        out.append(("omega", f"natural frequencies must be >= 0, got {omega.tolist()}"))
    if np.any(zeta < 0):
        out.append(("zeta", f"damping ratios must be >= 0 (negative damping is unstable), got {zeta.tolist()}"))
    return out


@dataclass(frozen=True)
class ModalModel:
    """A validated modal model (module docstring).

    Attributes
    ----------
    omega : ndarray, (n,)
        Natural frequencies, rad/s, >= 0.
    zeta : ndarray, (n,)
        Damping ratios, >= 0 (under-, critically or over-damped).
    Phi : ndarray, (6, n)
        Mass-normalised mode shapes, x = Phi eta.

    Raises
    ------
    ValueError
        Naming every offending field.
    """

    omega: np.ndarray
    zeta: np.ndarray
    Phi: np.ndarray

    def __post_init__(self):
        omega, zeta, Phi = (np.array(a, dtype=float) for a in (self.omega, self.zeta, self.Phi))
        if Phi.ndim == 1 and omega.shape == (1,) and Phi.shape == (6,):
            Phi = Phi.reshape(6, 1)
        problems = modal_problems(omega, zeta, Phi)
        if problems:
            raise ValueError("invalid modal model: " + "; ".join(f"{f}: {t}" for f, t in problems))
        for name, a in (("omega", omega), ("zeta", zeta), ("Phi", Phi)):
            object.__setattr__(self, name, read_only(a))

    @property
    def n_modes(self) -> int:
        return int(self.omega.shape[0])

    @property
    def stiffness(self) -> np.ndarray:
        """Modal stiffness k = omega^2, (n,), 1/s^2."""
        return np.array(self.omega) ** 2

    @property
    def damping(self) -> np.ndarray:
        """Modal damping d = 2 zeta omega, (n,), 1/s."""
        return 2.0 * np.array(self.zeta) * np.array(self.omega)

    def state_space(self) -> "ModalStateSpace":
        """The continuous state space of the modes (:func:`modal_state_space`)."""
        return modal_state_space(self.stiffness, self.damping, self.Phi)


@dataclass(frozen=True)
class ModalStateSpace:
    """Continuous modal state space, s = (eta, eta_dot) (module docstring).

    Attributes
    ----------
    A : ndarray, (2n, 2n)
    B : ndarray, (2n, 6)
        Per N and N m of the generalised force W.
    Cx, Cv, Ca : ndarray, (6, 2n)
        Coordinates, their rates and accelerations from the state.
    Da : ndarray, (6, 6)
        Acceleration per unit of W (Phi Phi^T, = M^-1 for a complete set of modes).
    """

    A: np.ndarray
    B: np.ndarray
    Cx: np.ndarray
    Cv: np.ndarray
    Ca: np.ndarray
    Da: np.ndarray


def modal_state_space(stiffness, damping, Phi, mass=None) -> ModalStateSpace:
    """State space of modes with stiffness k and damping d (report C.5, C.7).

    Parameters
    ----------
    stiffness : array_like, (n,)
        k_i = omega_i^2, 1/s^2.
    damping : array_like, (n,)
        d_i = 2 zeta_i omega_i, 1/s.
    Phi : array_like, (6, n)
        Mass-normalised mode shapes.
    mass : array_like (n, n), optional
        The modal mass, symmetric positive definite: the augmented modal mass
        I + Phi^T M_r Phi of a body the modes carry (:func:`augmented_mass`, report eq
        3.12; module docstring). None: I (the modes alone).

    Returns
    -------
    ModalStateSpace
    """
    Phi = np.asarray(Phi, dtype=float)
    n = Phi.shape[1]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    B = np.zeros((2 * n, Phi.shape[0]))
    if mass is not None:
        cho = scipy.linalg.cho_factor(np.asarray(mass, dtype=float))
        A[n:, :n] = -scipy.linalg.cho_solve(cho, np.diag(stiffness))
        A[n:, n:] = -scipy.linalg.cho_solve(cho, np.diag(damping))
        B[n:, :] = scipy.linalg.cho_solve(cho, Phi.T)      # A eta'' = Phi^T W (report eq 3.12)
        Ca = Phi @ A[n:, :]
        Da = Phi @ B[n:, :]
        Cx = np.zeros((Phi.shape[0], 2 * n))
        Cx[:, :n] = Phi
        Cv = np.zeros((Phi.shape[0], 2 * n))
        Cv[:, n:] = Phi
        return ModalStateSpace(*(read_only(a) for a in (A, B, Cx, Cv, Ca, Da)))
    A[n:, :n] = -np.diag(stiffness)
    A[n:, n:] = -np.diag(damping)
    B[n:, :] = Phi.T                       # report C.5: (Phi^T W) row i drives mode i
    Cx = np.zeros((Phi.shape[0], 2 * n))
    Cx[:, :n] = Phi
    Cv = np.zeros((Phi.shape[0], 2 * n))
    Cv[:, n:] = Phi
    Ca = Phi @ A[n:, :]                    # report C.7: Phi(-omega^2 eta - 2 zeta omega eta_dot)
    Da = Phi @ Phi.T                       # report C.7: + Phi Phi^T W
    return ModalStateSpace(*(read_only(a) for a in (A, B, Cx, Cv, Ca, Da)))


def modes_of_physical(M, C, K) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Mass-normalised modes of M x'' + C x' + K x = W, and whether C is modal.

    Parameters
    ----------
    M : array_like, (6, 6)
        Symmetric positive definite mass, kg and kg m^2.
    C : array_like, (6, 6)
        Damping, N s/m and N m s/rad.
    K : array_like, (6, 6)
        Symmetric positive semi-definite stiffness, N/m and N m/rad.

    Returns
    -------
    stiffness : ndarray, (6,)
        Eigenvalues of K v = lambda M v (omega^2), 1/s^2, ascending; rounding negatives
        clipped to 0.
    Phi : ndarray, (6, 6)
        Eigenvectors, Phi^T M Phi = I.
    damping : ndarray, (6,)
        Diagonal of Phi^T C Phi (2 zeta omega), 1/s.
    is_modal : bool
        Phi^T C Phi is diagonal within :data:`MODAL_TOL`.
    """
    lam, Phi = scipy.linalg.eigh(K, M)
    lam = np.clip(lam, 0.0, None)  # K is PSD: negatives are rounding
    P = Phi.T @ C @ Phi
    off = P - np.diag(np.diag(P))
    scale = float(np.max(np.abs(P)))
    modal = float(np.max(np.abs(off))) <= MODAL_TOL * scale if scale > 0 else True
    return lam, Phi, np.diag(P).copy(), modal


def from_physical(M, C, K) -> ModalModel:
    """The modal model of a physical M, C, K with modal damping.

    Parameters
    ----------
    M, C, K : array_like, (6, 6)
        As :func:`modes_of_physical`.

    Returns
    -------
    ModalModel
        omega = sqrt(lambda), zeta = d / (2 omega), Phi mass-normalised.

    Raises
    ------
    ValueError
        C is not modal (Phi^T C Phi not diagonal), or a zero-frequency mode is damped
        (no damping ratio describes it).
    """
    k, Phi, d, is_modal = modes_of_physical(M, C, K)
    if not is_modal:
        raise ValueError("C is not modal (Phi^T C Phi is not diagonal): the motion has no modal model")
    omega = np.sqrt(k)
    if np.any((omega == 0.0) & (d != 0.0)):
        raise ValueError("a zero-frequency mode is damped: no damping ratio describes it")
    zeta = np.divide(d, 2.0 * omega, out=np.zeros_like(d), where=omega > 0.0)
    return ModalModel(omega, zeta, Phi)


def augmented_mass(Phi, added_mass) -> np.ndarray:
    """Modal mass of the modes carrying a body: I + Phi^T M_r Phi (report eq 3.12).

    Parameters
    ----------
    Phi : array_like, (6, n)
        Mass-normalised mode shapes.
    added_mass : array_like, (6, 6)
        The body's spatial inertia about the coordinates' reference point in their axes
        (report eq 3.11: the robot's mass properties), kg, kg m and kg m^2.

    Returns
    -------
    ndarray, (n, n)
    """
    Phi = np.asarray(Phi, dtype=float)
    return np.eye(Phi.shape[1]) + Phi.T @ np.asarray(added_mass, dtype=float) @ Phi


def accelerations(model: ModalModel, eta, eta_dot, wrench, wrench_per_acceleration=None) -> np.ndarray:
    """Modal accelerations under a generalised force that may depend on x''.

    Solves (I - Phi^T J Phi) eta'' = Phi^T W0 - diag(d) eta' - diag(k) eta for a force
    W = W0 + J x'' (module docstring; J = -M_r gives report eq 3.12's augmented mass).

    Parameters
    ----------
    model : ModalModel
    eta, eta_dot : array_like, (n,)
        Modal coordinates and rates.
    wrench : array_like, (6,)
        W0, the force at x'' = 0, N and N m.
    wrench_per_acceleration : array_like (6, 6), optional
        J = dW/dx''; None for a force that does not depend on x''.

    Returns
    -------
    eta_ddot : ndarray, (n,)
    """
    Phi = model.Phi
    rhs = Phi.T @ np.asarray(wrench, dtype=float) - model.damping * eta_dot - model.stiffness * eta
    if wrench_per_acceleration is None:
        return rhs
    return np.linalg.solve(augmented_mass(Phi, -np.asarray(wrench_per_acceleration, dtype=float)), rhs)
