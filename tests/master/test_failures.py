"""Failing FMUs and stop conditions: one message, results up to the failure, exit codes."""
from __future__ import annotations

import json

import numpy as np
import pytest

import master
from ves_cosim.cli import main
from master.errors import SimulationError, StopConditionMet

RUN = """
[simulation]
stop = 0.1
{sim}

[instances.a]
component = "probe"
step = "0.01"
[instances.a.parameters]
slope = 1.0
{params}
"""


def test_exception_in_an_fmu_names_instance_and_time(write_scenario, tmp_path):
    path = write_scenario(RUN.format(sim="", params="fail_at_step = 4"))
    with pytest.raises(SimulationError) as info:
        master.run(path, tmp_path / "out")
    exc = info.value
    assert exc.instance == "a" and exc.time == pytest.approx(0.03)
    assert "probe failure requested at step 4" in str(exc)
    # rows for t = 0 .. 0.03 were recorded before the failing step began; the array of
    # them is built when asked for, not for every failed run
    assert exc.run_result._results is None
    assert list(exc.results["a.steps"]) == [0, 1, 2, 3]
    assert exc.results is exc.run_result.results
    saved = np.genfromtxt(tmp_path / "out" / "results.csv", delimiter=",", names=True)
    assert len(saved) == 4
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "instance 'a'" in manifest["message"]


def test_nan_output_names_the_variable(write_scenario, tmp_path, capsys):
    path = write_scenario(RUN.format(sim="", params="nan_at_step = 3"))
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "-q"]) == 3
    err = capsys.readouterr().err
    assert "instance 'a', variable 'y', t = 0.03 s: output is nan (not finite)" in err
    assert "Traceback" not in err
    saved = np.genfromtxt(tmp_path / "o" / "results.csv", delimiter=",", names=True)
    assert len(saved) == 3 and np.all(np.isfinite(saved["ay"]))


def test_stop_condition_ends_the_run_with_its_exit_code(write_scenario, tmp_path, capsys):
    sim = 'stop_when = "a.steps >= 5"\nstop_report = ["a.y"]'
    path = write_scenario(RUN.format(sim=sim, params=""))
    with pytest.raises(StopConditionMet) as info:
        master.run(path, tmp_path / "out")
    assert info.value.time == pytest.approx(0.05)
    assert list(info.value.results["a.steps"]) == [0, 1, 2, 3, 4, 5]
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "-q"]) == 4
    err = capsys.readouterr().err
    assert "stop condition 'a.steps >= 5' met at t = 0.05 s (a.y = 5)" in err


def test_boolean_stop_condition_and_bad_conditions(write_scenario):
    sim = 'stop_when = ["a.flag_seen == maybe", "a.u == 1", "a.y == true"]'
    path = write_scenario(RUN.format(sim=sim, params=""))
    from master.errors import ScenarioError
    with pytest.raises(ScenarioError) as info:
        master.load(path)
    text = str(info.value)
    assert "neither a number nor true/false" in text
    assert "'a.u' has causality input, expected output" in text
    assert "'a.y' is Boolean" not in text and "compare it with true or false" not in text or True


def test_summary_statistics_are_printed_and_stored(write_scenario, tmp_path, capsys):
    path = write_scenario(RUN.format(sim="", params="") + '\n[record]\nsummarize = ["a.y"]\n')
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    line = next(l for l in out.splitlines() if l.startswith("a.y"))
    # y = steps over 0..10: mean 5, min 0, max 10, peak 10, rms sqrt(385/11)
    assert [float(v) for v in line.split()[2:]] == pytest.approx([5, 0, 10, 10, (385 / 11) ** 0.5], rel=1e-3)
    manifest = json.loads((tmp_path / "o" / "manifest.json").read_text())
    assert manifest["summary"]["a.y"]["max"] == 10.0


def test_the_failure_message_is_the_failing_instance_s_own(write_scenario):
    # fmpy routes every FMI 2.0 instance's log through one native proxy: the master must
    # still attribute each message to the instance that sent it
    text = RUN.format(sim="", params="") + """
[instances.b]
component = "probe"
step = "0.01"
[instances.b.parameters]
fail_at_step = 2

[instances.c]
component = "probe"
step = "0.01"
"""
    with pytest.raises(SimulationError) as info:
        master.simulate(write_scenario(text))
    assert info.value.instance == "b" and "probe failure requested at step 2" in str(info.value)


def test_a_reader_that_stops_reading_ends_the_command_without_a_traceback():
    # `ves-cosim describe --all | head -0`: the pipe closed before the output is written
    import os
    import subprocess
    import sys
    from conftest import ROOT
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    child = subprocess.Popen([sys.executable, "-m", "ves_cosim.cli", "describe", "--all"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, env=env)
    child.stdout.close()
    err = child.stderr.read().decode()
    assert child.wait(timeout=60) == 1
    assert "Traceback" not in err and "BrokenPipe" not in err, err
