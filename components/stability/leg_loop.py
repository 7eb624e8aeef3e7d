"""One VES leg loop as a linear periodic system at the servo tick (report 2.4, fig 2.15).

The small-signal model of :func:`..actuators.servo.servo_step` for one leg, with
quantization off (transducer, D/A, command: the linearisation's choice) and the valve gain
of one direction (``"extend"``: 1.18 in/s/mA, ``"retract"``: 0.77; report eq 2.17 text):
with those the core is linear, and this model reproduces it tick by tick to rounding
(tests). End stops and D/A saturation are left out (small signals).

Per tick n (the servo's module doc has the equations; here in metres, the transducer scale
multiplies in and divides out)::

    Y_r  = C_r r_n  (reference filter output at t_n; the command c itself without one)
    PD at phase p = n mod samples_per_update (tick 0 of a run has phase 0):
        p <  m - 1 : S += L_n                                   (m = samples_averaged)
        p == m - 1 : X = (S + L_n) / m;  w = g (Kp (Y_r - X) - Kd (X - H_lag));  S = 0;
                     H = (X, H_1, .., H_{lag-1})
        p >  m - 1 : sample ignored
    (L, v)_{n+1} = Ad (L, v)_n + Bd w        (valve and actuator K / (s (tau s + 1)), ZOH)
    a = (w - v_{n+1}) / tau
    r_{n+1} = A_r r_n + B_r c,  f_v' = A_v f_v + B_v v_{n+1},  f_a' = A_a f_a + B_a a
    published at t_{n+1}: L_{n+1}, Pv = C_v f_v (at t_n) or v_{n+1}, Pa = C_a f_a (at t_n) or a

with ``g = K i / U`` per count of PD output and metre of error (the loop gain per unit Kp,
:func:`..actuators.servo.loop_gain_per_s`: w = K_L (Y_r - X) at Kd = 0). The state holds
the published velocity and acceleration (Pv, Pa) because with a filter at their location
they are the filter's output before this tick's input (:mod:`..filters`' convention).

The matrices come from the servo's own parameter object: the actuator discretisation
(:func:`..actuators.servo.actuator_discretization` at the servo's period) and the filter
cascades at their locations (:func:`..filters.discretize_cascade`, as the servo builds
them).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import filters as flt
from ..actuators import servo as sv

__all__ = ["DIRECTIONS", "SWITCHING", "ANALYSES", "LegLoop", "leg_loop", "loop_gain_per_s"]

#: The two valve gains of the hardware (report eq 2.17 text), each a linear model of a
#: valve held on one side (a leg moving one way for long).
DIRECTIONS = ("extend", "retract")
#: The valve switching its gain with the sign of its current, as it does in a small
#: oscillation about rest: a current i sin(wt) through K+ while positive and K- while
#: negative has the fundamental (K+ + K-)/2 i sin(wt) (its describing function, exact and
#: independent of the amplitude for a gain that switches at zero), so the linear model of
#: the oscillation carries the mean of the two gains (docs/stability.md).
SWITCHING = "switching"
#: Every valve gain the model is built for: the verdict's (switching) and the two held ones.
ANALYSES = (SWITCHING, *DIRECTIONS)


def loop_gain_per_s(params: sv.ServoParams, analysis: str) -> float:
    """The velocity-loop gain K_L of ``analysis`` (one of :data:`ANALYSES`), 1/s."""
    if analysis == SWITCHING:
        return 0.5 * sum(sv.loop_gain_per_s(params, d) for d in DIRECTIONS)
    if analysis not in DIRECTIONS:
        raise ValueError(f"the valve gain analysed must be one of {ANALYSES}, got {analysis!r}")
    return sv.loop_gain_per_s(params, analysis)


@dataclass(frozen=True, eq=False)
class LegLoop:
    """One leg loop as x_{n+1} = A[p] x_n + B[p] c over a PD period (p = n mod period).

    Attributes
    ----------
    names : tuple of str
        The state's entries: ``L``, ``v`` [m, m/s], ``w`` (valve speed K i held, m/s),
        ``S`` (the PD's sample sum, m), ``H1..`` (the PD's X history with Kd), ``r1..``,
        ``fv1..``, ``fa1..`` (the filters at the reference, velocity and acceleration
        locations), ``Pv``, ``Pa`` (the published velocity and acceleration).
    A : ndarray, (period, n, n)
    B : ndarray, (period, n)
        The command c [m of leg length] held over the tick.
    out : dict
        Rows (n,) of the published outputs at t_n: ``"length"``, ``"velocity"``,
        ``"acceleration"`` (what forward kinematics turns into the platform's pose, twist
        and twist derivative).
    direction : str
    gain_per_s : float
        The velocity-loop gain K_L at this Kp and direction, 1/s.
    period_s : float
        The servo tick, s.
    """

    names: tuple
    A: np.ndarray
    B: np.ndarray
    out: dict
    direction: str
    gain_per_s: float
    period_s: float

    @property
    def n(self) -> int:
        return len(self.names)

    @property
    def period(self) -> int:
        """Ticks of one PD cycle (samples_per_update)."""
        return self.A.shape[0]

    def index(self, name: str) -> int:
        return self.names.index(name)

    def rest_state(self, command: float) -> np.ndarray:
        """The state at rest holding ``command`` (the fixed point over a PD cycle, at
        phase 0): what :func:`..actuators.servo.rest_state` gives, in deviations."""
        Phi, Psi = np.eye(self.n), np.zeros(self.n)
        for p in range(self.period):
            Phi, Psi = self.A[p] @ Phi, self.A[p] @ Psi + self.B[p]
        return np.linalg.solve(np.eye(self.n) - Phi, Psi) * float(command)

    def simulate(self, x0: np.ndarray, commands) -> dict:
        """Outputs at t_1 .. t_N for the commands held over ticks 0 .. N-1 from x0 at t_0
        (phase 0), each (N,)."""
        x = np.asarray(x0, dtype=float).copy()
        rows = {k: [] for k in self.out}
        for k, c in enumerate(np.asarray(commands, dtype=float)):
            p = k % self.period
            x = self.A[p] @ x + self.B[p] * c
            for key, row in self.out.items():
                rows[key].append(float(row @ x))
        return {k: np.array(v) for k, v in rows.items()}


class _Builder:
    """Rows of linear expressions over (state, input): the tick written as assignments."""

    def __init__(self, names):
        self.names = list(names)
        self.n = len(self.names)

    def var(self, name: str) -> np.ndarray:
        row = np.zeros(self.n + 1)
        row[self.names.index(name)] = 1.0
        return row

    def block(self, prefix: str, k: int) -> list:
        return [self.var(f"{prefix}{i + 1}") for i in range(k)]

    def input(self) -> np.ndarray:
        row = np.zeros(self.n + 1)
        row[-1] = 1.0
        return row

    @staticmethod
    def times(M: np.ndarray, rows: list) -> list:
        """M @ (rows as a column of expressions)."""
        R = np.array(rows)
        return list(np.asarray(M, dtype=float) @ R)


def _cascade(params: sv.ServoParams, location: str):
    designs = [flt.FilterDesign(f.order, f.cutoff_rad_s) for f in params.filters if f.location == location]
    return flt.discretize_cascade(designs, params.sample_period_s) if designs else None


def leg_loop(params: sv.ServoParams, direction: str) -> LegLoop:
    """The linear model of one leg loop of ``params`` with the valve gain of ``direction``
    (held on one side, or :data:`SWITCHING`: their mean).

    Parameters
    ----------
    params : ServoParams
        The actuators' own parameters (the adapter builds them from the scenario).
    direction : {"switching", "extend", "retract"}

    Returns
    -------
    LegLoop
    """
    loop_gain_per_s(params, direction)          # refuses an unknown analysis
    ref, vel, acc = (_cascade(params, loc) for loc in ("reference", "velocity", "acceleration"))
    lag = params.derivative_lag if params.kd != 0.0 else 0
    names = (["L", "v", "w", "S"] + [f"H{i + 1}" for i in range(lag)]
             + [f"r{i + 1}" for i in range(ref.n_states if ref else 0)]
             + [f"fv{i + 1}" for i in range(vel.n_states if vel else 0)]
             + [f"fa{i + 1}" for i in range(acc.n_states if acc else 0)] + ["Pv", "Pa"])
    b = _Builder(names)
    n = b.n
    Ad, Bd = sv.actuator_discretization(params.valve_tau_s, params.sample_period_s)
    # valve speed per unit Kp per metre of error: the loop gain at Kp = 1 (kp > 0 or 0)
    g = loop_gain_per_s(dataclasses.replace(params, kp=1.0), direction)
    m, spu = params.samples_averaged, params.samples_per_update
    L, v, w, S, c = b.var("L"), b.var("v"), b.var("w"), b.var("S"), b.input()
    H = b.block("H", lag)
    r = b.block("r", ref.n_states) if ref else []
    fv = b.block("fv", vel.n_states) if vel else []
    fa = b.block("fa", acc.n_states) if acc else []
    Y_r = (ref.C[0] @ np.array(r)) if ref else c
    As, Bs = np.zeros((spu, n, n)), np.zeros((spu, n))
    for p in range(spu):
        new = {}
        if p < m - 1:
            new["S"], w_new, H_new = S + L, w, H
        elif p == m - 1:
            X = (S + L) / m
            w_new = g * (params.kp * (Y_r - X) - (params.kd * (X - H[-1]) if lag else 0.0))
            new["S"], H_new = 0.0 * S, ([X] + H[:-1]) if lag else []
        else:
            new["S"], w_new, H_new = S, w, H
        new["w"] = w_new
        for i, h in enumerate(H_new):
            new[f"H{i + 1}"] = h
        new["L"] = Ad[0, 0] * L + Ad[0, 1] * v + Bd[0] * w_new
        new["v"] = Ad[1, 0] * L + Ad[1, 1] * v + Bd[1] * w_new
        a = (w_new - new["v"]) / params.valve_tau_s
        for prefix, filt, state, u in (("r", ref, r, c), ("fv", vel, fv, new["v"]), ("fa", acc, fa, a)):
            if filt is None:
                continue
            rows = b.times(filt.A, state)
            for i, row in enumerate(rows):
                new[f"{prefix}{i + 1}"] = row + filt.B[i, 0] * u
        new["Pv"] = (vel.C[0] @ np.array(fv)) if vel else new["v"]
        new["Pa"] = (acc.C[0] @ np.array(fa)) if acc else a
        for i, name in enumerate(names):
            As[p, i] = new[name][:n]
            Bs[p, i] = new[name][n]
    out = {"length": b.var("L")[:n], "velocity": b.var("Pv")[:n], "acceleration": b.var("Pa")[:n]}
    for a_ in (As, Bs, *out.values()):
        a_.setflags(write=False)
    return LegLoop(tuple(names), As, Bs, out, direction, loop_gain_per_s(params, direction),
                   params.sample_period_s)


def bandwidth_hz(loop: LegLoop, f_lo: float = 0.05, f_hi: float = 100.0) -> float:
    """The -3 dB frequency of the leg's length following its command, Hz.

    The loop is periodic over the PD's cycle (``period`` ticks), so it is lifted to one
    linear time-invariant system at that cycle, x_{k+1} = M x_k + N c with the command
    held over the cycle, and its frequency response is L(e^{jwT}) / c = e_L (e^{jwT} I - M)^-1 N
    at T = period x tick; the bandwidth is the lowest frequency where its magnitude falls
    to 1/sqrt(2) of the static one (found by bisection after a scan from ``f_lo``)."""
    M, N = np.eye(loop.n), np.zeros(loop.n)
    for p in range(loop.period):
        M, N = loop.A[p] @ M, loop.A[p] @ N + loop.B[p]
    e = loop.out["length"]
    T = loop.period * loop.period_s
    eye = np.eye(loop.n)

    def gain(f: float) -> float:
        z = np.exp(2j * np.pi * f * T)
        return float(abs(e @ np.linalg.solve(z * eye - M, N)))

    target = gain(0.0) / np.sqrt(2.0)
    grid = np.geomspace(f_lo, f_hi, 200)
    below = next((f for f in grid if gain(f) < target), None)
    if below is None:
        raise ValueError(f"the leg loop's gain stays above -3 dB up to {f_hi} Hz")
    lo, hi = f_lo if below == grid[0] else grid[list(grid).index(below) - 1], below
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gain(mid) > target else (lo, mid)
    return 0.5 * (lo + hi)
