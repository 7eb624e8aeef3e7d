"""Sweeps on local worker processes: concurrency, a crashing run, interruption and resumption,
a changed FMU, and the summary against the runs' own results."""
from __future__ import annotations

import shutil
import signal
import time
import zipfile

import numpy as np
import pytest

from sweep_support import PROBE_GRID, probe_scenario, records, sweep, sweep_process, table, write_sweep

pytestmark = pytest.mark.slow      # each sweep starts worker processes: seconds, not milliseconds

PEAK = """
[[metrics]]
name = "y_peak"
kind = "peak"
variable = "a.y"
[[metrics]]
name = "u_final"
kind = "final"
variable = "b.u_seen"
"""


def test_sixteen_runs_on_two_processes_overlap_and_the_table_holds_the_runs_results(tmp_path):
    probe_scenario(tmp_path, stop="3")
    path = write_sweep(tmp_path, PROBE_GRID + PEAK)
    out = tmp_path / "out"
    assert sweep(path, out, "--workers", "2", "-q") == 0
    rows = table(out)
    assert len(rows) == 16 and {r["status"] for r in rows} == {"ok"}
    recs = list(records(out).values())
    assert len({r["pid"] for r in recs}) == 2, "two worker processes, each running many runs"
    spans = sorted((r["started_at"], r["started_at"] + r["wall_s"], r["pid"]) for r in recs)
    overlapping = sum(1 for (a0, a1, pa), (b0, b1, pb) in zip(spans, spans[1:]) if pa != pb and b0 < a1)
    assert overlapping >= 4, spans
    # each row against its own run's results.csv: y = offset + slope * steps
    for r in rows:
        data = np.genfromtxt(out / r["folder"] / "results.csv", delimiter=",", names=True)
        assert float(r["y_peak"]) == pytest.approx(np.max(np.abs(data["ay"])), rel=1e-15)
        assert float(r["y_peak"]) == pytest.approx(float(r["a.offset"]) + float(r["a.slope"]) * 3000, rel=1e-12)
        assert float(r["u_final"]) == pytest.approx(data["bu_seen"][-1], rel=1e-15)


def test_a_crashing_run_is_recorded_as_failed_and_the_others_finish(tmp_path):
    probe_scenario(tmp_path)
    path = write_sweep(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[cases]]
        "a.crash_at_step" = 0
        [[cases]]
        "a.crash_at_step" = 50
        [[cases]]
        "a.fail_at_step" = 30
        [[grid]]
        key = "a.offset"
        values = [1.0, 2.0, 3.0]
        """ + PEAK)
    out = tmp_path / "out"
    assert sweep(path, out, "--workers", "2", "-q") == 3
    rows = table(out)
    assert len(rows) == 9
    by = {(r["a.crash_at_step"], r["a.fail_at_step"]): [] for r in rows}
    for r in rows:
        by[(r["a.crash_at_step"], r["a.fail_at_step"])].append(r)
    assert all(r["status"] == "ok" and float(r["y_peak"]) == float(r["a.offset"]) for r in by[("0", "")])
    for r in by[("50", "")]:    # a segfault: the worker died under it and was replaced
        assert r["status"] == "failed" and "SIGSEGV" in r["message"] and r["y_peak"] == "", r
    for r in by[("", "30")]:    # an FMU error: an ordinary failed run, its worker goes on
        assert r["status"] == "failed" and "instance 'a'" in r["message"] and "t = 0.029" in r["message"], r
    assert len({rec["pid"] for rec in records(out).values() if "pid" in rec}) >= 3


def test_an_interrupted_sweep_reruns_only_what_is_missing(tmp_path):
    probe_scenario(tmp_path, stop="0.5", hang_at_step=10, hang_seconds=0.6)
    path = write_sweep(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "a.offset"
        values = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
        """ + PEAK)
    out = tmp_path / "out"
    child = sweep_process(path, out, "--workers", "2")
    deadline = time.monotonic() + 120
    while len([r for r in records(out).values() if r["status"] == "ok"]) < 2:
        assert child.poll() is None and time.monotonic() < deadline, child.communicate()
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    first = table(out)
    done = {r["index"]: r for r in first if r["status"] == "ok"}
    assert 2 <= len(done) < 8, err
    assert all(r["status"] in ("ok", "interrupted") for r in first), first
    before = {k: r["started_at"] for k, r in records(out).items() if r["status"] == "ok"}
    assert sweep(path, out, "--workers", "2", "-q") == 0
    after = records(out)
    assert all(after[k]["started_at"] == t for k, t in before.items()), "a complete run ran again"
    assert sum(r["started_at"] > max(before.values()) for r in after.values()) == 8 - len(before)
    assert [r["status"] for r in table(out)] == ["ok"] * 8


