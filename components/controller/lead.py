"""Pre-shaping of the leg commands by an inverse of the legs' response (beyond the report;
docs/compensation.md derives it).

A leg follows its command c through filter 1 on the reference (2nd-order Butterworth at
omega_c), the PD, valve and actuator K_L / (tau s^2 + s + K_L) (report 2.4, eq 2.17; K_L the
velocity-loop gain of the valve's direction) and the hold of the 100 Hz command (on
average h/2 late), so its length lags the command by about 1/K_L + sqrt(2)/omega_c + h/2,
0.11 s extending and 0.14 s retracting at Kp 8500. The lead sends instead

    c = L + a1 Ldot + a2 LPF(Lddot)

with L, Ldot, Lddot the leg's length, rate and acceleration of the command pose (inverse
kinematics, report C.11-C.12, and its derivatives; the admittance model gives the pose's
rates and accelerations exactly, so nothing is differenced), a1 and a2 the first two
coefficients of the series of the inverse response,

    G(s)^-1 = (1 + sqrt(2) s / omega_c + s^2 / omega_c^2) (1 + s / K_L + tau s^2 / K_L) e^{s T}
    a1 = sqrt(2) / omega_c + 1 / K_L + T
    a2 = 1 / omega_c^2 + tau / K_L + sqrt(2) / (omega_c K_L) + T (sqrt(2) / omega_c + 1 / K_L) + T^2 / 2

(T = h/2 plus the model's extra delay; filter 1's terms generalise to the series of any
reference filters' inverse, their denominator over its constant; the PD has Kd = 0, as the
report runs it, and its 0.7 ms of sampling delay is left out, as the estimate leaves it out),
K_L the loop gain of the direction the leg moves in
(the valve's gain switches with the sign of its current, which for a leg following its
command is the sign of its rate), and LPF a first-order low-pass at ``cutoff_hz`` on the
acceleration term: the model's acceleration carries the measured wrench straight through
(its noise with it), and a2 s^2 would amplify it without bound. The correction per leg is
clipped to ``limit_m`` (by default the error at which the D/A saturates, so the correction
alone never asks a valve for more than its saturated current). A leg that follows a smooth
command moves at the speed K_L E whether led or not, so in steady following the lead moves
the error's timing, not its size.

The scheme is the phase lead of Qi, Gao, Zhao, Wang and Ren ("Low-order model based
divergence compensation for hardware-in-the-loop simulation of space discrete contact",
J. Intell. Robot. Syst., 2016: a second-order lead of the position command from a
third-order model of the motion simulator), here with the legs' own model (report 2.4) and
the command's exact rates instead of a differentiated command.

The compensations' estimate of the platform's response (:func:`.emulation.platform_response`)
then models the legs under the lead, :func:`transfer` giving the lead as a transfer function
of the pose in one direction's gain.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arrays import read_only

__all__ = ["LeadParams", "coefficients", "transfer", "filter_gain", "correction"]

DIRECTIONS = ("extend", "retract")


@dataclass(frozen=True)
class LeadParams:
    """The lead's model of the legs and its limits (SI units).

    Attributes
    ----------
    gain_extend_per_s, gain_retract_per_s : float
        The legs' velocity-loop gains K_L as the model has them (report 2.4: Kp, D/A, servo
        amplifier, valve gain, transducer scale; times the model's gain scale), 1/s.
    valve_tau_s : float
        The valve and actuator's time constant (report eq 2.17: 6.4 ms).
    reference_series : tuple of float
        (f1 [s], f2 [s^2]): the first two coefficients of the series of the reference filters'
        inverse (their denominator over its constant: for filter 1, a 2nd-order Butterworth at
        omega_c, sqrt(2) / omega_c and 1 / omega_c^2); (0, 0) without one.
    delay_s : float
        T: the command's hold (half the control period) plus the model's extra delay, s.
    period_s : float
        The control period h, s.
    cutoff_hz : float
        The acceleration term's first-order low-pass, Hz; 0: none.
    limit_m : float
        The largest correction of one leg, m.
    """

    gain_extend_per_s: float
    gain_retract_per_s: float
    valve_tau_s: float
    reference_series: tuple
    delay_s: float
    period_s: float
    cutoff_hz: float
    limit_m: float

    def __post_init__(self):
        bad = [n for n in ("gain_extend_per_s", "gain_retract_per_s", "valve_tau_s", "period_s", "limit_m")
               if not (math.isfinite(getattr(self, n)) and getattr(self, n) > 0)]
        if len(self.reference_series) != 2 or not all(math.isfinite(f) and f >= 0 for f in self.reference_series):
            bad.append("reference_series")
        if not (math.isfinite(self.cutoff_hz) and self.cutoff_hz >= 0):
            bad.append("cutoff_hz")
        if not math.isfinite(self.delay_s):
            bad.append("delay_s")
        if bad:
            raise ValueError("LeadParams: " + ", ".join(f"{n} = {getattr(self, n)!r}" for n in bad)
                             + " must be finite and positive (cutoff_hz >= 0)")

    def gain(self, direction: str) -> float:
        return self.gain_extend_per_s if direction == "extend" else self.gain_retract_per_s


def coefficients(p: LeadParams, gain_per_s: float) -> tuple[float, float]:
    """(a1 [s], a2 [s^2]) of the inverse response at loop gain ``gain_per_s`` (module doc)."""
    K, tau, T = float(gain_per_s), p.valve_tau_s, p.delay_s
    f1, f2 = p.reference_series
    a1 = f1 + 1.0 / K + T
    a2 = f2 + tau / K + f1 / K + T * (f1 + 1.0 / K) + 0.5 * T * T
    return a1, a2


def filter_gain(p: LeadParams) -> float:
    """alpha of the acceleration term's low-pass y_{n+1} = alpha y_n + (1 - alpha) u_{n+1}
    (exact for a first-order lag under an input that steps at the samples); 0: no filter."""
    return 0.0 if p.cutoff_hz == 0 else math.exp(-2.0 * math.pi * p.cutoff_hz * p.period_s)


def transfer(p: LeadParams, gain_per_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of the lead as a transfer function of the command at one loop gain,
    C(s) = 1 + a1 s + a2 s^2 w / (s + w) (w the low-pass's corner; without it 1 + a1 s + a2 s^2),
    highest power first: what :func:`.emulation.platform_response` multiplies the legs by."""
    a1, a2 = coefficients(p, gain_per_s)
    if p.cutoff_hz == 0:
        return np.array([a2, a1, 1.0]), np.array([1.0])
    # the discrete low-pass's corner, so the continuous model and the controller agree
    w = -math.log(filter_gain(p)) / p.period_s
    num = np.polyadd(np.polymul([a1, 1.0], [1.0, w]), [a2 * w, 0.0, 0.0])
    return num, np.array([1.0, w])


def correction(p: LeadParams, filtered, leg_rates, leg_accels, gains=None) -> tuple[np.ndarray, np.ndarray]:
    """(the correction of each leg's command [m] (6,), the low-pass's new state (6,)) from the
    command's leg rates [m/s] and accelerations [m/s^2] at the step's end and the low-pass's
    state ``filtered`` (the filtered accelerations of the step before); ``gains`` (extend,
    retract) in place of the lead's own (the identified ones, :mod:`.identify`)."""
    rates = np.asarray(leg_rates, dtype=float)
    alpha = filter_gain(p)
    acc = np.asarray(leg_accels, dtype=float)
    new = acc if alpha == 0 else alpha * np.asarray(filtered, dtype=float) + (1.0 - alpha) * acc
    coef = {d: coefficients(p, p.gain(d) if gains is None else gains[i]) for i, d in enumerate(DIRECTIONS)}
    a1 = np.where(rates >= 0.0, coef["extend"][0], coef["retract"][0])
    a2 = np.where(rates >= 0.0, coef["extend"][1], coef["retract"][1])
    delta = np.clip(a1 * rates + a2 * new, -p.limit_m, p.limit_m)
    return read_only(delta), read_only(new)
