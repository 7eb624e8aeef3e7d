"""The fitted sum of damped sinusoids (ves_cosim/damped_fit.py, the matrix pencil) against
signals of known modes: what the comparison's residual frequency and damping rest on."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from ves_cosim.damped_fit import dominant_component, fit

#: The residual window of the compensated cases: 5.5 s to 35 s at the recorded 100 Hz.
T = np.arange(5.5, 35.0 + 1e-9, 0.01)


def _mode(t, f, zeta, amplitude, phase):
    w = 2 * math.pi * f
    tau = t - t[0]
    return amplitude * np.exp(-zeta * w * tau) * np.cos(w * math.sqrt(1 - zeta ** 2) * tau + phase)


def _nearest(components, f):
    return min(components, key=lambda c: abs(c.frequency_hz - f))


#: Two beating modes each: the first two flange modes of the SRMS cases span 0.2-0.6 Hz, the
#: damping ratios of the modal data 0.015-0.02; the second mode about 0.04 Hz above the first,
#: closer than the window's frequency resolution (1/29.5 s = 0.034 Hz) plus a bin.
BEATING = [((0.21, 0.016, 1.0), (0.25, 0.02, 0.7)),
           ((0.32, 0.016, 1.0), (0.36, 0.02, 0.6)),
           ((0.42, 0.015, 1.0), (0.46, 0.017, 0.8))]


@pytest.mark.parametrize("modes", BEATING)
@pytest.mark.parametrize("noise, level", [("white", 0.05), ("coloured", 0.02)])
@pytest.mark.parametrize("seed", range(4))
def test_two_beating_modes_in_noise_are_recovered_within_half_a_percent_and_ten_percent(modes, noise, level, seed):
    """White noise of 5 % of the first mode's initial amplitude per sample (a signal-to-noise
    ratio of the RMS over the window of about 11), or noise low-passed at 2 Hz, as the
    platform passes the sensor's, of 2 % (its power all in the modes' band: an RMS ratio of
    about 28), and an offset: each mode's frequency within 0.5 % and its damping ratio within
    10 %. (Coloured noise of 5 % puts the damping 25-40 % off: a record that noisy is what
    the comparison's signal-to-noise column flags.)"""
    rng = np.random.default_rng(seed)
    y = sum(_mode(T, f, z, a, rng.uniform(0, 2 * math.pi)) for f, z, a in modes) + 0.03
    e = rng.standard_normal(len(T))
    if noise == "coloured":
        b, a = signal.butter(2, 2.0, fs=100.0)
        e = signal.lfilter(b, a, e)
        e /= e.std()
    found = fit(T, y + level * e, order=9)
    for f, zeta, _ in modes:
        c = _nearest(found, f)
        assert c.frequency_hz == pytest.approx(f, rel=0.005), (f, c)
        assert c.damping_ratio == pytest.approx(zeta, rel=0.10), (zeta, c)


def test_a_noise_free_mode_is_exact_and_its_amplitude_and_phase_are_the_signal_s():
    y = _mode(T, 0.37, 0.018, 2.5, 0.4)
    (c,) = fit(T, y, order=3)
    assert c.frequency_hz == pytest.approx(0.37, rel=1e-7)
    assert c.damping_ratio == pytest.approx(0.018, rel=1e-6)
    assert c.amplitude == pytest.approx(2.5, rel=1e-6)
    assert c.phase_rad == pytest.approx(0.4, abs=1e-6)
    assert c.growth_per_s == pytest.approx(-0.018 * 2 * math.pi * 0.37, rel=1e-6)


def test_a_growing_mode_has_a_negative_damping_ratio():
    y = _mode(T, 0.5, -0.01, 1.0, 0.0) + 0.01 * np.random.default_rng(0).standard_normal(len(T))
    c = dominant_component(fit(T, y, order=5))
    assert c.damping_ratio == pytest.approx(-0.01, rel=0.05)


def test_the_spectral_peak_and_the_hilbert_envelope_miss_what_the_fit_recovers():
    """The estimators the comparison used before, on the middle pair: the spectrum's peak moves
    in bins of 1/window, and the envelope of two beating modes oscillates, so its slope is not
    either mode's decay."""
    from scipy.signal import hilbert
    (f1, z1, a1), (f2, z2, a2) = BEATING[1]
    y = _mode(T, f1, z1, a1, 0.0) + _mode(T, f2, z2, a2, 2.0)
    spectrum = np.abs(np.fft.rfft(y * np.hanning(len(y))))
    f_peak = np.fft.rfftfreq(len(y), 0.01)[1 + np.argmax(spectrum[1:])]
    env = np.abs(hilbert(y))
    core = slice(len(y) // 10, -len(y) // 10)
    zeta_env = -np.polyfit(T[core], np.log(env[core]), 1)[0] / (2 * math.pi * f_peak)
    c = dominant_component(fit(T, y, order=5))
    assert abs(c.frequency_hz - f1) < 1e-6 * f1 and abs(c.damping_ratio - z1) < 1e-5 * z1
    assert abs(f_peak - f1) > 0.005 * f1 or abs(zeta_env - z1) > 0.10 * z1


def test_the_dominant_component_follows_a_mode_by_its_frequency():
    y = _mode(T, 0.3, 0.02, 1.0, 0.0) + _mode(T, 0.45, 0.02, 0.9, 1.0)
    found = fit(T, y, order=5)
    assert dominant_component(found).frequency_hz == pytest.approx(0.3, rel=1e-6)
    assert dominant_component(found, near_hz=0.44).frequency_hz == pytest.approx(0.45, rel=1e-6)


def test_uneven_or_short_records_are_refused():
    with pytest.raises(ValueError, match="uniformly"):
        fit(np.array([0.0, 0.01, 0.03] + list(np.arange(0.04, 2, 0.01))), np.zeros(199), order=3)
    with pytest.raises(ValueError, match="at least"):
        fit(T[:10], np.zeros(10), order=5)
