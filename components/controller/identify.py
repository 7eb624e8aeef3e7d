"""Online identification of the legs' lag for the lead (beyond the report; docs/compensation.md
section 6 derives it and its bound).

The lead (:mod:`.lead`) inverts a fixed model of the legs. How far that model may be wrong is
bounded: the as-built lag adds to the emulated mode a damping several times the arm's own, and
a lead whose lag is off by a fraction delta of it leaves -delta times that, which at the
robustness grid's corner (the model 20 % slow and 10 ms late) is more than the arm's damping.
So the controller measures the lag instead, as real-time hybrid simulation does for its
servo-hydraulic actuators (the adaptive compensation of Chen and Ricles, J. Struct. Eng. 2010,
and the adaptive time-series compensator of Chae, Kazemibidokhti and Ricles, Earthquake Eng.
Struct. Dyn. 2013, both of which fit the actuator's response from its own tracking error).

A leg that follows a smooth command c with the response G(s) = 1 - a1 s + O(s^2) has the
tracking error e = c - L = a1 dc/dt + b d2c/dt2 + ...; over an oscillation (or a move from rest
to rest) the second term is orthogonal to dc/dt, so the least-squares slope of e against dc/dt
is a1 to first order. Every control step gives, per leg, e_n = c_n - L(t_n) (the command active from t_n, the
length measured at t_n) and r_n = (c_{n+1} - c_{n-1}) / 2h (the centred rate of the sent
command, at t_n), both low-passed at the lead's corner (:attr:`IdentifyParams.filter_gain`),
and q the low-passed rate's own rate. The sums over the six legs, per valve direction (the sign
of r: the valve's gain switches with the sign of its current, which for a following leg is
that of its rate), forget exponentially with time constant ``forgetting_s``, and a1_hat is the
coefficient of r in the least-squares fit e = a1 r + b q (q's term, orthogonal to r over whole
cycles, is fitted so that a move's first seconds, where it is not, do not bias a1):

    S = lambda S + sum over the legs of (r r, r q, q q, e r, e q)
    a1_hat = (S_er S_qq - S_eq S_rq) / (S_rr S_qq - S_rq^2)

Over a sine at omega the fit finds the phase lag over omega, 1/K (1 - (omega/K)^2 + ...) + T for
a first-order loop, a little below the series' 1/K + T (3-7 % of 1/K at 0.5 Hz): the side of
a smaller lead.

Noise in r (the sensor's, through the admittance and the lead's acceleration term) sits in
S_rr but not in S_er, so it biases a1_hat low: towards a smaller lead, the side on which the
loop keeps the as-built damping. The estimate moves only while S_rr holds enough motion
(``min_rate_m_s``: the RMS of the pooled rate over the forgetting window); otherwise it keeps
its last value. With the lead's own terms, 1 / K_hat = a1_hat - f1 - T (filter 1's and the
hold's lag as the lead models them), K_hat clamped to ``band`` times the prior; the lead then
uses the gains ``tuning`` x K_hat (the case's tuning, a factor on the legs' gains as identified
where the fixed lead had it on the gains as modelled) and the lead's a2 formula at them.

The compensations' estimate of the felt acceleration and the prediction's pose filter model
the legs under the lead at one gain, the mean of the lead's two: with the lead adapted they
follow it (:func:`.measurement.adapted_response`, :class:`.emulation.LegResponse`), rebuilt
when the identified mean gain has moved by more than half a percent. A model and the lead
built from it invert each other to second order whatever the gain (their product is
1 + O(s^3)), but left at a wrong gain the estimate and the prediction lag as the wrong model
does, and at the emulated modes near 1 Hz that lag is what is left of the error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import lead as ld

__all__ = ["IdentifyParams", "IdentifyState", "initial_state", "step", "lead_gains", "converged_gains",
           "report"]

DIRECTIONS = ld.DIRECTIONS


@dataclass(frozen=True)
class IdentifyParams:
    """The identifier's parameters (SI units).

    Attributes
    ----------
    lead : LeadParams
        The lead it adapts (its reference filters' series and T split the measured lag).
    tuning : float
        The lead's gains over the identified ones (assumption: the case's tuning, as the fixed
        lead's ``gain_scale`` had it over the modelled ones; docs/compensation.md section 3).
    forgetting_s : float
        Time constant of the exponential forgetting, s (assumption: 5 s, several periods of the
        emulated modes, 0.2-1.4 Hz, so the lead moves slowly against the loop it is in).
    min_rate_m_s : float
        The RMS leg rate over the forgetting window below which the estimate holds, m/s
        (assumption: 0.5 mm/s, about seven transducer counts a second: slower, a count's
        quantization of the error weighs more than 10 % of the lag).
    band : (float, float)
        The identified gain's bounds as factors on the prior (assumption: 0.5 and 2: the
        grid's errors are 20 %; a measurement this far off is a fault, not the legs).
    """

    lead: ld.LeadParams
    tuning: float = 1.0
    forgetting_s: float = 5.0
    min_rate_m_s: float = 5e-4
    band: tuple = (0.5, 2.0)

    def __post_init__(self):
        bad = [n for n in ("tuning", "forgetting_s", "min_rate_m_s")
               if not (math.isfinite(getattr(self, n)) and getattr(self, n) > 0)]
        lo, hi = self.band
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= 1 <= hi):
            bad.append("band")
        if not isinstance(self.lead, ld.LeadParams):
            bad.append("lead")
        if bad:
            raise ValueError("IdentifyParams: " + ", ".join(f"{n} = {getattr(self, n)!r}" for n in bad)
                             + " must be finite and positive (band: 0 < low <= 1 <= high)")

    @property
    def filter_gain(self) -> float:
        """The error's and the rate's common low-pass (the lead's corner, :func:`.lead.filter_gain`;
        none without it): above it the legs barely follow, e = a1 r no longer holds, and what
        the command carries there (the sensor's noise through the admittance) would only add
        to the sum of r^2."""
        return ld.filter_gain(self.lead)

    @property
    def forgetting(self) -> float:
        """lambda: the sums' factor per control period."""
        return math.exp(-self.lead.period_s / self.forgetting_s)

    def prior(self, direction: str) -> float:
        """The legs' gain believed before identification: the lead's modelled gain over the tuning."""
        return self.lead.gain(direction) / self.tuning

    def gate(self) -> float:
        """The sum of r^2 one direction needs before its estimate moves: half (each direction
        holds about half of an oscillation's samples) of six legs at ``min_rate_m_s`` over the
        window's 1 / (1 - lambda) steps, m^2/s^2."""
        return 0.5 * 6.0 * self.min_rate_m_s ** 2 / (1.0 - self.forgetting)

    def lag_rest_s(self) -> float:
        """What of a1 is not the loop gain's: filter 1's lag and T."""
        return self.lead.reference_series[0] + self.lead.delay_s


@dataclass(frozen=True)
class IdentifyState:
    """The identifier between control steps (immutable: each step returns a new one).

    Attributes
    ----------
    previous_command_m : tuple of float
        c_{n-1} of each leg (the lengths behind the command active before t_n), m.
    error_m, rate_m_s : tuple of float
        Each leg's low-passed tracking error e_f and command rate r_f at t_{n-1}, m and m/s.
    sums : tuple of tuple of float
        Per direction (extend, retract): the forgetting sums (r r, r q, q q, e r, e q) of the
        low-passed rate r, its rate q and the low-passed error e (units m^2/s^2, m^2/s^3,
        m^2/s^4, m^2/s, m^2/s^2).
    gains : tuple of float
        Per direction: the identified loop gain K_hat (the prior until the first excited step), 1/s.
    lags : tuple of float
        Per direction: the measured lag a1_hat (the prior's until the first excited step), s.
    """

    previous_command_m: tuple
    error_m: tuple
    rate_m_s: tuple
    sums: tuple
    gains: tuple
    lags: tuple


def initial_state(p: IdentifyParams | None, command_m) -> IdentifyState | None:
    """At rest at the initial command (its lengths, m (6,)); None without identification."""
    if p is None:
        return None
    priors = tuple(p.prior(d) for d in DIRECTIONS)
    lags = tuple(p.lag_rest_s() + 1.0 / k for k in priors)
    # the prior enters the sums as one gate's worth of motion at its own lag (and the
    # acceleration's coefficient at 0, weighed at PRIOR_RAD_S): the first samples of a move
    # blend with it instead of replacing it
    w = p.gate()
    sums = tuple((w, 0.0, w * PRIOR_RAD_S ** 2, a * w, 0.0) for a in lags)
    zero = (0.0,) * 6
    return IdentifyState(tuple(float(c) for c in command_m), zero, zero, sums, priors, lags)


#: the frequency at which the prior's pseudo-samples weigh the acceleration's coefficient,
#: rad/s (assumption: 1 Hz, amid the emulated modes)
PRIOR_RAD_S = 2.0 * math.pi


def _gain_of_lag(p: IdentifyParams, direction: str, lag_s: float) -> float:
    prior = p.prior(direction)
    lo, hi = p.band
    # clamped on 1/K, which is what the lag measures; a lag below filter 1's and T's (1/K <= 0)
    # is the fastest legs allowed
    inverse = min(max(lag_s - p.lag_rest_s(), 1.0 / (hi * prior)), 1.0 / (lo * prior))
    return 1.0 / inverse


def step(p: IdentifyParams | None, s: IdentifyState | None, command_m, next_command_m,
         measured_m) -> IdentifyState | None:
    """One control step's update from c_n (``command_m``, the lengths behind the command active
    from t_n), c_{n+1} (``next_command_m``, the one the step sends) and L(t_n) (``measured_m``,
    the legs measured at t_n), all (6,) m; None without identification (module doc)."""
    if p is None:
        return None
    h = p.lead.period_s
    lam, alpha = p.forgetting, p.filter_gain
    new = [[0.0] * 5, [0.0] * 5]
    errors, rates = [], []
    for before, now, after, measured, e_f, r_f in zip(
            s.previous_command_m, np.asarray(command_m).tolist(), np.asarray(next_command_m).tolist(),
            np.asarray(measured_m).tolist(), s.error_m, s.rate_m_s):
        e = alpha * e_f + (1.0 - alpha) * (now - measured)
        r = alpha * r_f + (1.0 - alpha) * (after - before) / (2.0 * h)
        q = (r - r_f) / h
        errors.append(e)
        rates.append(r)
        acc = new[0 if r >= 0.0 else 1]
        acc[0] += r * r
        acc[1] += r * q
        acc[2] += q * q
        acc[3] += e * r
        acc[4] += e * q
    sums = tuple(tuple(lam * a + b for a, b in zip(old, add)) for old, add in zip(s.sums, new))
    enough = p.gate()
    gains, lags = list(s.gains), list(s.lags)
    for k, d in enumerate(DIRECTIONS):
        rr, rq, qq, er, eq = sums[k]
        det = rr * qq - rq * rq
        if rr >= enough and det > 0.0:
            lags[k] = (er * qq - eq * rq) / det
            gains[k] = _gain_of_lag(p, d, lags[k])
    return IdentifyState(tuple(np.asarray(command_m).tolist()), tuple(errors), tuple(rates), sums,
                         tuple(gains), tuple(lags))


def lead_gains(p: IdentifyParams | None, s: IdentifyState | None) -> tuple | None:
    """(extend, retract) gains the lead uses now, 1/s; None without identification (the lead's own)."""
    if p is None or s is None:
        return None
    return (p.tuning * s.gains[0], p.tuning * s.gains[1])


def converged_gains(p: IdentifyParams, legs_gains_per_s) -> tuple:
    """(extend, retract) gains of the lead once the estimate has converged on legs of the loop
    gains ``legs_gains_per_s`` (extend, retract) and no delay but the hold: their lag
    f1 + 1/K + h/2 read through the lead's T (which includes the model's extra delay), clamped,
    times the tuning. What the stability model analyses for an adaptive lead."""
    rest_true = p.lead.reference_series[0] + 0.5 * p.lead.period_s
    return tuple(p.tuning * _gain_of_lag(p, d, rest_true + 1.0 / float(k))
                 for d, k in zip(DIRECTIONS, legs_gains_per_s))


def report(p: IdentifyParams | None, s: IdentifyState | None) -> dict:
    """The identified gains (before the tuning) and lags per direction, for the FMU's outputs;
    empty without identification."""
    if p is None or s is None:
        return {}
    return {"gain_extend": s.gains[0], "gain_retract": s.gains[1],
            "lag_extend": s.lags[0], "lag_retract": s.lags[1]}
