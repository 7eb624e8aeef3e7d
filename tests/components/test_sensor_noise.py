"""Noise of the sensor chain: density -> sigma through the filter's noise bandwidth,
independence of the step, seeding, excitation noise, and report 4.1.1.

Statistical tolerance.  The readings are a stationary Gaussian sequence with
autocorrelation rho_k (2-pole Butterworth output at the sample spacing h).  For N samples
the estimator s^2 = mean(x^2) (known zero mean) has Var(s^2) = (2 sigma^4 / N) sum_k rho_k^2
(sum over all integers k, Bartlett), so std(s / sigma) = sqrt(sum_k rho_k^2 / (2 N)).  The
output of wc^2 / (s^2 + sqrt2 wc s + wc^2) driven by white noise has
rho(tau) = exp(-a|tau|) (cos a tau + sin a|tau|), a = wc / sqrt2.  Tests allow 4 of these
standard deviations (two-sided p = 6e-5 per check for a correct model); the seeds are fixed,
so the outcome is reproducible, and a model off by more than the tolerance fails.
"""

import dataclasses
import tomllib

import numpy as np
import pytest
from scipy import integrate, linalg, signal

from components.sensor import core as SC

RAW = tomllib.loads(SC.DEFAULT_SENSOR_FILE.read_text(encoding="utf-8"))
K_AD = 2.0 ** 15 / 10.0
FC = RAW["filter"]["cutoff_hz"]
WC = 2 * np.pi * FC
A_RHO = WC / np.sqrt(2.0)
N_SIGMA = 4.0


def enbw_numeric():
    """int_0^inf |H(j 2 pi f)|^2 df of scipy's analog Butterworth, by quadrature."""
    b, a = signal.butter(2, WC, analog=True)
    g = lambda f: abs(signal.freqs(b, a, worN=[2 * np.pi * f])[1][0]) ** 2
    val, err = integrate.quad(g, 0, np.inf, limit=200)
    assert err < 1e-8
    return val


def sigma_counts_expected(density):
    """sigma at the A/D [counts]: K_ad A_i S_ii d_i sqrt(ENBW), from the raw file."""
    S = np.array(RAW["bridge"]["sensitivity_uV_per_V"]) * 1e-6 * RAW["bridge"]["excitation_V"]
    return K_AD * np.array(RAW["amplifier"]["gain"]) * np.diag(S) * np.asarray(density) * np.sqrt(enbw_numeric())


def rel_std_of_sample_std(h, n):
    """std(s / sigma) for n samples at spacing h (Bartlett, analytic rho)."""
    k = np.arange(1, int(1.0 / (A_RHO * h)) * 40 + 50)
    tau = k * h
    rho = np.exp(-A_RHO * tau) * (np.cos(A_RHO * tau) + np.sin(A_RHO * tau))
    return np.sqrt((1.0 + 2.0 * np.sum(rho ** 2)) / (2.0 * n))


def noise_record(params, h, seconds, wrench=np.zeros(6)):
    """Readings minus their noise-free values, (n, 6) counts (quantization off)."""
    p = dataclasses.replace(params, quantize=False)
    st = SC.initial_state(p, SC.SensorInputs(wrench), step_s=h)[0]
    clean = SC.s_proc(p) @ wrench + SC.bias_counts(p)
    n = int(round(seconds / h))
    out = np.empty((n, 6))
    for i in range(n):
        st, o = SC.step(p, st, SC.SensorInputs(wrench), h)
        out[i] = o.adc
    return out - clean


def test_noise_bandwidth_closed_form_matches_quadrature():
    # ENBW = fc (pi/4) / sin(pi/4) = 22.214 Hz for the 2-pole 20 Hz Butterworth.
    assert SC.noise_bandwidth_hz(2, FC) == pytest.approx(enbw_numeric(), rel=1e-9)
    assert SC.noise_bandwidth_hz(2, FC) == pytest.approx(22.2144, abs=1e-4)


def test_autocorrelation_formula_matches_discrete_model():
    # The tolerance derivation uses the analytic rho; check it against the ZOH model's
    # own stationary covariance (P = A P A^T + G, rho_k = C A^k P C^T / C P C^T).
    p = SC.load_sensor_params()
    h = 0.01
    d = SC._discretize(p, h)
    A, C = d.filt.A, d.filt.C
    P = d.stationary_factor @ d.stationary_factor.T
    rho = [(C @ np.linalg.matrix_power(A, k) @ P @ C.T)[0, 0] / (C @ P @ C.T)[0, 0] for k in range(6)]
    tau = h * np.arange(6)
    np.testing.assert_allclose(rho, np.exp(-A_RHO * tau) * (np.cos(A_RHO * tau) + np.sin(A_RHO * tau)),
                               atol=1e-12)


@pytest.fixture(scope="module")
def records():
    p = SC.load_sensor_params()
    return {0.01: noise_record(p, 0.01, 200.0), 0.001: noise_record(p, 0.001, 100.0)}


