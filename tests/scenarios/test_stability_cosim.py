"""The linear model of the whole VES loop against the co-simulation it linearises.

With quantization, the sensor's noise and saturation off, the controller's bias equal to
the sensor's and both valve gains set to one value, the co-simulated loop is the linear
model's system up to the kinematics' curvature: the model must reproduce it sample by
sample, and its stability boundary. The co-simulation as committed (quantization, noise,
the valve gain switching with the current) is then compared where it can be: the
frequency of the mode that grows."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import master
from components.stability.envelope import envelope_growth
from components.stability.leg_loop import SWITCHING
from components.stability.ves_loop import LoopModel
from master.errors import StopConditionMet
from ves_cosim.stability import loop_parameters
from ves_cosim.stability_points import rigid_mass_scenario

pytestmark = pytest.mark.slow

EXTEND = 1.18 * 0.0254          # m/s per mA: the report's extending valve gain
OFFSET = (0.0005, 0.0003, 0.001, 0.001, 0.0, 0.0005)
#: The committed loop's critical m1/m on table 4.1's base (README "Results": the sweep and the script)
COSIMULATION_BRACKET = (1.499, 1.517)


def _run(path):
    try:
        return master.simulate(path), False
    except StopConditionMet as exc:
        return exc.results, True


def _model(path, direction="extend"):
    params, _ = loop_parameters(master.load(path))
    return params, LoopModel(params).loop(direction)


def _pose(r):
    return np.column_stack([r[f"controller.command.pose[{i}]"] for i in range(1, 7)])


@pytest.mark.parametrize("mass_ratio,gravity", [(1.2, False), (0.5, True)])
def test_the_linear_model_is_the_linearised_cosimulation(tmp_path, mass_ratio, gravity):
    path = rigid_mass_scenario(mass_ratio, gravity=gravity, linear=True, valve_gain=EXTEND, offset=OFFSET,
                               stop=3.0, folder=tmp_path)
    r, tripped = _run(path)
    assert not tripped
    params, loop = _model(path)
    sim = loop.simulate(loop.initial_state(params.controller.admittance_x0), len(r) - 1)
    got = _pose(r) - params.geometry.home_pose
    # the kinematics' curvature over 1 mm of a 1.2 m leg is 1e-3 relative at most; the
    # model's delays, filters and phases wrong by one tick would show at 1e-2 and more
    for i in range(6):
        scale = max(np.max(np.abs(got[:, i])), 1e-4)
        assert np.max(np.abs(sim[:, i] - got[:, i])) < 1e-3 * scale, f"pose[{i + 1}]"


def test_the_boundary_of_the_linearised_loop_is_the_models(tmp_path):
    def radius(m):
        return _model(rigid_mass_scenario(m, linear=True, valve_gain=EXTEND, folder=tmp_path / f"{m:.5f}"))[1] \
            .spectral_radius() - 1.0

    critical = brentq(radius, 1.0, 2.0, xtol=1e-3)
    for side, expected in ((0.95, "decaying"), (1.05, "growing")):
        path = rigid_mass_scenario(side * critical, linear=True, valve_gain=EXTEND, stop=12.0,
                                   folder=tmp_path / f"run_{side}")
        r, tripped = _run(path)
        assert not tripped
        # the loop's mode near 2.6 Hz, under the base's decaying 0.26-0.45 Hz release
        g = envelope_growth(r["time"], r["controller.command.pose[3]"], band_hz=(1.5, 4.5), settle_s=2.0)
        assert g.kind == expected, (side, critical, g.rate_per_s)


def test_the_mode_that_grows_in_the_committed_loop_has_the_models_frequency(tmp_path):
    # m1/m = 2.5 on table 4.1 as the hardware runs it (quantization, noise, the valve gain
    # switching with the current): it grows until the velocity check trips
    path = rigid_mass_scenario(2.5, stop=6.0, folder=tmp_path)
    r, tripped = _run(path)
    assert tripped
    t, z = r["time"], r["controller.command.pose[3]"]
    late = t > t[-1] - 1.5
    y = z[late] - np.mean(z[late])
    spectrum = np.abs(np.fft.rfft(y * np.hanning(y.size), 8192))
    freqs = np.fft.rfftfreq(8192, d=float(t[1] - t[0]))
    band = (freqs > 1.0) & (freqs < 10.0)
    observed = float(freqs[band][np.argmax(spectrum[band])])
    _, loop = _model(path, SWITCHING)          # the verdict's valve
    predicted = loop.least_stable().frequency_hz
    assert loop.least_stable().growth_per_s > 0.0
    assert predicted == pytest.approx(observed, rel=0.10)


def test_the_verdicts_critical_mass_ratio_is_the_cosimulations(tmp_path):
    # table 4.1's base with gravity off: the committed loop decays at m1/m = 1.500 and grows
    # at 1.5125 (sweeps/critical_mass.toml, 16 s runs; analysis/critical_mass.py: 1.499-1.517)
    params, _ = loop_parameters(master.load(rigid_mass_scenario(1.0, folder=tmp_path)))
    critical = LoopModel(params).critical_scale(SWITCHING, rel_tol=1e-4)     # x m1/m = 1.0
    low, high = COSIMULATION_BRACKET
    assert 0.95 * low <= critical <= 1.05 * high, critical


#: The compensations of the legs' lag on top of the robot's (components/controller/lead.py): the
#: model of the legs at the one valve gain the linearised actuators get, so the lead and the
#: estimate are linear too.
COMPENSATED = {"controller.compensate.robot": True, "controller.compensate.lead": True,
               "controller.compensate.predict": True}


@pytest.mark.parametrize("compensations", [{}, COMPENSATED], ids=["as committed", "lag compensated"])
def test_the_linear_model_is_the_linearised_srms_emulation(tmp_path, compensations):
    # the unberth configuration under the DOSS on Earth as committed (modal admittance at
    # {P}, gravity, the plates compensated through the felt-acceleration estimate), held at
    # its start pose and released along its first mode, linearised as above; and the same with
    # the robot in the modal mass, the leg commands pre-shaped and the wrenches rotated with the
    # predicted pose: the controller FMU's lead, its estimate and its prediction are the model's
    from components.actuators.servo import ServoParams, loop_gain_per_s
    from components.sensor import core as sc
    from components.stewart.geometry import load_geometry
    from master.spec import ScenarioSpec
    from ves_cosim.paths import SCENARIO_DIR
    src = SCENARIO_DIR / "srms_unberth_doss_ves.toml"
    spec = ScenarioSpec.from_file(src)
    if compensations:
        gain = loop_gain_per_s(ServoParams.from_geometry(load_geometry(), valve_gain_extend_m_s_per_mA=EXTEND),
                               "extend")
        spec = spec.with_overrides({**compensations, "controller.compensate.leg_model.loop_gain_extend": gain,
                                    "controller.compensate.leg_model.loop_gain_retract": gain})
    params, _ = loop_parameters(master.load(spec.write(tmp_path / "variant.toml")))
    Phi = params.controller.admittance.Phi
    x0 = Phi[:, 0] * (0.002 / np.max(np.abs(Phi[:3, 0])))
    path = spec.with_overrides({
        "controller.initial.offset[1:6]": [float(v) for v in x0], "controller.round_commands": False,
        "controller.calibration.bias[1:6]": [float(v) for v in sc.bias_counts(sc.load_sensor_params())],
        "controller.calibration.file": None, "robot.joint.motion": "hold",
        "actuators.quantize.transducer": False, "actuators.quantize.da": False, "actuators.quantize.command": False,
        "actuators.valve.gain_retract": EXTEND, "sensor.noise.enabled": False, "sensor.quantize": False,
        "sensor.saturate": False, "simulation.stop": 3.0,
    }, name="srms_linear").write(tmp_path / "srms_linear.toml")
    r, tripped = _run(path)
    assert not tripped
    params, loop = _model(path)
    assert (params.controller.lead is not None) == bool(compensations)
    sim = loop.simulate(loop.initial_state(params.controller.admittance_x0), len(r) - 1)
    got = _pose(r) - params.geometry.home_pose
    for i in range(6):
        scale = max(np.max(np.abs(got[:, i])), 1e-4)
        assert np.max(np.abs(sim[:, i] - got[:, i])) < 1e-3 * scale, f"pose[{i + 1}]"
