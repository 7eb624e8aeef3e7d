"""Study 1, the arm's disturbance (sweeps/arm_disturbance_*.toml, analysis/arm_disturbance.py):
every point accounted for, the study's coarser SRMS step against the committed 2900 Hz
scenarios, and what physics says of the peaks (a faster turn and a heavier payload disturb
the arm more)."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT, load_analysis
from ves_cosim.cli import main
from ves_cosim.sweep import read_sweep
from ves_cosim.sweep.summary import read_table

ROBOTS = ("puma560", "doss")


def _sweep(robot: str):
    return read_sweep(ROOT / "sweeps" / f"arm_disturbance_{robot}.toml")


def _run(robot: str, out, points=None) -> list[dict]:
    options = ["--points", ",".join(map(str, points))] if points is not None else []
    path = ROOT / "sweeps" / f"arm_disturbance_{robot}.toml"
    assert main(["sweep", str(path), "--out", str(out), "-q", "--no-plots", "--workers", "2", *options]) == 0
    return read_table(out / "summary.csv")


def _pick(sweep, **columns) -> list[int]:
    return [p.index for p in sweep.points() if all(p.columns[k] == v for k, v in columns.items())]


@pytest.mark.parametrize("robot, joint, payloads", [("puma560", 1, (0.0, 1.25, 2.5)), ("doss", 3, (0.0, 10.0, 20.0))])
def test_the_grid_and_the_stop_time_that_moves_with_the_motion(robot, joint, payloads):
    sweep = _sweep(robot)
    points = sweep.points()
    assert len(points) == 4 * 7 * 3
    assert {p.columns["robot.payload.mass"] for p in points} == set(payloads)
    for p in points[:10]:
        data = sweep.spec_of(p).to_dict()
        duration = data["instances"]["robot"]["parameters"][f"joint.duration[{joint}]"]
        assert duration == p.columns["motion_time"]
        assert data["simulation"]["stop"] == pytest.approx(duration + 6.0)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS)
def test_the_studys_srms_step_keeps_the_peaks_of_the_2900_hz_direct_simulation(robot, tmp_path):
    """The study steps the SRMS plant at 1/290 s (its modes exactly discretised, the robot's
    wrench held ten ticks): its fastest, heaviest point against the same point with the
    committed scenario's 1/2900 s, within 0.1 %."""
    sweep = _sweep(robot)
    heaviest = max(p.columns["robot.payload.mass"] for p in sweep.points())
    [index] = _pick(sweep, **{"srms.modal.configuration": "capture", "motion_time": 1.0,
                              "robot.payload.mass": heaviest})
    [row] = _run(robot, tmp_path / "study", [index])
    import master
    from master import api
    from ves_cosim.components import BuiltinComponents
    fine = sweep.spec_of(sweep.points()[index]).with_overrides({"instances.srms.step": "1/2900"})
    result = api.run(master.load(fine, components=BuiltinComponents()), tmp_path / "fine", plots=False)
    pose = np.column_stack([result.results[f"srms.ee.pose[{i}]"] for i in range(1, 7)])
    for name, cols in (("translation_peak", slice(0, 3)), ("rotation_peak", slice(3, 6))):
        fine_peak = float(np.max(np.linalg.norm(pose[:, cols], axis=1)))
        assert float(row[name]) == pytest.approx(fine_peak, rel=1e-3), name


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS)
def test_a_faster_turn_and_a_heavier_payload_disturb_the_arm_more(robot, tmp_path):
    sweep = _sweep(robot)
    payloads = sorted({p.columns["robot.payload.mass"] for p in sweep.points()})
    picks = [i for t in (1.0, 10.0) for m in (payloads[0], payloads[-1])
             for i in _pick(sweep, **{"srms.modal.configuration": "deploy", "motion_time": t,
                                      "robot.payload.mass": m})]
    rows = _run(robot, tmp_path, picks)
    peak = {(float(r["motion_time"]), float(r["robot.payload.mass"])): float(r["translation_peak"]) for r in rows}
    for m in (payloads[0], payloads[-1]):
        assert peak[(1.0, m)] > 2 * peak[(10.0, m)], peak
    for t in (1.0, 10.0):
        assert peak[(t, payloads[-1])] > peak[(t, payloads[0])], peak


@pytest.mark.study
def test_every_point_of_both_studies_is_accounted_for_and_read(tmp_path):
    tables = {robot: _run(robot, tmp_path / f"arm_disturbance_{robot}") for robot in ROBOTS}
    for robot, rows in tables.items():
        assert len(rows) == len(_sweep(robot).points())
        assert all(r["status"] == "ok" for r in rows), [r["message"] for r in rows if r["status"] != "ok"]
    script = load_analysis("arm_disturbance")
    assert script.main(["--runs", str(tmp_path), "--out", str(tmp_path / "figures")]) == 0
    assert (tmp_path / "figures" / "study_arm_disturbance.png").stat().st_size > 0
    for robot, rows in tables.items():
        passes = script.passing(rows)
        assert len(passes) == 4 * 3
        # the turns that pass 2 cm are the fastest ones: no slower turn passes where a faster one does not
        motion_times = sorted({float(r["motion_time"]) for r in rows})
        for times in passes.values():
            assert sorted(times) == motion_times[:len(times)], passes


@pytest.mark.slow
def test_three_points_recomputed_by_single_runs_of_their_scenarios_give_the_same_metrics(tmp_path):
    """`ves-cosim run` of three points' scenarios (written out as files), their peaks taken
    from results.csv by hand: the same numbers as the sweep's summary."""
    sweep = _sweep("puma560")
    want = [("capture", 1.0, 2.5), ("deploy", 5.0, 0.0), ("low_hover", 10.0, 1.25)]
    picks = [i for c, t, m in want for i in _pick(sweep, **{"srms.modal.configuration": c, "motion_time": t,
                                                              "robot.payload.mass": m})]
    assert len(picks) == 3
    rows = {int(r["index"]): r for r in _run("puma560", tmp_path / "sweep", picks)}
    for index in picks:
        path = sweep.spec_of(sweep.points()[index]).write(tmp_path / f"point_{index}.toml")
        out = tmp_path / f"run_{index}"
        assert main(["run", str(path), "--out", str(out), "--no-plots", "-q"]) == 0
        data = np.genfromtxt(out / "results.csv", delimiter=",", names=True, deletechars="")
        pose = np.column_stack([data[f"srms.ee.pose[{i}]"] for i in range(1, 7)])
        assert float(rows[index]["translation_peak"]) == pytest.approx(np.max(np.linalg.norm(pose[:, :3], axis=1)),
                                                                     rel=1e-12)
        assert float(rows[index]["rotation_peak"]) == pytest.approx(np.max(np.linalg.norm(pose[:, 3:], axis=1)),
                                                                  rel=1e-12)
