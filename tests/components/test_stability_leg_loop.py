"""The linear leg loop against the servo core it linearises (small-signal responses)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from components.actuators import servo as sv
from components.stability.leg_loop import SWITCHING, bandwidth_hz, leg_loop
from components.stewart.geometry import load_geometry

GEOM = load_geometry()
LINEAR = dict(quantize_transducer=False, quantize_da=False, quantize_command=False)


def _params(**kw) -> sv.ServoParams:
    return sv.ServoParams.from_geometry(GEOM, **{**LINEAR, **kw})


def _core_run(params, c0_counts, commands_counts):
    """Deviations of L, v_fk, a_fk from rest at c0, ticks 1..N, from the servo core."""
    state = sv.rest_state(params, np.full(6, c0_counts))
    L0 = state.length[0]
    rows = []
    for c in commands_counts:
        state, out = sv.servo_step(params, state, np.full(6, c))
        rows.append((out.length[0] - L0, out.velocity_fk[0], out.acceleration_fk[0]))
    return np.array(rows)


def _mid(params):
    return float(np.floor((0.5 * (params.leg_min_m + params.leg_max_m) - params.leg_offset_m)
                          * params.counts_per_m))


SETUPS = {
    "report defaults (filters 1-3)": {},
    "no filters": dict(filters=()),
    "filters 2 and 3 on the reference": dict(filters=(sv.FilterSpec("reference", 3, 30.0),
                                                      sv.FilterSpec("reference", 3, 30.0))),
    "Kd on": dict(kd=2000.0),
    "one sample, no skip": dict(samples_averaged=1, samples_per_update=1),
}


@pytest.mark.parametrize("setup", list(SETUPS))
def test_the_linear_loop_is_the_core_with_one_valve_gain(setup):
    # with both valve gains equal and quantization off the core is linear: the model must
    # reproduce it tick by tick for any command (here random steps of up to 40 counts)
    base = _params(**SETUPS[setup])
    p = dataclasses.replace(base, valve_gain_retract_m_s_per_mA=base.valve_gain_extend_m_s_per_mA)
    model = leg_loop(p, "extend")
    rng = np.random.default_rng(3)
    c0 = _mid(p)
    dc = np.repeat(rng.uniform(-40, 40, 40), 29)          # 100 Hz staircase, counts
    core = _core_run(p, c0, c0 + dc)
    lin = model.simulate(np.zeros(model.n), dc / p.counts_per_m)
    scale = np.max(np.abs(core), axis=0)
    for j, key in enumerate(("length", "velocity", "acceleration")):
        np.testing.assert_allclose(lin[key], core[:, j], rtol=0, atol=1e-9 * scale[j])


@pytest.mark.parametrize("direction,sign", [("extend", 1.0), ("retract", -1.0)])
def test_each_gain_is_the_core_while_the_valve_current_keeps_its_sign(direction, sign):
    # the report's two gains (1.18, 0.77 in/s/mA): a step one way keeps the current one-signed
    # (the loop is overdamped, filter 1 smooths the step), so the core runs on one gain
    p = _params()
    model = leg_loop(p, direction)
    c0 = _mid(p)
    n = 900
    core = _core_run(p, c0, np.full(n, c0 + sign * 30.0))
    lin = model.simulate(np.zeros(model.n), np.full(n, sign * 30.0 / p.counts_per_m))
    np.testing.assert_allclose(lin["length"], core[:, 0], rtol=0, atol=1e-9 * np.max(np.abs(core[:, 0])))
    # the other gain would be far off: the model is the direction's, not an average
    other = leg_loop(p, "retract" if direction == "extend" else "extend")
    far = other.simulate(np.zeros(model.n), np.full(n, sign * 30.0 / p.counts_per_m))["length"]
    assert np.max(np.abs(far - core[:, 0])) > 0.05 * np.max(np.abs(core[:, 0]))


def test_the_loop_gains_are_the_reports():
    p = _params()
    assert leg_loop(p, "extend").gain_per_s == pytest.approx(17.4, abs=0.05)
    assert leg_loop(p, "retract").gain_per_s == pytest.approx(11.3, abs=0.05)


def test_the_rest_state_is_the_cores_rest():
    p = _params()
    model = leg_loop(p, "extend")
    x = model.rest_state(0.01)
    assert x[model.index("L")] == pytest.approx(0.01, rel=1e-12)
    for name in ("v", "w", "S", "Pv", "Pa"):
        assert abs(x[model.index(name)]) < 1e-14
    # and a fixed point of the PD cycle (the sample sum S changes within it)
    y = x
    for ph in range(model.period):
        y = model.A[ph] @ y + model.B[ph] * 0.01
    np.testing.assert_allclose(y, x, rtol=1e-12, atol=1e-15)


def test_bad_direction_is_refused():
    with pytest.raises(ValueError, match="valve gain analysed"):
        leg_loop(_params(), "sideways")


def test_the_switching_valve_is_the_servo_with_the_mean_of_its_gains():
    # the describing function of the gain switching with the current's sign: the servo's
    # own loop with both valve gains set to their mean, built through the held path
    p = _params()
    mean = 0.5 * (p.valve_gain_extend_m_s_per_mA + p.valve_gain_retract_m_s_per_mA)
    held = leg_loop(dataclasses.replace(p, valve_gain_extend_m_s_per_mA=mean, valve_gain_retract_m_s_per_mA=mean),
                    "extend")
    switching = leg_loop(p, SWITCHING)
    np.testing.assert_allclose(switching.A, held.A, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(switching.B, held.B, rtol=1e-14, atol=1e-16)
    lo, hi = sorted(leg_loop(p, d).gain_per_s for d in ("extend", "retract"))
    assert lo < switching.gain_per_s < hi


@pytest.mark.parametrize("kp", [8500.0, 4250.0])
@pytest.mark.parametrize("direction", ["extend", "retract"])
def test_the_bandwidth_of_the_linear_leg_is_the_measured_one(kp, direction):
    """The -3 dB frequency of the lifted linear leg loop against analysis/leg_bandwidth.py's
    measurement from a small step of the nonlinear servo (both with filter 1 on the
    reference, the default placement): within 1 %."""
    from conftest import load_analysis
    lb = load_analysis("leg_bandwidth")
    params = sv.ServoParams.from_geometry(load_geometry(), kp=kp)
    computed = bandwidth_hz(leg_loop(params, direction))
    assert computed == pytest.approx(lb.measure_bandwidth(params, direction), rel=0.01)