@pytest.mark.slow
@pytest.mark.parametrize("h", [0.01, 0.001])
def test_sample_sigma_matches_density_times_sqrt_enbw(records, h):
    x = records[h]
    s = np.sqrt(np.mean(x ** 2, axis=0))
    sig = sigma_counts_expected(RAW["noise"]["density"])
    tol = N_SIGMA * rel_std_of_sample_std(h, len(x))  # 2.6 % at 100 Hz/200 s, 3.7 % at 1 kHz/100 s
    np.testing.assert_allclose(s / sig, 1.0, atol=tol)
    np.testing.assert_allclose(np.mean(x, axis=0) / sig, 0.0, atol=0.05)  # zero mean (loose)


@pytest.mark.slow
def test_sigma_does_not_depend_on_the_step(records):
    # Pool the six independent channels: mean of s_i / sigma_i has std v / sqrt(6).
    sig = sigma_counts_expected(RAW["noise"]["density"])
    r = {h: np.mean(np.sqrt(np.mean(x ** 2, axis=0)) / sig) for h, x in records.items()}
    v = [rel_std_of_sample_std(h, len(x)) ** 2 for h, x in records.items()]
    tol = N_SIGMA * np.sqrt(sum(v) / 6.0)  # 1.8 %
    assert abs(r[0.01] - r[0.001]) < tol
    # The test can tell: the held discretization is 4.6 % low at 1/100 s (its discrete
    # Lyapunov value, computed here with scipy's ZOH), beyond this tolerance.
    b, a = signal.butter(2, WC, analog=True)
    Ad, Bd, Cd, _, _ = signal.cont2discrete(signal.tf2ss(b, a), 0.01, method="zoh")
    P = linalg.solve_discrete_lyapunov(Ad, Bd @ Bd.T / 0.01)
    held_ratio = np.sqrt((Cd @ P @ Cd.T)[0, 0] / (2 * enbw_numeric()))
    assert held_ratio == pytest.approx(0.954, abs=1e-3)
    assert 1.0 - held_ratio > tol


def test_held_discretization_behaves_as_derived():
    # The "held" option adds variance q/h held over the step: sigma ratio 0.954 at 100 Hz.
    p = SC.load_sensor_params(noise_discretization="held")
    x = noise_record(p, 0.01, 200.0)
    s = np.sqrt(np.mean(x ** 2, axis=0))
    pred = SC.noise_sigma_counts(p, 0.01)
    np.testing.assert_allclose(pred / sigma_counts_expected(RAW["noise"]["density"]), 0.9544, atol=1e-3)
    tol = N_SIGMA * rel_std_of_sample_std(0.01, len(x))
    np.testing.assert_allclose(s / pred, 1.0, atol=tol)


def test_same_seed_same_noise_different_seed_different_noise():
    p = SC.load_sensor_params()
    a = noise_record(p, 0.01, 2.0)
    b = noise_record(p, 0.01, 2.0)
    c = noise_record(dataclasses.replace(p, seed=p.seed + 1), 0.01, 2.0)
    np.testing.assert_array_equal(a, b)
    assert np.all(np.abs(a - c).max(axis=0) > 0.5)  # whole-record differences of counts
    # The excitation stream is separate: switching it on unloaded (zero excitation
    # noise, since it multiplies the load) leaves the ground noise unchanged.
    e = noise_record(dataclasses.replace(p, excitation_noise_enabled=True), 0.01, 2.0)
    np.testing.assert_array_equal(a, e)


# First readings (noise part, counts, quantization off, seed 42, h = 1/2900 s: the initial
# stationary draw and four steps) recorded with the code that copied its generators every
# step, before the streams were advanced in place: the same seed must keep giving exactly
# this noise. Ground noise unloaded; excitation noise alone (density 1e-3/sqrt(Hz)) under
# the load W_EXC.
GROUND_SEED_42 = [
    [-3.23600070485427, -0.0844370513349908, 1.0675566212349494, 0.49742303314051917, -8.888485327360103, 15.125983995935425],
    [-3.1753057057735603, -0.009987505925941775, 1.0364139763327458, 0.24947220478151877, -8.514604082197012, 15.155353795541455],
    [-3.1072012905128688, 0.08521576268900688, 1.030090416147459, 0.05563236207486533, -8.13998052854655, 15.207899145469653],
    [-3.0154628980662785, 0.16093965845608338, 1.0502589318788154, -0.10767483030063651, -7.739693859013537, 15.217807868623392],
    [-2.8739249185535947, 0.20817413570911114, 1.0604909228829698, -0.2029330740677402, -7.252659492688464, 15.14983868834836],
]
W_EXC = np.array([100.0, -50.0, 400.0, 5.0, -3.0, 2.0])
EXCITATION_SEED_42 = [
    [4.924821408443222, 4.477294041281084, -0.05606838215862808, 0.18820096408003195, -0.7695208863426899, 0.22482465641977],
    [5.181604496111504, 4.512553101926073, -0.6649871553713638, 0.1816952197966586, -0.743165399734167, 0.18145095455385274],
    [5.404214349821359, 4.491594312988809, -1.2315905660834687, 0.17869492079825022, -0.7086398449241074, 0.14395783130311202],
    [5.53622959549898, 4.4450611438069245, -1.75376424924616, 0.1777786266562842, -0.6649819642389332, 0.11390294173712334],
    [5.481117085779715, 4.413591762218289, -2.1299242706927544, 0.17817794449833713, -0.6127990165832102, 0.09013357596619187],
]


