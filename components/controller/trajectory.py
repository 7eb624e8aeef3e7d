"""Trajectory generation for trajectory control (report C.8-C.10, fig 2.13).

Per coordinate i of the six pose coordinates (x, y, z, alpha, beta, gamma) a linear
ramp and a sinusoid superpose on the initial pose:

    pose_i(t) = initial_i + ramp_i(t) + A_i sin(2 pi f_i t)          (report C.9, C.10)

The report runs either a ramp (C.9) or a sine (C.10); the sum contains both and
reduces to either when the other's amplitude is zero.

Ramp (report C.8-C.9). All coordinates share one start time t0 and one duration
t_final; the ramp takes N = t_final / h steps (report: N = 100 t_final at 100 Hz).
At step k after t0 the ramp is d_i * k / N for 0 <= k <= N, zero before t0 and
d_i after t0 + t_final; d_i is the displacement relative to the initial pose.

Departure from report C.9: the report accumulates ``i_new = i_old + Delta_i``.
Each addition rounds, so after N steps the ramp ends near, not at, the commanded
final coordinate (z from 1.0 m by 0.305 m over N = 300 steps accumulates to
1.3049999999999997 m, not 1.305; alpha by 30 deg over N = 1000 steps ends
7.9e-15 rad high), and the error grows with N. We evaluate d_i * k / N from the integer step index k instead,
so every sample is one rounding from the exact schedule and the final value is d_i
exactly.

Rates and accelerations are the analytic derivatives. The ramp's velocity is
piecewise constant, d_i / t_final; it is taken right-continuous at the corners
(the velocity of the segment that starts at the sample: d_i / t_final at k = 0,
zero at k = N), and its acceleration is zero (the corners' impulses are not
represented). The twist is (v, omega) in {I}; omega is the angular-velocity vector
from the angle rates through :mod:`..frames`, not the Euler-angle rates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import frames

__all__ = ["TrajectoryParams", "TrajectorySample", "ramp_steps", "evaluate"]

# Durations and start times must be whole numbers of periods to this relative
# tolerance (0.3 s / 0.01 s evaluates to 29.999999999999996 in binary).
_WHOLE_STEPS_RTOL = 1e-9


def _vec6(name: str, value) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (6,):
        raise ValueError(f"{name} must have 6 entries (x, y, z, alpha, beta, gamma), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class TrajectoryParams:
    """Ramp plus sine about an initial pose (report C.8-C.10).

    Units per coordinate: m for x, y, z; rad for alpha, beta, gamma.

    Attributes
    ----------
    ramp_displacement : ndarray, (6,)
        d_i = i_final - i_initial of report C.8, m / rad, relative to the initial pose.
    ramp_start_s : float
        t0, s; a whole number of control periods.
    ramp_duration_s : float
        t_final of report C.8, s, > 0; a whole number of control periods.
    sine_amplitude : ndarray, (6,)
        A_i of report C.10, m / rad.
    sine_frequency_hz : ndarray, (6,)
        f_i of report C.10, Hz.
    """

    # report C.8: i_final - i_initial; zero (no ramp) unless a scenario sets it.
    ramp_displacement: np.ndarray = field(default_factory=lambda: np.zeros(6))
    # assumption: the report starts the ramp when the user launches it; 0 = at t = 0.
    ramp_start_s: float = 0.0
    # report C.8 t_final; assumption: 1 s placeholder, irrelevant while d = 0.
    ramp_duration_s: float = 1.0
    # report C.10 A_i; zero (no sine) unless a scenario sets it.
    sine_amplitude: np.ndarray = field(default_factory=lambda: np.zeros(6))
    # report C.10 f_i; report 4.2.1 runs 0.5 Hz.
    sine_frequency_hz: np.ndarray = field(default_factory=lambda: np.zeros(6))

    def __post_init__(self):
        for name in ("ramp_displacement", "sine_amplitude", "sine_frequency_hz"):
            object.__setattr__(self, name, _vec6(name, getattr(self, name)))
        if not (math.isfinite(self.ramp_start_s) and self.ramp_start_s >= 0.0):
            raise ValueError(f"ramp_start_s must be finite and >= 0, got {self.ramp_start_s!r}")
        if not (math.isfinite(self.ramp_duration_s) and self.ramp_duration_s > 0.0):
            raise ValueError(
                f"ramp_duration_s must be finite and > 0, got {self.ramp_duration_s!r}"
            )
        if np.any(self.sine_frequency_hz < 0.0):
            raise ValueError(
                f"sine_frequency_hz must be >= 0, got {self.sine_frequency_hz.tolist()}"
            )


@dataclass(frozen=True)
class TrajectorySample:
    """The trajectory at one step.

    Attributes
    ----------
    time_s : float
        t = n h, s.
    pose : ndarray, (6,)
        m, rad.
    pose_rates : ndarray, (6,)
        d pose / dt, m/s, rad/s (angle rates, not omega).
    pose_accels : ndarray, (6,)
        d^2 pose / dt^2, m/s^2, rad/s^2.
    twist : ndarray, (6,)
        (v, omega) in {I}, m/s, rad/s.
    twist_dot : ndarray, (6,)
        (a, omega_dot) in {I}, m/s^2, rad/s^2.
    """

    time_s: float
    pose: np.ndarray
    pose_rates: np.ndarray
    pose_accels: np.ndarray
    twist: np.ndarray
    twist_dot: np.ndarray


def _whole_steps(name: str, seconds: float, period_s: float) -> int:
    x = seconds / period_s
    k = round(x)
    if abs(x - k) > _WHOLE_STEPS_RTOL * max(1.0, abs(x)):
        raise ValueError(
            f"{name} = {seconds!r} s is not a whole number of control periods "
            f"({period_s!r} s); it is {x!r} periods"
        )
    return int(k)


def ramp_steps(params: TrajectoryParams, period_s: float) -> tuple[int, int]:
    """Start step and step count of the ramp (report C.8: N = 100 t_final at 100 Hz).

    Parameters
    ----------
    params : TrajectoryParams
    period_s : float
        Control period h, s.

    Returns
    -------
    n0 : int
        Step index of t0.
    N : int
        Number of steps of the ramp, >= 1.

    Raises
    ------
    ValueError
        If t0 or t_final is not a whole number of periods, or t_final < h. Without a
        ramp (zero displacement) they mean nothing and are not checked: (0, 1).
    """
    if not (math.isfinite(period_s) and period_s > 0.0):
        raise ValueError(f"period_s must be finite and > 0, got {period_s!r}")
    if not any(params.ramp_displacement.tolist()):   # on floats: asked every step
        return 0, 1
    n0 = _whole_steps("ramp_start_s", params.ramp_start_s, period_s)
    n_ramp = _whole_steps("ramp_duration_s", params.ramp_duration_s, period_s)
    if n_ramp < 1:
        raise ValueError(
            f"ramp_duration_s = {params.ramp_duration_s!r} s is shorter than one period"
        )
    return n0, n_ramp


def evaluate(params: TrajectoryParams, initial_pose, n: int, period_s: float) -> TrajectorySample:
    """The trajectory at step n, t = n h.

    Parameters
    ----------
    params : TrajectoryParams
    initial_pose : array_like, (6,)
        Pose the ramp and sine superpose on, m and rad.
    n : int
        Step index (>= 0); time is n * period_s, never an accumulated sum.
    period_s : float
        Control period h, s (report 2.3: 0.01 s).

    Returns
    -------
    TrajectorySample
    """
    if int(n) != n or n < 0:
        raise ValueError(f"step index must be a non-negative integer, got {n!r}")
    n = int(n)
    n0, n_ramp = ramp_steps(params, period_s)
    t = n * period_s
    # per coordinate on plain floats: six coordinates' arithmetic costs less in Python than
    # the numpy calls on (6,) arrays it replaces (every control step); each value is the
    # same product or sum, in the same order, as the array expression in its comment
    initial = np.asarray(initial_pose, dtype=float).reshape(6).tolist()
    d = params.ramp_displacement.tolist()
    k = n - n0
    if k <= 0:
        ramp = [0.0] * 6
    elif k >= n_ramp:
        ramp = d  # exactly d: the report's final coordinate
    else:
        f = k / n_ramp
        ramp = [di * f for di in d]                                     # d * (k / N)
    if 0 <= k < n_ramp:
        ramp_rate = [di / params.ramp_duration_s for di in d]           # d / t_final
    else:
        ramp_rate = [0.0] * 6

    pose, rates, accels = [], [], []
    for p0, r, rr, a, fi in zip(initial, ramp, ramp_rate, params.sine_amplitude.tolist(),
                                params.sine_frequency_hz.tolist()):
        w = 2.0 * math.pi * fi
        s, c = math.sin(w * t), math.cos(w * t)
        pose.append(p0 + r + a * s)                                     # initial + ramp + A sin
        rates.append(rr + a * w * c)                                    # ramp rate + A w cos
        accels.append(-a * w * w * s + 0.0)  # + 0.0 turns -0.0 into 0.0 in the outputs
    twist = frames.twist_list(pose, rates)
    twist_dot = frames.twist_dot_list(pose, rates, accels)
    # the sample's own arrays, frozen as it is
    pose, rates, accels, twist, twist_dot = (_frozen(v) for v in (pose, rates, accels, twist, twist_dot))
    return TrajectorySample(
        time_s=t,
        pose=pose,
        pose_rates=rates,
        pose_accels=accels,
        twist=twist,
        twist_dot=twist_dot,
    )


def _frozen(values: list) -> np.ndarray:
    a = np.array(values)
    a.setflags(write=False)
    return a
