"""Deterministic behaviour of the sensor chain (components.sensor.core), noise off.

References are built in the tests from the raw data file (tomllib), not from the
module's own helpers, and compared with the analytic 2nd-order Butterworth response.
"""

import dataclasses
import tomllib

import numpy as np
import pytest

from components.sensor import core as SC

RAW = tomllib.loads(SC.DEFAULT_SENSOR_FILE.read_text(encoding="utf-8"))
K_AD = 2.0 ** 15 / 10.0  # counts per volt: 10 V / 2^15 per count (report 2.2, DESIGN 6)


def raw_S_V():
    """S [V per N | N m] straight from the file: uV/V x 1e-6 x excitation."""
    return np.array(RAW["bridge"]["sensitivity_uV_per_V"]) * 1e-6 * RAW["bridge"]["excitation_V"]


def raw_S_proc():
    return K_AD * np.array(RAW["amplifier"]["gain"])[:, None] * raw_S_V()


def raw_bias_counts():
    return K_AD * np.array(RAW["amplifier"]["gain"]) * np.diag(raw_S_V()) * np.array(RAW["bias"]["wrench"])


def butter2_step(t, fc_hz):
    """Unit-step response of wc^2 / (s^2 + sqrt2 wc s + wc^2): poles -a +- j a, a = wc/sqrt2,
    y = 1 - exp(-a t) (cos a t + sin a t) (zeta = 1/sqrt2, zeta/sqrt(1-zeta^2) = 1)."""
    a = 2.0 * np.pi * fc_hz / np.sqrt(2.0)
    return 1.0 - np.exp(-a * t) * (np.cos(a * t) + np.sin(a * t))


@pytest.fixture
def quiet():
    """File parameters with noise (and drift, excitation noise) off."""
    return SC.load_sensor_params(noise_enabled=False, excitation_noise_enabled=False,
                                 drift_enabled=False)


def run(params, state, wrenches, h):
    out = []
    for w in wrenches:
        state, o = SC.step(params, state, SC.SensorInputs(w), h)
        out.append(o.adc)
    return state, np.array(out)


def test_s_proc_matches_report_eq_2_5_from_file(quiet):
    # S_proc = A_i S / K_ad (report eq 2.5-2.6); same arithmetic up to rounding order.
    np.testing.assert_allclose(SC.s_proc(quiet), raw_S_proc(), rtol=1e-14, atol=0)
    np.testing.assert_allclose(SC.bias_counts(quiet), raw_bias_counts(), rtol=1e-14)
    assert quiet.adc_volts_per_count == pytest.approx(305.18e-6, rel=1e-4)  # "305 mV/ADU" = 305 uV
    assert quiet.adc_max_counts == 32767


def test_c_proc_inverts_s_proc(quiet):
    # cond(S_proc) ~ 60 (channel scales differ 8x): products are exact to ~1e-14.
    I = np.eye(6)
    np.testing.assert_allclose(SC.c_proc(quiet) @ SC.s_proc(quiet), I, atol=1e-12)
    np.testing.assert_allclose(SC.s_proc(quiet) @ SC.c_proc(quiet), I, atol=1e-12)
    np.testing.assert_allclose(SC.c_proc(quiet), np.linalg.inv(raw_S_proc()), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("h", [1.0 / 100.0, 1.0 / 2900.0])
def test_steady_state_counts_are_round_of_s_proc_w_plus_bias(quiet, h):
    # Exact integer equality: the reading is floor(x + 0.5) of the analytic value, and the
    # filter's rest state reproduces its input to ~1e-12 counts. Wrenches whose analytic
    # reading lies within 1e-6 of a rounding boundary are skipped (none with this seed,
    # checked) so floating-point rounding cannot flip a count.
    rng = np.random.default_rng(7)
    cap = np.array(RAW["bridge"]["capacity"])
    checked = 0
    for _ in range(25):
        W = rng.uniform(-0.5, 0.5, 6) * cap
        ref = raw_S_proc() @ W + raw_bias_counts()
        if np.any(np.abs((ref % 1.0) - 0.5) < 1e-6):
            continue
        expected = np.floor(ref + 0.5)
        st, o0 = SC.initial_state(quiet, SC.SensorInputs(W), step_s=h)
        np.testing.assert_array_equal(SC.read_counts(quiet, st), expected)
        np.testing.assert_array_equal(o0.adc, expected)
        _, c = run(quiet, st, [W] * 5, h)
        np.testing.assert_array_equal(c, np.tile(expected, (5, 1)))
        checked += 1
    assert checked >= 20


def test_steady_state_reached_from_another_wrench(quiet):
    # From rest at W0, hold W1 for 2 s: the filter transient decays as exp(-88.9 t)
    # (1e-77 at 2 s), so the readings are again exactly round(S_proc W1 + bias).
    W0 = np.array([100.0, -50.0, 900.0, 20.0, -30.0, 5.0])
    W1 = np.array([-40.0, 80.0, 650.0, -12.0, 45.0, -9.0])
    st = SC.initial_state(quiet, SC.SensorInputs(W0), step_s=0.01)[0]
    _, c = run(quiet, st, [W1] * 200, 0.01)
    np.testing.assert_array_equal(c[-1], np.floor(raw_S_proc() @ W1 + raw_bias_counts() + 0.5))


@pytest.mark.parametrize("h", [1.0 / 100.0, 1.0 / 2900.0])
def test_step_response_is_analytic_butterworth_at_sample_points(quiet, h):
    # Quantization off so the response is visible; ZOH of a held step is exact, so the
    # only error is floating point in ~3000 matrix products: 1e-9 of the step size.
    p = dataclasses.replace(quiet, quantize=False)
    W1 = np.array([300.0, -200.0, 1500.0, 150.0, -100.0, 60.0])
    n = int(round(0.5 / h))
    st = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=h)[0]
    _, c = run(p, st, [W1] * n, h)
    t = h * np.arange(1, n + 1)  # reading k is at the end of step k
    step = raw_S_proc() @ W1
    expected = raw_bias_counts() + np.outer(butter2_step(t, 20.0), step)
    np.testing.assert_allclose(c, expected, rtol=0, atol=1e-9 * np.abs(step).max())
    # The response is not trivially the final value: the Butterworth overshoots by 4.3 %
    # (exp(-pi)) at t = pi / a = 25 ms; the samples nearest the peak show more than 3 %.
    assert (c[:, 2] - raw_bias_counts()[2]).max() / step[2] > 1.03


