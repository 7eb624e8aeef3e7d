"""The watchdog and out-of-process hosting (master/watchdog.py, master/proxy.py): a hung,
crashing or exiting FMU ends the run with exit 3 naming the instance and the time, the
rows up to then on disk and the manifest saying what happened."""
from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

import master
from conftest import ROOT, probe_pair
from master.errors import SimulationError, WatchdogTimeout
from ves_cosim.cli import main

FAULT_STEP = 10     # the probe's 1-based step: it begins at t = 9 ms (step 0.001 s)
FAULT_TIME = 0.009


def _scenario(write_scenario, a_parameters="", isolate=False, watchdog=None, stop="0.05"):
    text = probe_pair(stop=stop, a_parameters=a_parameters)
    if isolate:
        text = text.replace('[instances.a]\ncomponent = "probe"\n',
                            '[instances.a]\ncomponent = "probe"\nisolate = true\n', 1)
    if watchdog is not None:
        text = text.replace("[simulation]\n", f"[simulation]\nwatchdog = {watchdog}\n", 1)
    return write_scenario(text)


def _rows(out):
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _check_failed_run(out, capsys, *words):
    err = capsys.readouterr().err
    assert "instance 'a'" in err and f"t = {FAULT_TIME:g} s" in err, err
    for w in words:
        assert w in err, (w, err)
    header, rows = _rows(out)
    assert header[0] == "time" and rows[-1, 0] == pytest.approx(FAULT_TIME)   # every row up to the fault
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "instance 'a'" in manifest["message"]


@pytest.mark.parametrize("fault, words", [
    (f"crash_at_step = {FAULT_STEP}", ("fmi2DoStep", "killed by SIGSEGV")),
    (f"exit_at_step = {FAULT_STEP}", ("fmi2DoStep", "exit code 42")),
    (f"hang_at_step = {FAULT_STEP}", ("fmi2DoStep", "within 1 s (watchdog)", "process hosting the instance was killed")),
])
def test_an_isolated_instance_that_crashes_exits_or_hangs_ends_the_run_cleanly(fault, words, write_scenario,
                                                                               tmp_path, capsys):
    path = _scenario(write_scenario, fault, isolate=True, watchdog=1.0)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "-q", "--no-plots"]) == 3
    _check_failed_run(tmp_path / "out", capsys, *words)


def test_an_isolated_instance_gives_the_same_results_and_its_process_ends(write_scenario):
    here = master.simulate(_scenario(write_scenario))
    sc = master.load(_scenario(write_scenario, isolate=True))
    from master.execution import Execution
    execution = Execution(sc)
    outcome = execution.run()
    assert outcome.error is None
    there = outcome.structured()
    for name in here.dtype.names:
        np.testing.assert_array_equal(here[name], there[name])
    assert execution.slots["a"].fmu._process.poll() == 0      # closed, not killed


def test_a_hung_python_call_in_process_is_interrupted_by_the_watchdog(write_scenario):
    path = _scenario(write_scenario, f"hang_at_step = {FAULT_STEP}", watchdog=0.5)
    with pytest.raises(WatchdogTimeout) as info:
        master.simulate(path)
    e = info.value
    assert (e.instance, e.function, e.time, e.abandoned) == ("a", "fmi2DoStep", pytest.approx(FAULT_TIME), True)
    assert len(e.results) == FAULT_STEP and isinstance(e, SimulationError)


def test_a_call_stuck_in_native_code_ends_the_command_line_with_its_rows_and_manifest(write_scenario, tmp_path):
    """No signal reaches the stuck call (the probe masks them all, as native code stuck in
    a call would be): the watchdog's second stage writes the rows and the manifest and the
    command line ends the process with exit code 3."""
    path = _scenario(write_scenario, f"hang_at_step = {FAULT_STEP}\nhang_masks_signals = true", watchdog=0.5)
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "ves_cosim.cli", "run", str(path), "--out", str(out), "-q"],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert run.returncode == 3, run.stderr
    assert "instance 'a'" in run.stderr and "stuck in native code" in run.stderr and "Traceback" not in run.stderr
    _, rows = _rows(out)
    assert rows[-1, 0] == pytest.approx(FAULT_TIME)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "stuck in native code" in manifest["message"]


def test_a_watchdog_of_zero_is_off_and_a_bad_one_is_refused(write_scenario, capsys):
    path = _scenario(write_scenario, f"hang_at_step = {FAULT_STEP}\nhang_seconds = 0.6", watchdog=0)
    assert len(master.simulate(path)) == 51
    for bad in ('"1"', "-1", "true", "nan"):
        text = probe_pair().replace("[simulation]\n", f"[simulation]\nwatchdog = {bad}\n", 1)
        assert main(["validate", str(write_scenario(text, name=f"w{abs(hash(bad))}"))]) == 2
        assert "simulation.watchdog" in capsys.readouterr().err
    text = probe_pair().replace('[instances.a]\ncomponent = "probe"\n', '[instances.a]\ncomponent = "probe"\nisolate = 1\n')
    assert main(["validate", str(write_scenario(text, name="iso"))]) == 2
    assert "instances.a.isolate" in capsys.readouterr().err


def test_simulation_isolate_hosts_every_instance_apart_unless_one_says_otherwise(write_scenario):
    text = probe_pair().replace("[simulation]\n", "[simulation]\nisolate = true\n", 1)
    text = text.replace('[instances.b]\ncomponent = "probe"\n', '[instances.b]\ncomponent = "probe"\nisolate = false\n')
    sc = master.load(write_scenario(text))
    assert (sc.instances["a"].isolate, sc.instances["b"].isolate) == (True, False)


def test_a_hosted_instances_log_messages_reach_the_masters_logger(write_scenario, caplog):
    """The probe's Python exception is logged by pythonfmu in the child; the record comes
    back with the reply, under the instance's logger, as it would in process."""
    path = _scenario(write_scenario, f"fail_at_step = {FAULT_STEP}", isolate=True)
    with caplog.at_level("DEBUG", logger="ves.fmu.a"), pytest.raises(SimulationError):
        master.simulate(path)
    assert any(r.name == "ves.fmu.a" and "probe failure requested" in r.getMessage() for r in caplog.records)


def test_a_clean_isolated_run_prints_nothing_on_stderr(write_scenario, tmp_path):
    """The child interpreter adds no noise of its own (no runpy warning, no log lines)."""
    path = _scenario(write_scenario, isolate=True)
    run = subprocess.run([sys.executable, "-m", "ves_cosim.cli", "run", str(path), "--out", str(tmp_path / "o"), "-q"],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert run.returncode == 0 and run.stderr == "", run.stderr
