"""The closed VES loop of report 2.1-2.3 and 4.1-4.3: calibration, sensor noise, the
measured dynamic wrench, and the PUMA on the emulated base against its monolithic reference."""
from __future__ import annotations

import math

import numpy as np
import pytest

import master
from master.spec import ScenarioSpec
from components import filters
from components.controller.calibration import load_calibration
from components.sensor import core as sensor_core
from components.stewart.mounting import load_mounting
from conftest import ROOT, edit, load_analysis
from master.compare import read_results
from ves_cosim.regression import golden_path

SENSOR = sensor_core.load_sensor_params()


def test_calibration_reproduces_the_committed_file_and_finds_the_bias(tmp_path):
    text = (ROOT / "scenarios" / "calibration.toml").read_text()
    out = tmp_path / "calibration.toml"
    text = edit(text, '"calibration.output" = "calibration.toml"', f'"calibration.output" = "{out}"')
    scenario = tmp_path / "calibration_run.toml"
    scenario.write_text(text)
    master.simulate(scenario)
    new, committed = load_calibration(out), load_calibration(ROOT / "scenarios" / "data" / "calibration.toml")
    assert np.array_equal(new.bias_counts, committed.bias_counts)
    assert np.array_equal(new.std_counts, committed.std_counts)
    # the bias set in sensor.toml, in counts, against the calibrated mean: the samples are
    # correlated through the 2-pole 20 Hz Butterworth, rho(tau) = e^-a tau (cos a tau +
    # sin a tau) with a = w_c / sqrt 2, so the mean's standard error is std / sqrt(N_eff)
    n, T = new.samples, 0.01
    a = 2 * math.pi * 20.0 / math.sqrt(2)
    k = np.arange(1, n)
    rho = np.exp(-a * k * T) * (np.cos(a * k * T) + np.sin(a * k * T))
    n_eff = n / (1 + 2 * np.sum((1 - k / n) * rho))
    true_bias = sensor_core.bias_counts(SENSOR)
    error = np.abs(new.bias_counts - true_bias)
    assert np.all(error < 4 * new.std_counts / math.sqrt(n_eff)), (error, new.std_counts / math.sqrt(n_eff))
    assert 30 < n_eff < 60


def test_unloaded_sensor_noise_is_within_report_4_1_1():
    r = master.simulate(ROOT / "scenarios" / "sensor_noise.toml")
    peaks = [np.max(np.abs(r[f"controller.wrench.measured_S[{i}]"])) for i in range(1, 7)]
    assert peaks[0] < 1.0 and peaks[1] < 1.0 and peaks[2] < 3.0
    assert max(peaks[3:]) < 1.0
    assert min(peaks) > 0.1  # there is noise of the report's size, not silence


def _wrench_run(write_scenario, trajectory: str, q: list[float]):
    """Robot at rest at q on the VES, noise off, the true bias; record at the base rate."""
    bias = ", ".join(repr(float(b)) for b in sensor_core.bias_counts(SENSOR))
    text = (ROOT / "scenarios" / "puma_on_msd.toml").read_text()
    text = text[:text.index("[record]")]
    text = edit(edit(text, "stop = 8\n", "stop = 1\n"), 'mode = "admittance"', f'mode = "trajectory"\n{trajectory}')
    text = edit(text, '"calibration.file" = { path = "data/calibration.toml" }', f'"calibration.bias[1:6]" = [{bias}]')
    text = edit(text, '"joint.motion" = "quintic, hold, hold, hold, hold, hold"',
                f'"joint.motion" = "hold"\n"joint.initial[1:6]" = {q}')
    text = edit(text, '"joint.final[1]" = 0.5235987755982988   # 30 deg\n', "")
    text = edit(text, '[instances.sensor]\ncomponent = "sensor"\nstep = "1/2900"',
                '[instances.sensor]\ncomponent = "sensor"\nstep = "1/2900"\n'
                '[instances.sensor.parameters]\n"noise.enabled" = false')
    text += ('[record]\nvariables = ["robot.wrench.sensor[1:6]", "robot.wrench.static[1:6]", '
             '"controller.wrench.dynamic[1:6]", "controller.command.pose[1:6]", "actuators.platform.pose[1:6]"]\n')
    return master.simulate(write_scenario(text))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["static pose", "z sine"])
