"""Study 2, can the VES emulate it (sweeps/emulation_map_*.toml, analysis/emulation_map.py):
the classes every point falls in, the sweep's points paired with their direct runs, and a
reduced grid run end to end."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT, load_analysis
from ves_cosim.cli import main
from ves_cosim.sweep import read_sweep
from ves_cosim.sweep.metrics import Signals, compute
from ves_cosim.sweep.summary import read_table

ROBOTS = ("puma560", "doss")
OK = {"status": "ok", "message": "completed at t = 9 s", "stability.verdict": "stable", "stability": "-0.2",
      "stability.frequency_hz": "0.3", "loop_mode.class": "decaying", "loop_mode": "-0.5", "adc_peak": "9000"}


def _sweep(robot: str):
    return read_sweep(ROOT / "sweeps" / f"emulation_map_{robot}.toml")


@pytest.mark.parametrize("row, expected", [
    ({"status": "failed", "message": "an FMU returned NaN"}, "failed"),
    ({"stability.verdict": "unstable", "stability": "0.4", "stability.frequency_hz": "2.7"}, "unstable"),
    ({"loop_mode.class": "growing", "loop_mode": "0.3"}, "unstable"),
    ({"status": "stopped", "message": "stopped at t = 2 s: controller.safety.ok == false "
                                      "(controller.safety.code = 1 (velocity))"}, "outside the envelope"),
    ({"adc_peak": "32767"}, "outside the envelope"),
    ({"fidelity.faithful": "true", "fidelity": "1.02", "fidelity.correlation": "0.99",
      "fidelity.frequency_error": "0.01", "fidelity.damping_error": "0.1"}, "faithful"),
    ({"fidelity.faithful": "false", "fidelity": "0.7", "fidelity.correlation": "0.9",
      "fidelity.frequency_error": "0.01", "fidelity.damping_error": "2.0"}, "unfaithful"),
    ({}, "ran"),
])
def test_every_point_gets_one_class_in_the_documented_order(row, expected):
    script = load_analysis("emulation_map")
    cls, why = script.classify({**OK, **row})
    assert cls == expected and why
    if expected == "outside the envelope" and "status" in row:
        assert why == "safety stop: velocity"


def test_a_predicted_instability_is_unstable_even_when_a_safety_check_stopped_the_run():
    script = load_analysis("emulation_map")
    row = {**OK, "status": "stopped", "message": "(controller.safety.code = 1)", "stability.verdict": "unstable"}
    assert script.classify(row)[0] == "unstable"


@pytest.mark.parametrize("robot, joint", [("puma560", 1), ("doss", 3)])
def test_each_point_is_paired_with_the_direct_run_of_the_same_motion_payload_and_configuration(robot, joint):
    sweep = _sweep(robot)
    points = sweep.points()
    assert len(points) == 4 * 4 * 2 * max(1, len({p.columns.get("case") for p in points}))
    for p in points[::7]:
        ves, direct = sweep.spec_of(p).to_dict(), sweep.reference_of(p).to_dict()
        vp, dp = ves["instances"]["robot"]["parameters"], direct["instances"]["robot"]["parameters"]
        assert dp[f"joint.duration[{joint}]"] == vp[f"joint.duration[{joint}]"] == p.columns["motion_time"]
        assert dp["payload.mass"] == vp["payload.mass"] == ves["instances"]["controller"]["parameters"]["payload.mass"]
        assert direct["instances"]["srms"]["parameters"]["modal.configuration"] == \
            ves["instances"]["controller"]["parameters"]["modal.configuration"]
        assert direct["simulation"]["stop"] == ves["simulation"]["stop"] == pytest.approx(p.columns["motion_time"] + 8)


def _run(robot: str, out, points=None) -> list[dict]:
    options = ["--points", ",".join(map(str, points))] if points is not None else []
    path = ROOT / "sweeps" / f"emulation_map_{robot}.toml"
    assert main(["sweep", str(path), "--out", str(out), "-q", "--no-plots", "--workers", "2", *options]) == 0
    return read_table(out / "summary.csv")


@pytest.mark.slow
def test_the_compensation_brings_the_doss_capture_turn_to_the_direct_runs_damping_and_single_runs_agree(tmp_path):
    """The reduced grid: DOSS on the capture configuration, the report's 5 s turn, as built
    and compensated (and compensated with 20 kg), each against its direct run, recomputed by
    single runs of the three points' scenarios: predicted stable, inside the envelope;
    as built the VES damps the residual several times too much (README 4.3), compensated
    within the goal's 30 %, and it follows the direct run more closely."""
    sweep = _sweep("doss")
    picks = [p.index for p in sweep.points() if p.columns["controller.modal.configuration"] == "capture"
             and p.columns["motion_time"] == 5.0
             and (p.columns["payload"] == 0.0 or p.columns["case"] == "compensated")]
    assert len(picks) == 3
    table = _run("doss", tmp_path / "sweep", picks)
    rows = {r["case"]: r for r in table if float(r["payload"]) == 0.0}
    # recomputed from single runs of the points' scenarios and their direct runs, written out as files
    for index in picks:
        point = sweep.points()[index]
        row = next(r for r in table if int(r["index"]) == index)
        results = {}
        for what, spec in (("ves", sweep.spec_of(point)), ("direct", sweep.reference_of(point))):
            path = spec.write(tmp_path / f"{what}_{index}.toml")
            assert main(["run", str(path), "--out", str(tmp_path / f"{what}_{index}"), "--no-plots", "-q"]) == 0
            data = np.genfromtxt(tmp_path / f"{what}_{index}" / "results.csv", delimiter=",", names=True,
                                 deletechars="")
            results[what] = Signals({n: data[n] for n in data.dtype.names})
        got = compute(next(m for m in sweep.metrics if m.kind == "fidelity"), results["ves"],
                      reference=results["direct"])
        for column, value in got.items():
            assert str(value).lower() == row[column] if isinstance(value, bool) else \
                float(row[column]) == pytest.approx(value, rel=1e-9), column
    script = load_analysis("emulation_map")
    for r in table:
        assert r["status"] == "ok" and r["stability.verdict"] == "stable", r
        assert script.classify(r)[0] in ("faithful", "unfaithful")
    built, compensated = rows["as built"], rows["compensated"]
    assert float(built["fidelity.damping_error"]) > 2.0
    assert abs(float(compensated["fidelity.damping_error"])) < 0.3
    assert float(compensated["fidelity.correlation"]) > float(built["fidelity.correlation"])
    assert abs(float(compensated["fidelity"]) - 1) < abs(float(built["fidelity"]) - 1)


@pytest.mark.study
def test_every_point_of_both_maps_is_accounted_for_classed_and_drawn(tmp_path):
    script = load_analysis("emulation_map")
    for robot in ROBOTS:
        rows = _run(robot, tmp_path / f"emulation_map_{robot}")
        assert len(rows) == len(_sweep(robot).points())
        classes = [script.classify(r)[0] for r in rows]
        assert set(classes) <= set(script.CLASSES) and "failed" not in classes, \
            [r["message"] for r in rows if r["status"] not in ("ok", "stopped")]
    assert script.main(["--runs", str(tmp_path), "--out", str(tmp_path / "figures")]) == 0
    for robot in ROBOTS:
        assert (tmp_path / "figures" / f"study_emulation_map_{robot}.png").stat().st_size > 0
