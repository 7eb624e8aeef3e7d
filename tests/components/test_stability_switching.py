"""The switching valve gain's describing function (components/stability/leg_loop.py,
SWITCHING): the controller's lead switches its coefficients with the sign of the leg's
rate as the valve switches its gain with the current's; in an oscillation the fundamental
of what either passes on is the mean of its two sides, which is what the linear model of
the loop carries."""
from __future__ import annotations

import math

import numpy as np

from components.controller import lead as ld
from components.stability.leg_loop import SWITCHING
from components.stability.ves_loop import _lead_coefficients

LEAD = ld.LeadParams(gain_extend_per_s=17.4, gain_retract_per_s=11.3, valve_tau_s=0.0064,
                     reference_series=(math.sqrt(2) / 12.0, 1 / 144.0), delay_s=0.005, period_s=0.01,
                     cutoff_hz=0.0, limit_m=1.0)


def _fundamental(y, *basis):
    """Least-squares weights of y on the basis signals (the fundamental's in-phase and
    quadrature parts: the harmonics the switching adds are orthogonal to them)."""
    return np.linalg.lstsq(np.column_stack(basis), y, rcond=None)[0]


def test_the_leads_switching_coefficients_pass_on_their_mean():
    f, amplitude = 0.7, 0.002
    t = np.arange(0.0, 20 / f, 1e-3)[:-1]           # twenty whole cycles
    w = 2 * math.pi * f
    rate, accel = amplitude * w * np.cos(w * t), -amplitude * w * w * np.sin(w * t)
    corrections = np.array([ld.correction(LEAD, np.zeros(6), np.full(6, r), np.full(6, a))[0][0]
                            for r, a in zip(rate, accel)])
    a1, a2 = _fundamental(corrections, rate, accel)
    m1, m2 = _lead_coefficients(LEAD, SWITCHING)
    assert abs(a1 - m1) < 1e-3 * m1 and abs(a2 - m2) < 1e-3 * m2, (a1, m1, a2, m2)
    # and the mean is not either side's: the test tells the three apart
    for d in ("extend", "retract"):
        e1, e2 = ld.coefficients(LEAD, LEAD.gain(d))
        assert abs(e1 - m1) > 1e-2 * m1 and abs(e2 - m2) > 1e-2 * m2


def test_a_valve_switching_its_gain_passes_on_the_mean_gain():
    # w = K+ i for i > 0, K- i for i < 0 (the servo's valve, components/stewart/servo_params.py)
    k_plus, k_minus = 1.18, 0.77
    t = np.linspace(0.0, 10.0, 100_000, endpoint=False)
    i = np.sin(2 * math.pi * t)
    w = np.where(i >= 0.0, k_plus, k_minus) * i
    (gain, quadrature, offset) = _fundamental(w, i, np.cos(2 * math.pi * t), np.ones_like(t))
    assert abs(gain - 0.5 * (k_plus + k_minus)) < 1e-4 and abs(quadrature) < 1e-4
    # the switching's drift per cycle (the position loop takes it out): (K+ - K-) / pi
    assert abs(offset - (k_plus - k_minus) / math.pi) < 1e-4