def _first_readings(params, wrench, n=4):
    st, o = SC.initial_state(params, SC.SensorInputs(wrench), step_s=1 / 2900)
    clean = SC.s_proc(params) @ wrench + SC.bias_counts(params)
    rows = [o.adc - clean]
    for _ in range(n):
        st, o = SC.step(params, st, SC.SensorInputs(wrench), 1 / 2900)
        rows.append(o.adc - clean)
    return np.array(rows)


def test_the_noise_of_a_seed_is_the_recorded_sequence():
    """Both streams, for seed 42, reproduce the readings recorded before the generators were
    advanced in place. Tolerance 1e-9 counts: the readings are linear in the draws, so only
    the round-off of the filter matrices (platform and library dependent, ~1e-13 counts)
    may differ; another draw moves a reading by about one count."""
    p = SC.load_sensor_params(quantize=False, seed=42)
    np.testing.assert_allclose(_first_readings(p, np.zeros(6)), GROUND_SEED_42, rtol=0, atol=1e-9)
    q = dataclasses.replace(p, noise_enabled=False, excitation_noise_enabled=True,
                            excitation_noise_density=np.full(6, 1e-3))
    np.testing.assert_allclose(_first_readings(q, W_EXC), EXCITATION_SEED_42, rtol=0, atol=1e-9)
    # the check can fail: the next seed's noise is another sequence
    other = _first_readings(dataclasses.replace(p, seed=43), np.zeros(6))
    assert np.abs(other - np.array(GROUND_SEED_42)).max() > 0.1


def test_excitation_noise_scales_with_the_load():
    # Ground noise off, excitation noise on: zero unloaded; linear in the load with the
    # same seed (exact to rounding); relative sigma = density * sqrt(ENBW).
    dens = 1e-3
    p = SC.load_sensor_params(noise_enabled=False, excitation_noise_enabled=True,
                              excitation_noise_density=[dens] * 6)
    # (to the rounding of the rest state, ~1e-14 counts)
    np.testing.assert_allclose(noise_record(p, 0.01, 1.0), 0.0, atol=1e-9)
    W = np.array([200.0, -150.0, 1200.0, 80.0, -60.0, 40.0])
    x1 = noise_record(p, 0.01, 100.0, W)
    x2 = noise_record(p, 0.01, 100.0, 2 * W)
    np.testing.assert_allclose(x2, 2 * x1, rtol=0, atol=1e-9 * np.abs(x1).max())
    signal_counts = SC.s_proc(p) @ W
    s = np.sqrt(np.mean(x1 ** 2, axis=0))
    pred = np.abs(signal_counts) * dens * np.sqrt(enbw_numeric())
    np.testing.assert_allclose(s / pred, 1.0, atol=N_SIGMA * rel_std_of_sample_std(0.01, len(x1)))


def test_unloaded_sensor_meets_report_4_1_1():
    # Report 4.1.1, fig 4.1: unloaded, 1 s at 100 Hz: |Fx|, |Fy| < 1 N, |Fz| spikes to
    # ~3 N, moments < 1 N m. Readings converted with C_proc after removing the bias
    # (its noise-free reading). Required for 19 of 20 seeds; the design fails about 1 run
    # in 230 (Monte Carlo, 3000 seeds), so 2 failures in 20 would come with p ~ 0.4 %.
    limits = np.array([1.0, 1.0, 3.0, 1.0, 1.0, 1.0])
    p0 = SC.load_sensor_params()
    C = SC.c_proc(p0)
    peaks = []
    for seed in range(1, 21):
        p = dataclasses.replace(p0, seed=seed)
        st = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=0.01)[0]
        c = np.empty((100, 6))
        for k in range(100):
            st, o = SC.step(p, st, SC.SensorInputs(np.zeros(6)), 0.01)
            c[k] = o.adc
        W = (c - SC.bias_counts(p)) @ C.T
        peaks.append(np.abs(W).max(axis=0))
    peaks = np.array(peaks)
    ok = np.all(peaks < limits, axis=1)
    assert ok.sum() >= 19, peaks
    # And the noise is of the report's size, not negligible: forces reach half a newton
    # typically, Fz peaks well above the other forces.
    assert np.median(peaks[:, [0, 1, 3, 4, 5]]) > 0.4
    assert np.median(peaks[:, 2]) > 1.3 and peaks[:, 2].max() > 2.0
