"""The compiled tick loop (master/tickloop.c) against the Python loop, bit for bit.

Every scenario here runs through both loops from one loaded scenario; the recorded rows
(time and values, as bytes), how the run ended (the error's type and message, the end
time, a terminate request) and the steps taken must be the same. The FMUs: the probe
(a Python FMU, pythonfmu, which the compiled loop calls from C too), the tests' C FMUs of
another tool (tests/foreign, FMI 2.0 and 3.0) and the benchmarks' do-nothing native FMU.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time as wallclock
from pathlib import Path

import numpy as np
import pytest

import master
from conftest import ROOT, probe_system
from master import observers, tickloop
from master.errors import StopConditionMet
from master.execution import Execution
from master.interrupts import Interrupted

pytestmark = pytest.mark.skipif(tickloop.library()[0] is None, reason="no compiled tick loop here (no C compiler)")


def both(scenario, **options):
    """(Python loop's outcome, compiled loop's outcome) of one loaded scenario."""
    sc = scenario if isinstance(scenario, master.scenario.Scenario) else master.load(scenario)
    python = Execution(sc, loop="python", **options).run()
    compiled = Execution(sc, loop="compiled", **options).run()
    assert python.stats.loop.startswith("python") and compiled.stats.loop.startswith("compiled")
    return python, compiled


def assert_same(python, compiled):
    assert python.data.shape == compiled.data.shape
    assert np.asarray(python.data).tobytes() == np.asarray(compiled.data).tobytes()
    assert type(python.error) is type(compiled.error)
    assert str(python.error) == str(compiled.error)
    assert python.end_time == compiled.end_time
    assert (python.terminated is None) == (compiled.terminated is None)
    if python.terminated is not None:
        assert vars(python.terminated) == vars(compiled.terminated)
    assert python.stats.steps == compiled.stats.steps


def two_rate(algorithm="jacobi", stop="0.2", **simulation):
    """A 2900 Hz probe and a 100 Hz one driving each other (decimations 1 and 29)."""
    order = {"order": ["slow", "fast"]} if algorithm == "gauss-seidel" else {}
    return probe_system({"fast": {"step": "1/2900", "parameters": {"slope": 1.0, "gain": 0.5}},
                         "slow": {"step": "1/100", "parameters": {"slope": 100.0, "gain": 2.0}}},
                        [("fast.y", "slow.u"), ("slow.y", "fast.u")], stop=stop, base_step="1/2900",
                        algorithm=algorithm, **order, **simulation)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_a_two_rate_python_fmu_loop_is_the_same_in_both_loops(algorithm):
    python, compiled = both(two_rate(algorithm))
    assert python.error is None and len(python.data) == 581
    assert_same(python, compiled)
    assert "fast, slow" in compiled.stats.loop


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_a_stop_condition_ends_both_loops_at_the_same_row(algorithm):
    python, compiled = both(two_rate(algorithm, stop_when=["slow.y > 1000"], stop_report=["fast.steps"]))
    assert isinstance(python.error, StopConditionMet)
    assert 0 < len(python.data) < 581
    assert_same(python, compiled)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_a_nan_stops_both_loops_with_the_same_rows_kept(algorithm):
    spec = two_rate(algorithm).with_overrides({"instances.slow.parameters.nan_at_step": 3})
    python, compiled = both(spec)
    assert isinstance(python.error, master.SimulationError) and "not finite" in str(python.error)
    assert len(python.data) > 1
    assert_same(python, compiled)


def test_a_record_interval_and_a_boolean_stop_condition():
    spec = two_rate(stop="0.5", stop_when=["fast.flag_seen == true"]).with_overrides(
        {"record.interval": "1/100", "instances.fast.start.flag": False})
    python, compiled = both(spec)
    assert python.error is None and len(python.data) == 51
    assert_same(python, compiled)


@pytest.fixture(scope="module")
def foreign(tmp_path_factory):
    sys.path.insert(0, str(ROOT / "tests"))
    try:
        from foreign.build import build
    finally:
        sys.path.pop(0)
    folder = tmp_path_factory.mktemp("foreign_loop")
    return {v: build(folder, v) for v in ("2.0", "3.0")}


def foreign_pair(fmu: Path, terminate_at=-1.0, mode=0, algorithm="jacobi"):
    """Two of the C FMUs, ``a`` at 0.01 s driving ``b`` at 0.005 s; ``a`` asks to
    terminate (or outputs NaN, mode 3) from ``terminate_at``."""
    from master.spec import ScenarioSpec
    data = {"simulation": {"stop": 1, "algorithm": algorithm, **({"order": ["b", "a"]} if algorithm != "jacobi" else {})},
            "instances": {"a": {"fmu": str(fmu), "step": "0.01",
                                "parameters": {"terminate_at": terminate_at, "terminate_mode": mode, "gain": 3.0}},
                          "b": {"fmu": str(fmu), "step": "0.005"}},
            "connections": [{"from": "a.y", "to": "b.u"}, {"from": "b.y", "to": "a.u"}],
            "record": {"variables": ["a.y", "a.count", "a.odd", "b.y", "b.count"]}}
    return ScenarioSpec(data, fmu.parent / "foreign_pair.toml")


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_native_fmus_of_another_tool_are_the_same_in_both_loops(foreign, version, algorithm):
    python, compiled = both(foreign_pair(foreign[version], algorithm=algorithm))
    assert python.error is None and len(python.data) == 201
    assert_same(python, compiled)


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("mode", [0, 1])
def test_a_terminate_request_ends_both_loops_alike(foreign, version, mode):
    python, compiled = both(foreign_pair(foreign[version], terminate_at=0.5, mode=mode))
    assert python.terminated is not None and python.error is None
    assert_same(python, compiled)


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_a_native_nan_stops_both_loops_alike(foreign, version):
    python, compiled = both(foreign_pair(foreign[version], terminate_at=0.5, mode=3))
    assert isinstance(python.error, master.SimulationError) and "not finite" in str(python.error)
    assert_same(python, compiled)


def test_the_do_nothing_native_pair_with_its_stop_condition(tmp_path):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import run as bench
    finally:
        sys.path.pop(0)
    path = bench.master_null_pair(tmp_path)
    from master.spec import ScenarioSpec
    spec = ScenarioSpec.from_file(path).with_overrides({"simulation.stop": 1})
    python, compiled = both(spec)
    assert python.error is None and len(python.data) == 101
    assert_same(python, compiled)
    holds = spec.with_overrides({"simulation.stop_when": ["fast.y[7] >= 0.5"]})
    python, compiled = both(holds)
    assert isinstance(python.error, StopConditionMet)
    assert_same(python, compiled)


def test_a_signal_at_a_flush_interrupts_both_loops_at_the_same_tick():
    # the first block of rows (every tick recorded) reaches the sink at tick BLOCK_ROWS - 1,
    # and the sink signals the process: both loops end after publishing and recording that tick
    def sinks(columns):
        def take(block):
            os.kill(os.getpid(), signal.SIGINT)
        return [take]
    python, compiled = both(two_rate(stop="1"), sinks=sinks)
    assert isinstance(python.error, Interrupted)
    assert len(python.data) == observers.BLOCK_ROWS
    assert_same(python, compiled)


@pytest.mark.slow
def test_a_signal_while_the_compiled_loop_runs_keeps_the_rows_up_to_its_tick(tmp_path):
    # the uninterrupted run is the compiled loop's: the tests above hold it to the Python loop's
    sc = master.load(two_rate(stop="20"))
    full = Execution(sc, loop="compiled").run()
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        cut = Execution(sc, loop="compiled").run()
    finally:
        timer.cancel()
    assert isinstance(cut.error, Interrupted)
    n = len(cut.data)
    assert 0 < n < len(full.data)
    assert np.asarray(cut.data).tobytes() == np.asarray(full.data[:n]).tobytes()
    assert cut.error.time == cut.data[-1, 0]


def test_pacing_writes_no_row_before_its_time(monkeypatch):
    # every row goes to the sinks at once (a block of one row), so each arrival is timed
    monkeypatch.setattr(observers, "BLOCK_ROWS", 1)
    spec = two_rate(stop="0.3").with_overrides({"record.interval": "1/100"})
    sc = master.load(spec)
    for loop in ("python", "compiled"):
        arrivals = []

        def sinks(columns):
            return [lambda block: arrivals.append((wallclock.monotonic(), block[:, 0].copy()))]
        execution = Execution(sc, loop=loop, sinks=sinks, real_time=1.0)
        outcome = execution.run()
        assert outcome.error is None and len(outcome.data) == 31
        origin = execution.pacer.origin
        for when, times in arrivals:
            assert np.all(times <= when - origin)
        report = outcome.stats.pacing
        assert report["factor"] == 1.0 and report["ticks_late"] >= 0
    unpaced = Execution(sc, loop="python").run()
    assert np.asarray(unpaced.data).tobytes() == np.asarray(outcome.data).tobytes()


def test_pacing_gives_the_same_bits_in_both_loops():
    python, compiled = both(two_rate(stop="0.05"), real_time=2.0)
    assert python.stats.wall >= 0.025 and compiled.stats.wall >= 0.025
    assert_same(python, compiled)


def test_without_a_compiler_the_python_loop_runs_and_says_why(monkeypatch):
    monkeypatch.setattr(tickloop, "_LIBRARY", [])
    monkeypatch.setattr(tickloop, "compiler", lambda: None)
    sc = master.load(two_rate(stop="0.01"))
    outcome = Execution(sc).run()
    assert outcome.error is None
    assert outcome.stats.loop == "python (the compiled loop: no C compiler ($CC, gcc or cc) to build it)"
    refused = Execution(sc, loop="compiled").run()
    assert isinstance(refused.error, master.SimulationError) and "no C compiler" in str(refused.error)


@pytest.mark.slow
def test_an_isolated_instance_stays_in_python_and_the_bits_stay():
    spec = two_rate().with_overrides({"instances.slow.isolate": True})
    python, compiled = both(spec)
    assert "through Python, isolated: slow" in compiled.stats.loop
    assert_same(python, compiled)


@pytest.mark.slow
def test_verbose_says_which_loop_ran(tmp_path):
    path = tmp_path / "pair.toml"
    path.write_text(two_rate(stop="0.01").to_toml(), encoding="utf-8")
    run = subprocess.run([sys.executable, "-m", "ves_cosim.cli", "-v", "run", str(path), "--out",
                          str(tmp_path / "out"), "-q", "--no-plots"], capture_output=True, text=True, timeout=300,
                         cwd=ROOT)
    assert run.returncode == 0, run.stderr
    assert "tick loop: compiled (instances called from C: fast, slow" in run.stderr
    env = dict(os.environ, VES_TICK_LOOP="python")
    run = subprocess.run([sys.executable, "-m", "ves_cosim.cli", "-v", "run", str(path), "--out",
                          str(tmp_path / "out2"), "-q", "--no-plots"], capture_output=True, text=True, timeout=300,
                         cwd=ROOT, env=env)
    assert run.returncode == 0, run.stderr
    assert "tick loop: python (asked for)" in run.stderr


def test_simulation_real_time_paces_a_run_and_the_manifest_says_how_it_kept_up(tmp_path):
    import json
    spec = two_rate(stop="0.1", real_time=1.0)
    started = wallclock.monotonic()
    result = master.run(spec, tmp_path / "out", plots=False)
    assert wallclock.monotonic() - started >= 0.1
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["real_time"]["factor"] == 1.0
    assert manifest["real_time"]["ticks_late"] >= 0 and manifest["real_time"]["largest_lag_s"] >= 0
    assert manifest["tick_loop"] == result.outcome.stats.loop


@pytest.mark.parametrize("bad", [0, -1, "fast", True, 1e9])
def test_a_bad_real_time_factor_is_refused_with_one_message(bad):
    with pytest.raises(master.ScenarioError) as info:
        master.load(two_rate(real_time=bad))
    assert [p.key for p in info.value.problems] == ["simulation.real_time"]


def test_the_command_lines_real_time_factor_is_checked(capsys, tmp_path):
    from ves_cosim.cli import main
    path = tmp_path / "pair.toml"
    path.write_text(two_rate(stop="0.01").to_toml(), encoding="utf-8")
    with pytest.raises(SystemExit) as info:
        main(["run", str(path), "--real-time", "0"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "--real-time: must be a number in 1e-06..1e+06" in err and "Traceback" not in err
    assert main(["run", str(path), "--real-time", "2", "-q", "--no-plots", "--out", str(tmp_path / "out")]) == 0
    import json
    assert json.loads((tmp_path / "out" / "manifest.json").read_text())["real_time"]["factor"] == 2.0


def test_a_time_grid_beyond_exact_doubles_runs_in_python_and_says_so():
    # start 10^7 s on a grid of 1/2^32 s: start * q is 2^32 * 10^7, beyond 2^53
    spec = probe_system({"a": {"step": "1/4294967296"}}, stop="42949672960000010/4294967296", start=10000000)
    sc = master.load(spec)
    outcome = Execution(sc).run()
    assert outcome.stats.loop.startswith("python (the compiled loop: its time grid's integers exceed 2^53")


@pytest.mark.slow
@pytest.mark.parametrize("loop", ["python", "compiled"])
def test_a_paced_wait_longer_than_the_watchdog_is_no_stuck_call(loop):
    # a tick of 0.1 s at a tenth of real time lasts a second; the watchdog allows 0.5 s per tick
    spec = probe_system({"a": {"step": "0.1"}}, stop="0.2", watchdog=0.5)
    sc = master.load(spec)
    outcome = Execution(sc, loop=loop, real_time=0.1).run()
    assert outcome.error is None and len(outcome.data) == 3
    assert outcome.stats.wall >= 2.0
