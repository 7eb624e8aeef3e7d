"""Butterworth low-pass filters, discretized exactly with a zero-order hold.

The VES simulation adds three low-pass filters to the leg loops (report 2.4, text after
fig 2.15): filter 1 a 2nd-order Butterworth at 30 rad/s, filters 2 and 3 3rd-order
Butterworths at 30 rad/s.  The sensor model uses a 2-pole Butterworth at 20 Hz (report
2.2).  This module designs the analog prototype with ``scipy.signal.butter(...,
analog=True)`` and discretizes it with ``scipy.signal.cont2discrete(..., method="zoh")``,
each computed here operation for operation as scipy computes it (the same bits; a test
compares them), so that designing a filter does not import scipy.signal (about a second):
for an input held constant over each sample period the discrete filter reproduces the
analog filter's state exactly at the sample instants (step invariance).

One design serves many channels: the state has shape ``(n_states, n_channels)`` and the
input and output shape ``(n_channels,)`` (or any shape ``S``, with the state ``(n, *S)``).

Sample convention of :func:`filter_step` (``x_j`` the state at ``t_j``, ``u_j`` the input
held over ``[t_j, t_j + dt)``)::

    y_j     = C x_j + D u_j          # output at t_j
    x_{j+1} = A x_j + B u_j          # state at t_j + dt

A Butterworth low-pass is strictly proper, so its ZOH equivalent has ``D = 0``: ``y_j``
does not depend on ``u_j``; it is the analog output at ``t_j`` driven by the held inputs
``u_0 .. u_{j-1}``.  A sample entering at ``t_j`` shows in the output from ``t_{j+1}``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np



def _signal():
    """scipy.signal, imported only for what the functions here do not compute themselves:
    importing it costs about a second."""
    from scipy import signal
    return signal


def zoh(A: np.ndarray, B: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The zero-order-hold discretisation of ``x' = A x + B u`` over ``dt_s``: the
    computation of ``scipy.signal.cont2discrete(..., method="zoh")``, operation for
    operation (the same bits), through ``scipy.linalg.expm`` alone."""
    from scipy import linalg
    em = np.vstack((np.hstack((A, B)), np.hstack((np.zeros((B.shape[1], A.shape[0])),
                                                  np.zeros((B.shape[1], B.shape[1]))))))
    ms = linalg.expm(dt_s * em)[:A.shape[0], :]
    return ms[:, 0:A.shape[1]], ms[:, A.shape[1]:]
__all__ = [
    "FilterDesign",
    "DiscreteFilter",
    "analog_ba",
    "discretize",
    "analog_cascade_ss",
    "discretize_cascade",
    "rest_state",
    "filter_step",
]


@dataclass(frozen=True)
class FilterDesign:
    """Analog Butterworth low-pass design.

    Parameters
    ----------
    order : int
        Filter order (number of poles), >= 1.
    cutoff_rad_s : float
        -3 dB cut-off frequency [rad/s], > 0.
    """

    order: int
    cutoff_rad_s: float

    def __post_init__(self) -> None:
        if int(self.order) != self.order or self.order < 1:
            raise ValueError(f"filter order must be a positive integer, got {self.order!r}")
        if not (np.isfinite(self.cutoff_rad_s) and self.cutoff_rad_s > 0.0):
            raise ValueError(f"cut-off must be a positive finite rad/s, got {self.cutoff_rad_s!r}")


