"""Frequencies and damping ratios of a free vibration from a fitted sum of damped sinusoids
(the matrix pencil method: Hua and Sarkar, "Matrix pencil method for estimating parameters
of exponentially damped/undamped sinusoids in noise", IEEE Trans. ASSP 38(5), 1990).

A free vibration of n modes sampled every dt is

    y_k = c + sum_i A_i exp(-zeta_i w_i t_k) cos(w_i sqrt(1 - zeta_i^2) t_k + phi_i) + noise
        = sum_m b_m z_m^k,     z_m = exp(s_m dt),

with a complex-conjugate pair of poles s = -zeta w +- j w sqrt(1 - zeta^2) per mode and a
pole at s = 0 for the offset c. The samples' Hankel matrix Y (rows y_k .. y_{k+L}) has rank
M (the number of poles); with V1, V2 the first and the last L rows of its M leading right
singular vectors, the poles z_m are the eigenvalues of pinv(V1^T) V2^T (the SVD truncation
is the method's noise filter), and the amplitudes b_m the least-squares solution of the
Vandermonde system on every sample. Unlike a spectrum's peak (whose frequency moves in
steps of 1/window) or a Hilbert envelope's slope (which two beating modes make oscillate),
the fit resolves modes closer than 1/window and gives each its own decay.

The Hankel matrix is built at a stride of about ``samples_per_cycle`` samples per period of
the highest frequency of interest (a 100 Hz record's every sample in one Hankel matrix would
cost seconds to decompose and add nothing below a few hertz): the sequences y[p::q] of every
offset p share the poles z^q, so their Hankel matrices are stacked and every sample counts,
with no filter to distort the window's ends.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg
from threadpoolctl import threadpool_limits

__all__ = ["Component", "fit", "dominant_component"]

#: Singular values below this fraction of the largest are rounding, not poles.
RANK_TOL = 1e-9


@dataclass(frozen=True)
class Component:
    """One damped sinusoid of a fit, about the window's first sample."""

    frequency_hz: float     #: the undamped natural frequency w / 2 pi
    damping_ratio: float    #: zeta (negative: growing)
    amplitude: float        #: A at the window's start (a real cosine's amplitude)
    phase_rad: float

    @property
    def damped_frequency_hz(self) -> float:
        return self.frequency_hz * math.sqrt(max(0.0, 1.0 - self.damping_ratio ** 2))

    @property
    def growth_per_s(self) -> float:
        """-zeta w: the envelope's rate of change, 1/s."""
        return -self.damping_ratio * 2.0 * math.pi * self.frequency_hz


def _stride(t: np.ndarray, f_max_hz: float, samples_per_cycle: int) -> int:
    return max(1, int(1.0 / (samples_per_cycle * f_max_hz * float(t[1] - t[0]))))


def _hankel(y: np.ndarray, q: int, pencil: float) -> np.ndarray:
    """Rows (y_j, y_{j+q}, .., y_{j+Lq}) for every start j: the Hankel matrices of the q
    interleaved sequences y[p::q] stacked, each spanned by the same Vandermonde vectors of the
    poles z^q, so every sample counts and no filter touches the data."""
    n = len(y) // q
    L = int(pencil * n)
    rows = [linalg.hankel(y[p::q][:n][:n - L], y[p::q][:n][n - L - 1:]) for p in range(q)]
    return np.vstack(rows)


def fit(t, y, order: int, f_min_hz: float = 0.02, f_max_hz: float = 3.0, samples_per_cycle: int = 8,
        pencil: float = 0.4) -> list[Component]:
    """The damped sinusoids of ``y(t)`` with frequencies in [f_min_hz, f_max_hz], largest first.

    Parameters
    ----------
    t, y : array_like (N,)
        Uniformly sampled times [s] and values.
    order : int
        Poles of the model M (two per mode, one for an offset, some spare for noise); the
        components outside the band (the offset, the noise's poles) are left out.
    f_min_hz, f_max_hz : float
        The band of interest, Hz.
    samples_per_cycle : int
        Samples per period of ``f_max_hz`` after decimation.
    pencil : float
        The pencil parameter L as a fraction of the samples (Hua and Sarkar: between 1/3 and
        1/2 for the least noise sensitivity).

    Returns
    -------
    list of Component
        Amplitudes about the window's first sample, largest first.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or len(t) < 4 * order:
        raise ValueError(f"fit needs matching 1-D t and y of at least {4 * order} samples, got {t.shape}, {y.shape}")
    steps = np.diff(t)
    if not np.allclose(steps, steps[0], rtol=1e-6, atol=0.0):
        raise ValueError("fit needs uniformly sampled data")
    q = _stride(t, f_max_hz, samples_per_cycle)
    dt = float(t[1] - t[0]) * q
    Y = _hankel(y, q, pencil)                                # (rows, L + 1)
    if not order < Y.shape[1] - 1 < len(y) // q - order:
        raise ValueError(f"{len(y)} samples are too few for {order} poles")
    # a few hundred rows: BLAS threads only hand the work back and forth
    with threadpool_limits(1):
        _, sv, Vh = linalg.svd(Y, full_matrices=False)
        # no more poles than the data have (a noise-free signal of fewer: the rest is rounding)
        M = max(1, min(order, int(np.sum(sv > RANK_TOL * sv[0]))))
        V = Vh[:M].T                                         # (L + 1, M)
        z = linalg.eigvals(linalg.lstsq(V[:-1], V[1:])[0])
    s = np.log(z.astype(complex)) / dt
    keep = [m for m in range(len(s)) if s[m].imag > 0]
    # amplitudes on every original sample, from the window's start: the kept poles with their
    # conjugates and every real pole (an offset, a drift) in one least-squares solve
    poles = np.concatenate([s[keep], np.conj(s[keep]), s[np.abs(s.imag) <= 1e-12]])
    tau = t - t[0]
    V_t = np.exp(np.outer(tau, poles))
    b = linalg.lstsq(V_t, y.astype(complex))[0]
    out = []
    for i, m in enumerate(keep):
        w = abs(s[m])
        f = w / (2.0 * math.pi)
        if not f_min_hz <= f <= f_max_hz:
            continue
        out.append(Component(f, float(-s[m].real / w), float(2.0 * abs(b[i])), float(np.angle(b[i]))))
    return sorted(out, key=lambda c: -c.amplitude)


def dominant_component(components: list[Component], near_hz: float | None = None,
                       significant: float = 0.2) -> Component | None:
    """The component of largest amplitude; with ``near_hz``, of the components whose amplitude
    is at least ``significant`` of the largest, the one nearest that frequency (to follow one
    mode from one signal to another when two modes' amplitudes are alike)."""
    if not components:
        return None
    if near_hz is None:
        return components[0]
    big = [c for c in components if c.amplitude >= significant * components[0].amplitude]
    return min(big, key=lambda c: abs(c.frequency_hz - near_hz))
