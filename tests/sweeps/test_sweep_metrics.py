"""The metrics against signals whose answers are known in closed form."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ves_cosim.sweep.metrics import Metric, Signals, compute

T = np.arange(0.0, 20.0, 0.01)


def _signals(**columns):
    return Signals({"time": T, **columns})


def test_peak_rms_mean_final_of_a_sine_on_an_offset():
    y = 0.5 + 2.0 * np.sin(2 * np.pi * 1.0 * T)      # whole periods: the mean is the offset
    s = _signals(**{"m.y": y, "m.w[1]": -3.0 * np.ones_like(T), "m.w[2]": np.ones_like(T)})
    assert compute(Metric("p", "peak", ("m.y",)), s)["p"] == pytest.approx(2.5, rel=1e-4)
    assert compute(Metric("r", "rms", ("m.y",)), s)["r"] == pytest.approx(math.sqrt(0.25 + 2.0), rel=1e-9)
    assert compute(Metric("a", "mean", ("m.y",)), s)["a"] == pytest.approx(0.5, abs=1e-9)
    assert compute(Metric("f", "final", ("m.y",)), s)["f"] == y[-1]
    assert compute(Metric("mn", "min", ("m.y",)), s)["mn"] == pytest.approx(-1.5, rel=1e-4)
    # over a range, the largest magnitude of any element
    assert compute(Metric("p", "peak", ("m.w[1:2]",)), s)["p"] == 3.0
    assert compute(Metric("x", "max", ("m.w",)), s)["x"] == 1.0
    # only the samples from after_s on
    late = 0.5 + np.where(T >= 10.0, 0.1, 2.0) * np.sin(2 * np.pi * T)
    assert compute(Metric("p", "peak", ("m.y",), after_s=10.0), _signals(**{"m.y": late}))["p"] == \
        pytest.approx(0.6, rel=1e-4)


def test_growth_rate_of_an_exponentially_growing_and_a_decaying_mode():
    grow = 1e-3 * np.exp(0.3 * T) * np.sin(2 * np.pi * 2.5 * T)
    decay = 1e-2 * np.exp(-0.2 * T) * np.sin(2 * np.pi * 3.0 * T)
    s = _signals(**{"m.g": grow, "m.d": decay})
    m = Metric("mode", "growth", ("m.g", "m.d"), options={"band_hz": [1.5, 4.5], "settle_s": 2.0})
    out = compute(m, s)
    assert out["mode"] == pytest.approx(0.3, abs=0.02)      # the larger of the two rates
    assert out["mode.class"] == "growing" and out["mode.growing"] is True
    only_decay = compute(Metric("mode", "growth", ("m.d",), options={"band_hz": [1.5, 4.5], "settle_s": 2.0}), s)
    assert only_decay["mode"] == pytest.approx(-0.2, abs=0.02)
    assert only_decay["mode.class"] == "decaying" and only_decay["mode.growing"] is False
    # a run a stop condition ended counts as growing, whatever the fit says
    tripped = compute(Metric("mode", "growth", ("m.d",), options={"band_hz": [1.5, 4.5]}), s, tripped=True)
    assert tripped["mode.class"] == "tripped" and tripped["mode.growing"] is True
    # too short to fit and tripped: an infinite rate, as analysis/critical_mass.py counts it
    short = Signals({"time": T[:50], "m.d": decay[:50]})
    assert compute(Metric("mode", "growth", ("m.d",), options={"band_hz": [1.5, 4.5]}), short, tripped=True)["mode"] \
        == math.inf


def test_difference_against_a_reference_on_another_time_grid():
    y = np.sin(T)
    ref_t = np.arange(0.0, 15.0, 0.003)
    ref = Signals({"time": ref_t, "r.y": np.sin(ref_t) + 0.01 * np.cos(3 * ref_t)})
    s = _signals(**{"m.y": y})
    peak = compute(Metric("d", "difference", ("m.y",), options={"reference_variables": ["r.y"]}), s, reference=ref)
    # over the times both cover, 0..15 s: |0.01 cos 3t| peaks at 0.01 (interpolation error ~1e-5)
    assert peak["d"] == pytest.approx(0.01, rel=2e-3)
    rms = compute(Metric("d", "difference", ("m.y",), options={"reference_variables": ["r.y"], "of": "rms"}), s,
                  reference=ref)
    assert rms["d"] == pytest.approx(0.01 / math.sqrt(2), rel=1e-2)
    with pytest.raises(ValueError, match="does not record"):
        compute(Metric("d", "difference", ("m.y",)), s, reference=ref)


def test_a_variable_not_recorded_is_a_clear_error():
    with pytest.raises(ValueError, match="'m.z' is not recorded"):
        compute(Metric("p", "peak", ("m.z",)), _signals(**{"m.y": T}))


def test_peak_and_rms_of_a_vector_norm_are_its_magnitude_not_its_largest_coordinate():
    """A point on a circle of radius 2 in x-y, 1 along z: |r| = sqrt(5) at every instant,
    while each coordinate alone peaks at 2."""
    phase = 2 * np.pi * 0.5 * T
    s = _signals(**{"e.p[1]": 2 * np.cos(phase), "e.p[2]": 2 * np.sin(phase), "e.p[3]": np.ones_like(T)})
    assert compute(Metric("p", "peak", ("e.p[1:3]",), options={"norm": True}), s)["p"] == \
        pytest.approx(math.sqrt(5.0), rel=1e-12)
    assert compute(Metric("r", "rms", ("e.p[1:3]",), options={"norm": True}), s)["r"] == \
        pytest.approx(math.sqrt(5.0), rel=1e-12)
    assert compute(Metric("p", "peak", ("e.p[1:3]",)), s)["p"] == pytest.approx(2.0, rel=1e-6)


def test_stability_columns_come_from_the_prediction_and_say_when_there_is_none():
    from ves_cosim.sweep.metrics import stability_columns
    metric = Metric("st", "stability", ())
    assert metric.columns() == ["st", "st.verdict", "st.frequency_hz", "st.critical_scale"]
    got = stability_columns(metric, {"status": "unstable", "growth_per_s": 0.4, "frequency_hz": 2.7,
                                     "critical_scale": 0.8})
    assert got == {"st": 0.4, "st.verdict": "unstable", "st.frequency_hz": 2.7, "st.critical_scale": 0.8}
    na = stability_columns(metric, {"status": "not applicable", "growth_per_s": None, "frequency_hz": None,
                                    "critical_scale": None})
    assert na["st.verdict"] == "not applicable" and math.isnan(na["st"])
    assert stability_columns(metric, None)["st.verdict"] == "no scenario"


def _emulation(amplitude=1.0, damping=0.015, frequency=0.3, rotation=2e-3):
    """A 2 s turn (robot.q moving until 2 s), then a residual vibration: y and rz of the end
    effector, as the direct simulation's ee.pose and as a VES's commanded platform pose
    (home + the same motion; a rotation about z leaves the flange, on the z axis, in place)."""
    t = np.arange(0.0, 30.0, 0.01)
    w = 2 * np.pi * frequency
    after = np.clip(t - 2.0, 0.0, None)
    y = np.where(t < 2.0, 0.01 * t, 0.02 + amplitude * 0.02 * np.exp(-damping * w * after) * np.sin(w * after))
    q = np.clip(t / 2.0, 0.0, 1.0)
    zeros = np.zeros_like(t)
    pose = {f"p[{i}]": v for i, v in enumerate((zeros, y, zeros + 1.0, zeros, zeros, rotation / 0.02 * y), 1)}
    ee = {f"ee[{i}]": v for i, v in enumerate((zeros, y, zeros, zeros, zeros, rotation / 0.02 * y), 1)}
    return t, pose, ee, q


def test_fidelity_of_a_run_that_is_its_reference_meets_the_goal_and_a_damped_one_misses_it():
    t, pose, ee, q = _emulation()
    metric = Metric("fid", "fidelity", ("p",), options={"reference_variables": ["ee"], "still": ["q"]})
    reference = Signals({"time": t, **ee})
    same = compute(metric, Signals({"time": t, **pose, "q": q}), reference=reference)
    assert same["fid"] == pytest.approx(1.0, abs=1e-12) and same["fid.correlation"] == pytest.approx(1.0, abs=1e-12)
    assert abs(same["fid.frequency_error"]) < 1e-6 and abs(same["fid.damping_error"]) < 1e-4
    assert same["fid.faithful"] is True
    assert same["fid.translation"] == pytest.approx(1.0, abs=1e-12)
    # the VES damping the residual four times as much, at 80 % of the amplitude
    _, damped, _, _ = _emulation(amplitude=0.8, damping=0.06)
    got = compute(metric, Signals({"time": t, **damped, "q": q}), reference=reference)
    assert got["fid.damping_error"] == pytest.approx(3.0, rel=0.05)
    assert abs(got["fid.frequency_error"]) < 0.005
    assert 0.75 < got["fid"] < 0.95 and got["fid.faithful"] is False
    assert 0.75 < got["fid.translation"] < 0.95 and got["fid.translation_correlation"] < 1.0


def test_the_motion_ends_when_the_still_variables_stop_changing():
    from ves_cosim.sweep.fidelity import motion_end
    t = np.arange(0.0, 10.0, 0.01)
    assert motion_end(t, [np.clip(t, 0.0, 3.0), np.zeros_like(t)]) == pytest.approx(3.0)
    assert motion_end(t, [np.zeros_like(t)]) == 0.0
