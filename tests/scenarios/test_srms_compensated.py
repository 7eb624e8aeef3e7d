"""The faithful emulator (docs/compensation.md): the eight report 4.3 cases with the legs'
lag compensated (``scenarios/srms_<case>_ves_compensated.toml``) against the direct
simulation, held to the goal, each predicted stable; and a deliberately over-tuned
compensation, predicted unstable, refused by ``run --strict`` and growing when run.

The goal (the comparison's definitions, ves_cosim/srms_comparison.py): peak ratio within
0.9-1.1 and correlation at least 0.95 over the significant coordinates (translation and
rotation), the residual's fitted frequency within 2 % and damping ratio within 30 % of the
direct simulation's. The DOSS cases run with the sensor's noise as on the hardware, the
PUMA 560 cases without it. It supersedes test_srms_fidelity.py's looser goal (0.8-1.25,
0.9) for these scenarios; the VES runs are read from their goldens, the direct simulation
runs (about 20 s a case).
"""
from __future__ import annotations

import numpy as np
import pytest

import master
from master.errors import StopConditionMet
from master.spec import ScenarioSpec
from components.stability.envelope import envelope_growth
from ves_cosim import srms_comparison as sc
from ves_cosim.cli import main
from ves_cosim.stability import predict

pytestmark = pytest.mark.slow

CASES = ("unberth_doss", "low_hover_doss", "deploy_doss", "capture_doss",
         "unberth_puma560", "low_hover_puma560", "deploy_puma560", "capture_puma560")
# the goal of a faithful emulator, as the comparison states it
PEAK_RATIO, CORRELATION = sc.PEAK_RATIO_GOAL, sc.CORRELATION_GOAL
FREQUENCY_RTOL, DAMPING_RTOL = sc.FREQUENCY_GOAL, sc.DAMPING_GOAL

#: cases out of reach after the tuning, with what limits them (docs/compensation.md, sections 3 and 6)
OUT_OF_REACH: dict[str, str] = {
    "unberth_puma560": "the residual damping 0.0367 against the direct 0.0169 (+117 %), correlations 0.905, "
                       "0.914 and frequency +3.0 % with the lead adapted at 0.8 (peaks 1.04, 0.96 meet the "
                       "goal): a 0.79 Hz component below one leg transducer count grows over the residual "
                       "(with the quantization off it decays); the fixed lead gave +44 %, and more of it lost "
                       "the loop (predicted unstable at gain_scale 0.78)",
    "low_hover_puma560": "quantization: correlation 0.92 and frequency +2.9 % (damping 0.042 against 0.017) with "
                         "the lead adapted; with the legs', D/A and command quantization off the fixed lead's "
                         "run gives 0.993, +0.8 %",
    "deploy_puma560": "damping 0.0222 against 0.0167 (+33 %) with the lead adapted (peaks 1.10, 1.09, "
                      "correlation 0.992, frequency +1.7 % meet the goal): the PUMA 560's sub-millimetre motion "
                      "is a few transducer counts, and its peaks and damping swing with the tuning (the fixed "
                      "lead: peaks 1.11, damping +7 %)",
}


def _param(case):
    why = OUT_OF_REACH.get(case)
    return pytest.param(case, marks=[pytest.mark.xfail(reason=why, strict=True)] if why else [], id=case)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_the_compensated_ves_moves_as_the_arm_would(case):
    row = sc.figures(sc.simulate(case, variant="compensated"))
    for kind, ratio, corr in zip(("translation", "rotation"), row.peak_ratio, row.correlation):
        assert PEAK_RATIO[0] <= ratio <= PEAK_RATIO[1], (case, kind, "peak ratio", ratio)
        assert corr >= CORRELATION, (case, kind, "correlation", corr)
    f, z = row.frequency_hz, row.damping
    assert f["ves"] == pytest.approx(f["direct"], rel=FREQUENCY_RTOL), (case, "frequency", f)
    assert z["ves"] == pytest.approx(z["direct"], rel=DAMPING_RTOL), (case, "damping", z)


