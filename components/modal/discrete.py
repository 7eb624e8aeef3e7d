"""Exact zero-order-hold discretisation and the sampled response (report appendix D).

With the input held over each period h (report D.4, the software samples the wrench and
holds it until the next sample),

    s_{n+1} = phi s_n + Gamma u_n,     [[phi, Gamma], [0, I]] = expm([[A, B], [0, 0]] h),

one block exponential (scipy.linalg.expm) that is valid for any A: under-, critically and
over-damped modes, zero-frequency modes (where the report's D.4 needs A^-1, which does
not exist) and coupled damping. The report's closed forms (D.7) divide by
sqrt(1 - zeta^2) and hold for 0 <= zeta < 1 only, and its printed D.8 inverse has a typo
(-1/omega for -1/omega^2); neither is used.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

__all__ = ["zoh", "held_response"]


def zoh(A, B, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (report D.4), one block exponential.

    Parameters
    ----------
    A : array_like, (N, N)
        Continuous state matrix, 1/s.
    B : array_like, (N, m)
        Input matrix.
    h : float
        Hold period, s.

    Returns
    -------
    phi : ndarray, (N, N)
        e^{A h}.
    Gamma : ndarray, (N, m)
        int_0^h e^{A tau} d tau B.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    N, m = B.shape
    big = np.zeros((N + m, N + m))
    big[:N, :N] = A * h
    big[:N, N:] = B * h
    E = scipy.linalg.expm(big)
    return E[:N, :N], E[:N, N:]


def held_response(phi, Gamma, s0, u) -> np.ndarray:
    """States at the sample points under held inputs (report D.5): the free response for
    u = 0, the forced response otherwise.

    Parameters
    ----------
    phi : array_like, (N, N)
    Gamma : array_like, (N, m)
        From :func:`zoh`.
    s0 : array_like, (N,)
        State at t_0.
    u : array_like, (k, m)
        Input held over [t_j, t_{j+1}), j = 0..k-1.

    Returns
    -------
    ndarray, (k + 1, N)
        s_0 .. s_k.
    """
    phi = np.asarray(phi, dtype=float)
    Gamma = np.asarray(Gamma, dtype=float)
    u = np.asarray(u, dtype=float)
    out = np.empty((u.shape[0] + 1, phi.shape[0]))
    out[0] = s0
    for j in range(u.shape[0]):
        out[j + 1] = phi @ out[j] + Gamma @ u[j]
    return out