def test_rest_state_has_no_transient(quiet):
    # DESIGN 9: a run starts at rest; with the wrench held the readings do not move.
    p = dataclasses.replace(quiet, quantize=False)
    W0 = np.array([10.0, 20.0, 950.0, -35.0, 12.0, 3.0])
    st = SC.initial_state(p, SC.SensorInputs(W0), step_s=1.0 / 2900.0)[0]
    _, c = run(p, st, [W0] * 300, 1.0 / 2900.0)
    ref = raw_S_proc() @ W0 + raw_bias_counts()
    np.testing.assert_allclose(c, np.tile(ref, (300, 1)), rtol=0, atol=1e-9)


def test_quantization_rounds_the_unquantized_reading():
    # Same seed, same noise: the quantized reading is floor(real + 0.5) of the real one.
    p = SC.load_sensor_params()
    pr = dataclasses.replace(p, quantize=False)
    W = np.array([5.0, -3.0, 400.0, 1.0, 2.0, -0.5])
    _, cq = run(p, SC.initial_state(p, SC.SensorInputs(W), step_s=0.01)[0], [W] * 300, 0.01)
    _, cr = run(pr, SC.initial_state(pr, SC.SensorInputs(W), step_s=0.01)[0], [W] * 300, 0.01)
    assert np.all(cq == np.round(cq))
    assert not np.all(cr == np.round(cr))
    np.testing.assert_array_equal(cq, np.floor(cr + 0.5))
    assert np.abs(cq - cr).max() <= 0.5


def test_saturation_at_32767_counts(quiet):
    # Fz 8000 N reads 5.57 counts/N x 8000 = 44 600 counts > 32 767: clipped when on.
    W = np.array([0.0, 0.0, 8000.0, 0.0, 0.0, 0.0])
    ref = raw_S_proc() @ W + raw_bias_counts()
    assert ref[2] > 40000
    for quant in (True, False):
        p = dataclasses.replace(quiet, quantize=quant)
        _, c = run(p, SC.initial_state(p, SC.SensorInputs(W), step_s=0.01)[0], [W] * 3, 0.01)
        assert c[-1, 2] == 32767.0
        _, c = run(p, SC.initial_state(p, SC.SensorInputs(-W), step_s=0.01)[0], [-W] * 3, 0.01)
        assert c[-1, 2] == -32767.0
    p = dataclasses.replace(quiet, saturate=False, quantize=False)
    _, c = run(p, SC.initial_state(p, SC.SensorInputs(W), step_s=0.01)[0], [W] * 3, 0.01)
    np.testing.assert_allclose(c[-1], ref, rtol=1e-12)


def test_drift_has_24_hour_period_and_its_amplitude():
    # Drift on, noise off, steps of 60 s over 3 days: the filter settles within each step
    # (exp(-88.9 * 60) = 0), so reading k+1 is the drift held at t_k, exactly. Reference
    # from the file: K_ad A_i S_ii a_i sin(2 pi t / T + phi_i).
    p = SC.load_sensor_params(noise_enabled=False, drift_enabled=True, quantize=False)
    assert RAW["drift"]["period_s"] == pytest.approx(24 * 3600.0, rel=0.05)  # report 4.1.2
    h = 60.0
    n = 3 * 1440
    st = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=h)[0]
    _, c = run(p, st, [np.zeros(6)] * n, h)
    t_start = h * np.arange(n)
    amp = K_AD * np.array(RAW["amplifier"]["gain"]) * np.diag(raw_S_V()) * np.array(RAW["drift"]["amplitude"])
    T = RAW["drift"]["period_s"]
    expected = raw_bias_counts() + amp * np.sin(2 * np.pi * t_start[:, None] / T + np.array(RAW["drift"]["phase_rad"]))
    np.testing.assert_allclose(c, expected, rtol=0, atol=1e-9 * amp.max())
    # Period read off the data: spacing of upward zero crossings of the Fz drift.
    d = c[:, 2] - raw_bias_counts()[2]
    up = np.nonzero((d[:-1] < 0) & (d[1:] >= 0))[0]
    assert len(up) >= 2
    np.testing.assert_allclose(np.diff(up) * h, T, atol=h)
    # Off: no drift at all.
    q = dataclasses.replace(p, drift_enabled=False)
    _, c0 = run(q, SC.initial_state(q, SC.SensorInputs(np.zeros(6)), step_s=h)[0], [np.zeros(6)] * 50, h)
    np.testing.assert_allclose(c0, np.tile(raw_bias_counts(), (50, 1)), rtol=0, atol=1e-9)