@pytest.mark.parametrize("case", CASES)
def test_every_compensated_case_is_predicted_stable_with_a_margin(case):
    prediction = predict(master.load(sc.ves_path(case, variant="compensated")))
    assert prediction.status == "stable", str(prediction)
    assert prediction.verdict.growth_per_s < 0
    # the margin (the payload scale at which the loop is lost, found apart from the
    # verdict) agrees with it: beyond the payload the case carries
    assert prediction.critical_scale > 1.0, str(prediction)


#: over-tuned: the lead's and the estimate's model of the legs three times too slow, so the
#: commands lead by about three times the legs' lag (docs/compensation.md section 4); the lead
#: fixed, since adapted it would take the model for a prior and identify the legs (within its
#: band of 0.5-2 x that prior)
OVER_TUNED = {"instances.controller.parameters.compensate.leg_model.gain_scale": 0.3,
              "instances.controller.parameters.compensate.lead.adapt": False, "simulation.stop": 4.0}


def test_an_over_tuned_compensation_is_predicted_unstable_refused_and_grows(tmp_path, capsys):
    spec = ScenarioSpec.from_file(sc.ves_path("unberth_doss", variant="compensated"))
    path = spec.with_overrides(OVER_TUNED, name="over_tuned").write(tmp_path / "over_tuned.toml")
    assert main(["stability", str(path)]) == 6
    assert "verdict: UNSTABLE" in capsys.readouterr().out
    prediction = predict(master.load(path))
    assert prediction.verdict.growth_per_s > 1.0
    # the committed tuning is stable: the over-tuning is what loses the loop
    assert predict(master.load(sc.ves_path("unberth_doss", variant="compensated"))).status == "stable"
    refused = tmp_path / "strict"
    assert main(["run", str(path), "--strict", "--out", str(refused), "-q", "--no-plots"]) == 6
    assert "refused (--strict" in capsys.readouterr().err
    assert not refused.exists()
    # run anyway: the oscillation at the predicted mode grows until the leg-speed check trips
    try:
        master.simulate(path)
        pytest.fail("the over-tuned emulation ran to its end")
    except StopConditionMet as exc:
        r = exc.results
    assert r["controller.safety.code"][-1] == 1          # velocity
    f = prediction.verdict.frequency_hz
    band = (0.75 * f, 1.25 * f)
    for i in (2, 3):
        g = envelope_growth(r["time"], r[f"controller.command.pose[{i}]"], band_hz=band, window_s=0.25,
                            settle_s=0.1, tripped=True)
        assert g.kind == "tripped" and g.rate_per_s > 1.0, (i, g.rate_per_s)
        assert g.envelope[-2:].max() > 10 * g.envelope[:2].min(), (i, g.envelope)


#: the robustness the tuning leaves (README 4.3, docs/compensation.md sections 5 and 6): the
#: points of the sweep's grid (model gain over the tuned one, model delay [s]) predicted
#: unstable. With the lead adapted (the committed scenarios) the grid moves the identifier's
#: prior, which it forgets: the loop is analysed where the lead, the estimate and the
#: prediction converge, on the legs' own gains, and every case stands the whole grid (with a
#: fixed lead five cases did not stand a model 20 % slower and 10 ms later, docs section 6).
UNSTABLE_POINTS = {case: set() for case in CASES}


@pytest.mark.study
@pytest.mark.parametrize("case", CASES)
def test_the_compensations_robustness_to_a_wrong_model_of_the_legs(case):
    # the grid of the case's own sweep, sweeps/compensation_robustness_<case>.toml (the
    # model's gains x0.8-1.2 of the tuned ones, its delay -10 to +10 ms)
    import tomllib
    from conftest import ROOT
    from ves_cosim.sweep import read_sweep
    path = sc.ves_path(case, variant="compensated")
    tuned = tomllib.loads(path.read_text())["instances"]["controller"]["parameters"]["compensate.leg_model.gain_scale"]
    spec = ScenarioSpec.from_file(path)
    unstable = set()
    for point in read_sweep(ROOT / "sweeps" / f"compensation_robustness_{case}.toml").points():
        gain, delay = point.columns["model_gain"], point.columns["controller.compensate.leg_model.delay"]
        variant = spec.with_overrides({"instances.controller.parameters.compensate.leg_model.gain_scale": gain * tuned,
                                       "instances.controller.parameters.compensate.leg_model.delay": delay})
        prediction = predict(master.load(variant))
        assert prediction.status in ("stable", "unstable"), str(prediction)
        if prediction.status == "unstable":
            unstable.add((gain, round(delay, 6)))
    assert unstable == UNSTABLE_POINTS[case]