@dataclass(frozen=True, eq=False)
class DiscreteFilter:
    """ZOH-discretized single-input single-output filter, made by :func:`discretize`.

    Attributes
    ----------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)
    C : ndarray, shape (1, n)
    D : ndarray, shape (1, 1)
        Discrete state-space matrices (read-only).  ``D`` is zero for a Butterworth.
    dt : float
        Sample period [s].
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float

    @property
    def n_states(self) -> int:
        return self.A.shape[0]


def analog_ba(design: FilterDesign) -> tuple[np.ndarray, np.ndarray]:
    """Analog transfer function ``b(s)/a(s)`` of ``design``: ``scipy.signal.butter(order,
    cutoff, btype="low", analog=True, output="ba")``, its steps (buttap, lp2lp_zpk,
    zpk2tf) in its order."""
    n, wo = int(design.order), float(design.cutoff_rad_s)
    m = np.arange(-n + 1, n, 2, dtype=np.float64)
    p = wo * -np.exp(1j * np.pi * m / (2 * n))           # the prototype's poles, scaled
    b = np.multiply(np.atleast_1d(np.asarray(1.0 * wo ** n, dtype=np.float64)), np.asarray(1.0))
    a = np.ones((1,), dtype=p.dtype)                      # poly(p): one convolution per pole
    one = np.ones_like(p[0])
    for zero in p:
        a = np.convolve(a, np.stack((one, -zero)), mode="full")
    if np.all(np.sort(np.imag(p)) == np.sort(np.imag(np.conj(p)))):   # conjugate pairs: real
        a = np.array(np.real(a), copy=True)
    return b, a


def _tf2ss(num, den):
    """``scipy.signal.tf2ss(num, den)`` (controllable canonical form) for a proper 1-D
    transfer function whose leading coefficients are not (near) zero, as scipy computes it;
    anything else goes to scipy.signal itself."""
    num, den = np.atleast_1d(np.asarray(num)), np.atleast_1d(np.asarray(den))
    if num.ndim != 1 or den.ndim != 1 or len(num) > len(den) or den[0] == 0 or not abs(num[0]) > 1e-14:
        return _signal().tf2ss(num, den)
    num, den = num[None, :] / den[0], den / den[0]
    num = np.asarray([num[0, :]], num.dtype)
    k = len(den)
    num = np.hstack((np.zeros((num.shape[0], k - num.shape[1]), dtype=num.dtype), num))
    d = np.atleast_2d(num[:, 0])
    if k == 1:
        return np.zeros((1, 1)), np.zeros((1, d.shape[1])), np.zeros((d.shape[0], 1)), d.reshape(num.shape)
    a = np.r_[-np.array([den[1:]]), np.eye(k - 2, k - 1)]
    b = np.eye(k - 1, 1)
    c = num[:, 1:] - np.outer(num[:, 0], den[1:])
    return a, b, c, d.reshape((c.shape[0], b.shape[1]))


def discretize(design: FilterDesign, dt: float) -> DiscreteFilter:
    """Discretize ``design`` with a zero-order hold at sample period ``dt`` [s].

    Returns
    -------
    DiscreteFilter
        Exact at the sample instants for inputs held over each period.
    """
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"sample period must be positive and finite, got {dt!r}")
    # Controllable canonical form; well conditioned for the low orders (<= 4) and
    # rad/s-scale cut-offs used here.
    return _zoh(_tf2ss(*analog_ba(design)), dt)


def discretize_transfer_function(num, den, dt: float) -> DiscreteFilter:
    """Discretize the analog transfer function num(s)/den(s) (polynomial coefficients,
    highest power first) with a zero-order hold at ``dt`` [s]."""
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"sample period must be positive and finite, got {dt!r}")
    return _zoh(_tf2ss(np.asarray(num, float), np.asarray(den, float)), dt)


def analog_cascade_ss(designs) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Analog state space (A, B, C, D) of the designs connected in series, first to last."""
    designs = tuple(designs)
    if not designs:
        raise ValueError("empty cascade")
    A, B, C, D = (np.atleast_2d(m).astype(float) for m in _tf2ss(*analog_ba(designs[0])))
    for des in designs[1:]:
        A2, B2, C2, D2 = (np.atleast_2d(m).astype(float) for m in _tf2ss(*analog_ba(des)))
        n1, n2 = A.shape[0], A2.shape[0]
        A = np.block([[A, np.zeros((n1, n2))], [B2 @ C, A2]])
        B = np.vstack([B, B2 @ D])
        C = np.hstack([D2 @ C, C2])
        D = D2 @ D
    return A, B, C, D


def discretize_cascade(designs, dt: float) -> DiscreteFilter:
    """ZOH discretization of several designs in series, as one filter.

    Discretizing the series connection (rather than chaining the discretized stages)
    keeps the result exact for held inputs: a chain of ZOH stages would treat each
    intermediate signal as held too.
    """
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"sample period must be positive and finite, got {dt!r}")
    return _discretized_cascade(tuple(designs), float(dt))


@functools.lru_cache(maxsize=128)
def _discretized_cascade(designs: tuple, dt: float) -> DiscreteFilter:
    """:func:`discretize_cascade`, remembered: every leg, actuator and controller instance a
    scenario builds discretises the same few cascades of the legs' filters (report 2.4) at
    the same periods, a matrix exponential each time; the filter is immutable (frozen, its
    matrices read-only), so one instance can serve them all."""
    return _zoh(analog_cascade_ss(designs), dt)


def _zoh(ss, dt: float) -> DiscreteFilter:
    A, B, Cd, Dd = ss
    Ad, Bd = zoh(np.asarray(A), np.asarray(B), float(dt))
    mats = []
    for m in (Ad, Bd, Cd, Dd):
        m = np.array(np.real_if_close(m), dtype=float)
        m.setflags(write=False)
        mats.append(m)
    return DiscreteFilter(*mats, dt=float(dt))


def rest_state(filt: DiscreteFilter, u0) -> np.ndarray:
    """Steady state for the constant input ``u0``.

    Parameters
    ----------
    filt : DiscreteFilter
    u0 : array_like, shape S (typically (n_channels,))
        Constant input.

    Returns
    -------
    ndarray, shape (n_states, *S)
        State ``x`` with ``x = A x + B u0``; the output is then ``u0`` (unit DC gain of
        a Butterworth low-pass, kept exactly by the ZOH).
    """
    u0 = np.asarray(u0, dtype=float)
    n = filt.n_states
    # x = (I - A)^-1 B u0 for every channel at once.
    g = np.linalg.solve(np.eye(n) - filt.A, filt.B[:, 0])
    return g.reshape((n,) + (1,) * u0.ndim) * u0


def filter_step(filt: DiscreteFilter, state: np.ndarray, u) -> tuple[np.ndarray, np.ndarray]:
    """Advance the filter by one sample.

    Parameters
    ----------
    filt : DiscreteFilter
    state : ndarray, shape (n_states, *S)
        State ``x_j`` at the start of the sample.
    u : array_like, shape S
        Input ``u_j``, held over the sample.

    Returns
    -------
    new_state : ndarray, shape (n_states, *S)
        ``x_{j+1} = A x_j + B u_j``.
    y : ndarray, shape S
        ``y_j = C x_j + D u_j``, the output at the start of the sample.  With ``D = 0``
        (every Butterworth here) ``y_j`` does not depend on ``u_j``.
    """
    u = np.asarray(u, dtype=float)
    n = filt.n_states
    x2 = state.reshape(n, -1)
    uf = u.reshape(-1)
    y = (filt.C @ x2)[0] + filt.D[0, 0] * uf
    new = filt.A @ x2 + filt.B * uf
    return new.reshape(state.shape), y.reshape(u.shape)