def test_step_advances_its_state_in_place_and_time_is_k_times_h():
    # docs/CONVENTIONS.md: the sensor owns its state and step() advances it in place;
    # two states from one initial_state call are independent.
    p = SC.load_sensor_params()
    st = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=0.01)[0]
    twin = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=0.01)[0]
    x0 = st.x.copy()
    s1, o1 = SC.step(p, st, SC.SensorInputs(np.zeros(6)), 0.01)
    assert s1 is st and st.k == 1 and not np.array_equal(st.x, x0)
    np.testing.assert_array_equal(twin.x, x0)          # the twin did not move
    s2, o2 = SC.step(p, twin, SC.SensorInputs(np.zeros(6)), 0.01)
    np.testing.assert_array_equal(o1.adc, o2.adc)      # same seed, same first step
    np.testing.assert_array_equal(s1.x, s2.x)
    s = st
    for _ in range(999):
        s, _ = SC.step(p, s, SC.SensorInputs(np.zeros(6)), 0.01)
    assert s.time_s == 1000 * 0.01 and s.k == 1000
    # A new step size re-bases the clock at the current time (no accumulated sum).
    s, _ = SC.step(p, s, SC.SensorInputs(np.zeros(6)), 1.0 / 2900.0)
    assert s.time_s == pytest.approx(10.0 + 1.0 / 2900.0, abs=1e-15)
    assert s.k == 1 and s.disc.step_s == 1.0 / 2900.0


def test_round_off_variants_of_the_step_are_the_same_step():
    """A master hands h = t_{k+1} - t_k: for k / 2900 that is a dozen doubles a few ulps
    apart. They are one step (one discretization, the clock counts it); a step that
    differs by more than the tolerance is a new step."""
    p = SC.load_sensor_params(quantize=False)
    hs = [(k + 1) / 2900 - k / 2900 for k in range(2900 * 8)]
    assert len(set(hs)) > 5                            # the round-off the tolerance is for
    st = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=1 / 2900)[0]
    ref = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=1 / 2900)[0]
    disc = st.disc
    for k, h in enumerate(hs):
        st, a = SC.step(p, st, SC.SensorInputs(np.zeros(6)), h)
        ref, b = SC.step(p, ref, SC.SensorInputs(np.zeros(6)), 1 / 2900)
        if k < 50 or k % 997 == 0:
            np.testing.assert_array_equal(a.adc, b.adc)    # the same matrices: identical
    assert st.disc is disc and st.k == len(hs) and st.step_s == 1 / 2900
    assert st.time_s == pytest.approx(8.0, abs=1e-12)
    np.testing.assert_array_equal(st.x, ref.x)
    # Late in a long run the round-off of t_{k+1} - t_k exceeds STEP_RTOL * h; two ulps of
    # the end time still recognise it.
    k = 2900 * 3600 * 10
    h_late = (k + 1) / 2900 - k / 2900
    assert abs(h_late - 1 / 2900) > SC.STEP_RTOL / 2900
    late = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=1 / 2900, time_s=k / 2900)[0]
    late, _ = SC.step(p, late, SC.SensorInputs(np.zeros(6)), h_late)
    assert late.step_s == 1 / 2900 and late.k == 1
    # Beyond the tolerance: a new step, discretized for it.
    for h in (1 / 2900 * (1 + 3 * SC.STEP_RTOL), 344827e-9):   # libcosim's whole nanoseconds
        other = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=1 / 2900)[0]
        other, _ = SC.step(p, other, SC.SensorInputs(np.zeros(6)), h)
        assert other.disc.step_s == h and other.step_s == h and other.k == 1


def test_bad_inputs_are_refused():
    p = SC.load_sensor_params()
    st = SC.initial_state(p, SC.SensorInputs(np.zeros(6)), step_s=0.01)[0]
    with pytest.raises(ValueError, match="shape"):
        SC.step(p, st, SC.SensorInputs(np.zeros(5)), 0.01)
    with pytest.raises(ValueError, match="finite"):
        SC.step(p, st, SC.SensorInputs([np.nan] + [0.0] * 5), 0.01)
    with pytest.raises(ValueError, match="step"):
        SC.step(p, st, SC.SensorInputs(np.zeros(6)), 0.0)