def test_every_compensated_case_has_its_robustness_sweep_over_its_own_tuning():
    """The eight sweep files are the pattern of analysis/compensation_robustness.py, as
    committed, and each runs its case's compensated scenario against its direct one with the
    legs' model at 0.8, 1.0 and 1.2 times the gain_scale that scenario is tuned to and its
    delay at -10, 0 and +10 ms (tests/sweeps/test_committed_sweeps.py checks that each loads)."""
    import tomllib
    from conftest import load_analysis
    robustness = load_analysis("compensation_robustness")
    assert sorted(robustness.compensated_cases()) == sorted(CASES)
    assert robustness.write(check=True) == 0
    for case in CASES:
        sweep = tomllib.loads(robustness.sweep_path(case).read_text())
        assert sweep["sweep"]["scenario"] == f"../scenarios/{sc.ves_path(case, variant='compensated').name}"
        assert sweep["reference"]["scenario"] == f"../scenarios/srms_{case}_direct.toml"
        spec = ScenarioSpec.from_file(sc.ves_path(case, variant="compensated"))
        tuned = spec.parameters("controller").get("compensate.leg_model.gain_scale", 1.0)
        assert sweep["reference"]["overrides"]["simulation.stop"] == spec.data["simulation"]["stop"]
        gain, delay = sweep["grid"]
        scale = gain["set"]["controller.compensate.leg_model.gain_scale"]["scale"]
        assert [scale * g for g in gain["values"]] == pytest.approx([0.8 * tuned, tuned, 1.2 * tuned])
        assert delay == {"key": "controller.compensate.leg_model.delay", "values": [-0.01, 0.0, 0.01]}


#: what the robustness runs showed (README 4.3), at points whose run is clear either way:
#: (case, point index in its sweep, its model gain x tuned and delay, what the run does)
ROBUSTNESS_RUNS = [
    ("capture_doss", 2, (0.8, 0.01), "decays"),           # grew with the fixed lead (+0.081 1/s); adapted it decays
    ("low_hover_puma560", 2, (0.8, 0.01), "decays"),      # grew with the fixed lead though predicted stable
    ("unberth_puma560", 4, (1.0, 0.0), "grows"),          # as tuned, predicted stable, and yet a sub-count
                                                          # 0.79 Hz component grows (quantization off, it decays)
    ("low_hover_doss", 4, (1.0, 0.0), "decays"),          # as tuned
]


@pytest.mark.study
@pytest.mark.parametrize("case, index, point, outcome", ROBUSTNESS_RUNS, ids=lambda v: str(v))
def test_the_robustness_runs_where_the_co_simulation_is_the_answer(case, index, point, outcome, tmp_path):
    """Points of the robustness sweeps run as `ves-cosim sweep` runs them: the run ends
    without a safety stop, and its commanded pose, in a band around the mode its prediction
    names, grows or decays as the README's table says (analysis/compensation_robustness.py)."""
    from conftest import load_analysis
    robustness = load_analysis("compensation_robustness")
    path = robustness.sweep_path(case)
    out = tmp_path / path.stem
    assert main(["sweep", str(path), "--out", str(out), "-q", "--no-plots", "--workers", "1",
                 "--points", str(index)]) == 0
    (row,) = robustness.read_case(case, tmp_path)
    assert (float(row["model_gain"]), float(row["controller.compensate.leg_model.delay"])) == point
    assert row["status"] == "ok", row["message"]
    assert robustness.run_outcome(row).split()[0] == outcome, robustness.run_outcome(row)