def test_dynamic_wrench_equals_the_robot_s_within_the_quantization_bound(write_scenario, case):
    if case == "static pose":
        r = _wrench_run(write_scenario, "", [0.3, -0.6, 0.9, 0.2, -0.4, 0.5])
    else:
        r = _wrench_run(write_scenario, '"trajectory.sine.amplitude[3]" = 0.05\n"trajectory.sine.frequency[3]" = 1.0',
                        [0.0, -1.2, 1.5, 0.0, 0.0, 0.0])
    d = np.column_stack([r[f"robot.wrench.sensor[{i}]"] - r[f"robot.wrench.static[{i}]"] for i in range(1, 7)])
    # the sensor filters what the robot published at each tick (held over the tick); its
    # reading published at t_k reflects the inputs up to t_{k-1} (filter_step's output)
    filt = sensor_core.sensor_filter(SENSOR, 1 / 2900)
    x = filters.rest_state(filt, d[0])
    y = np.empty_like(d)
    for k in range(len(d)):
        x, y[k] = filters.filter_step(filt, x, d[k])
    # to the controller's frame: about the {P} origin, in {I} (command pose: no rotation here)
    m = load_mounting()
    F = y[:, :3] @ m.R_PS.T
    M = y[:, 3:] @ m.R_PS.T + np.cross(m.sensor_origin_P, F)
    ref = np.hstack([F, M])
    # the controller's output at t_{n+1} is computed from the counts it sampled at t_n
    n = np.arange(0, len(d) - 29, 29)
    ctrl = np.column_stack([r[f"controller.wrench.dynamic[{i}]"] for i in range(1, 7)])[n + 29]
    bound = np.sum(np.abs(sensor_core.c_proc(SENSOR)), axis=1)  # one count per channel, mapped
    assert np.all(np.max(np.abs(ctrl - ref[n]), axis=0) <= bound), (np.max(np.abs(ctrl - ref[n]), axis=0), bound)
    if case == "z sine":
        assert np.max(np.abs(ref[:, 2])) > 20 * bound[2]  # a real dynamic wrench was measured


@pytest.mark.slow
def test_puma_on_the_emulated_base_follows_the_monolithic_reference():
    analysis = load_analysis("puma_on_msd")
    golden = read_results(golden_path(ROOT / "scenarios" / "puma_on_msd.toml"))
    ref = analysis.reference(rtol=1e-9)
    results = {n: v for n, v in golden.columns.items()}
    rows = {name: (peak, dc) for name, peak, dc, _ in analysis.compare(results, ref)}
    home = np.array([0, 0, 1.0, 0, 0, 0])
    for i, name in ((0, "x"), (4, "beta")):      # the axes the turning arm drives hardest
        cmd = results[f"controller.command.pose[{i + 1}]"][:len(ref.time)] - home[i]
        assert np.corrcoef(cmd, ref.x[:, i])[0, 1] > 0.9
        peak, dc = rows[name]
        assert dc < 0.4 * peak      # sampling, filters and actuator lag: see README


@pytest.mark.slow
def test_with_the_plates_compensated_the_admittance_run_follows_the_free_response(tmp_path):
    """Table 4.1's mass-spring-damper released from its offset (report 4.2.2), gravity off,
    the plates' inertia compensated (controller/emulation.py): the commanded pose follows
    the closed-form free response within 2 % of the initial offset in every coordinate
    (without compensation it departs by 3.5-5 % in x, y, z)."""
    from components.controller import admittance
    spec = ScenarioSpec.from_file(ROOT / "scenarios" / "admittance_msd.toml").with_overrides({
        "simulation.stop": 4, "controller.gravity": False, "controller.compensate.plates": True,
        "robot.gravity": False})
    path = spec.moved(tmp_path / "plates_compensated.toml").write(tmp_path / "plates_compensated.toml")
    r = master.simulate(path)
    m = admittance.DEFAULT_MODEL
    M, C, K = np.diag(m.M), np.diag(m.C), np.diag(m.K)
    wn, z = np.sqrt(K / M), C / (2 * np.sqrt(K * M))
    wd = wn * np.sqrt(1 - z**2)
    x0 = np.array([0.05] * 3 + [np.radians(3.0)] * 3)
    t = r["time"][:, None]
    free = x0 * np.exp(-z * wn * t) * (np.cos(wd * t) + z / np.sqrt(1 - z**2) * np.sin(wd * t))
    cmd = np.column_stack([r[f"controller.command.pose[{i}]"] for i in range(1, 7)]) - np.array([0, 0, 1.0, 0, 0, 0])
    error = np.abs(cmd - free).max(axis=0) / x0
    assert np.all(error < 0.02), error