def _touched(fmu):
    """The same FMU with one more file in the archive: other bytes, same behaviour."""
    tmp = fmu.with_suffix(".new")
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            zout.writestr(info, zin.read(info.filename))
        zout.writestr("documentation/changed.txt", "rebuilt")
    tmp.replace(fmu)


def test_a_changed_fmu_reruns_its_runs_and_no_others(tmp_path):
    from ves_cosim import builders
    probe = builders.ensure_built("probe", "2.0", None)
    for name in ("p1.fmu", "p2.fmu"):
        shutil.copy(probe, tmp_path / name)
    probe_scenario(tmp_path)
    path = write_sweep(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "instances.b.fmu"
        values = ["p1.fmu", "p2.fmu"]
        [[grid]]
        key = "a.offset"
        values = [1.0, 2.0]
        """ + PEAK)
    out = tmp_path / "out"
    assert sweep(path, out, "--workers", "2", "-q") == 0
    first = {r["index"]: r for r in table(out)}
    _touched(tmp_path / "p2.fmu")
    assert sweep(path, out, "--workers", "2", "-q") == 0
    second = {r["index"]: r for r in table(out)}
    for i, r in second.items():
        changed = r["instances.b.fmu"] == "p2.fmu"
        assert (r["folder"] != first[i]["folder"]) == changed, (r, first[i])
        assert r["status"] == "ok" and r["u_final"] == first[i]["u_final"]
    # a third run finds everything complete
    assert sweep(path, out, "--workers", "2", "-q") == 0
    assert {r["folder"] for r in table(out)} == {r["folder"] for r in second.values()}


def test_each_point_is_compared_with_its_reference_run(tmp_path):
    probe_scenario(tmp_path)
    shutil.copy(tmp_path / "probe.toml", tmp_path / "reference.toml")     # its slope is set by the sweep
    path = write_sweep(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "a.offset"
        values = [0.5, 2.0]
        [[grid]]
        key = "simulation.stop"
        values = [0.5, 1]
        [reference]
        scenario = "reference.toml"
        pass = ["simulation.stop"]
        [reference.overrides]
        "a.slope" = 0.001
        [[metrics]]
        name = "dy"
        kind = "difference"
        variable = "a.y"
        """)
    out = tmp_path / "out"
    assert sweep(path, out, "--workers", "2", "-q") == 0
    for r in table(out):
        # y = offset against the reference's 0.001 x steps: the largest gap at one end or the other
        stop = float(r["simulation.stop"])
        expected = max(float(r["a.offset"]), abs(float(r["a.offset"]) - 0.001 * stop * 1000))
        assert float(r["dy"]) == pytest.approx(expected, rel=1e-12), r
        ref = np.genfromtxt(out / r["folder"] / "reference" / "results.csv", delimiter=",", names=True)
        assert ref["time"][-1] == pytest.approx(stop)


def test_a_warning_every_run_gives_is_reported_once_and_kept_in_each_record(tmp_path, capsys):
    # the probe's deprecated alias 'step_count' (of 'steps') recorded: every point's scenario warns
    from conftest import probe_system
    spec = probe_system({"a": {"step": "0.001"}}, [], stop="0.05", record=("a.y", "a.step_count"))
    (tmp_path / "probe.toml").write_text(spec.to_toml(), encoding="utf-8")
    path = write_sweep(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "a.offset"
        values = [0.0, 1.0, 2.0]
        """)
    assert sweep(path, tmp_path / "out", "--workers", "1") == 0
    err = capsys.readouterr().err
    assert "warnings: 3 run(s) warned" in err
    (line,) = [x for x in err.splitlines() if "deprecated name" in x]
    assert line.lstrip().startswith("3 x ") and "probe.toml" not in line, err
    for record in records(tmp_path / "out").values():
        assert len(record["warnings"]) == 1 and "'a.step_count' is a deprecated name" in record["warnings"][0]
    assert sweep(path, tmp_path / "quiet", "--workers", "1", "-q") == 0
    assert "deprecated" not in capsys.readouterr().err
