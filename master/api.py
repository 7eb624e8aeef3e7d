"""The Python API: ``load``, ``simulate`` (results in memory) and ``run`` (results on disk).

    >>> import master
    >>> result = master.simulate("scenarios/trajectory_z_sine.toml")
    >>> result["time"][:3], result["actuators.platform.pose[3]"][:3]

``simulate`` returns a numpy structured array with ``time`` first, as fmpy does. Both raise
``SimulationError`` or ``StopConditionMet`` when the run ends early, and ``Interrupted`` (a
``KeyboardInterrupt``) on SIGINT or SIGTERM, after every instance is freed; the partial
results are attached to the exception as ``exc.results`` (and, for ``run``, already written).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .errors import SimulationError, StopConditionMet
from .execution import Execution, RunOutcome
from .interrupts import Interrupted, SignalFlag
from .output_folder import OutputFolder, WriteError, check_folder_name
from .process_exit import exit_guard
from .results import manifest, write_manifest, write_plots
from .limits import DEFAULT_LIMITS, Limits
from .resolver import ComponentResolver, default_resolver
from .scenario import Scenario, load_scenario
from .spec import ScenarioSpec
from .writers import WRITERS, Columns


def load(path: "str | Path | ScenarioSpec", components: ComponentResolver | None = None,
         limits: Limits = DEFAULT_LIMITS) -> Scenario:
    """Load and validate a scenario (raises ``ScenarioError`` listing every problem).

    Built-in components are resolved by ``components`` or, without one, by the resolver
    an installed application registers (:mod:`master.resolver`), which may build their
    FMUs first. A ``.ssp`` file is read as an SSP 1.0 archive (``master.ssp.load_ssp``).
    ``limits`` (:class:`master.limits.Limits`) bound the file and the run's ticks. A
    :class:`master.spec.ScenarioSpec` (a scenario as data, its variants) loads the same way."""
    if components is None:
        components = default_resolver()
    if isinstance(path, ScenarioSpec):
        return Scenario.from_spec(path, components, limits)
    if Path(path).suffix.lower() == ".ssp":
        from .ssp import load_ssp
        return load_ssp(path, components, limits)
    return load_scenario(path, components, limits)


def simulate(scenario: "str | Path | ScenarioSpec | Scenario", progress: bool = False) -> np.ndarray:
    """Run a scenario and return its recorded results; writes no files."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    outcome = Execution(sc, progress=progress).run()
    results = outcome.structured()
    if outcome.error is not None:
        outcome.error.results = results
        raise outcome.error
    return results


def default_out_dir(scenario: Scenario) -> Path:
    """``output.directory`` (inside the scenario's folder) or ``results/<scenario name>/``."""
    return scenario.default_output_folder


def run_status(outcome: RunOutcome) -> tuple[str, str]:
    """(status, message) of a finished run as the manifest gives them: ``ok``,
    ``terminated``, ``stopped``, ``interrupted`` or ``failed``."""
    error = outcome.error
    if error is None and outcome.terminated is not None:
        return "terminated", terminated_message(outcome)
    if error is None:
        return "ok", f"completed at t = {outcome.end_time:g} s"
    if isinstance(error, StopConditionMet):
        return "stopped", str(error)
    if isinstance(error, Interrupted):
        return "interrupted", str(error)
    return "failed", str(error)


def terminated_message(outcome: RunOutcome) -> str:
    """What ended a run whose FMU asked to terminate it."""
    r = outcome.terminated
    return (f"terminated: instance '{r.instance}' asked to end the simulation in its step from "
            f"t = {r.step_start:.9g} s (its last successful time t = {r.last_successful_time:.9g} s); the run "
            f"ended at t = {outcome.end_time:.9g} s, the end of that step")


class _Files:
    """The run's output folder (:mod:`.output_folder`): claimed (locked) before the first FMU
    call, written into once initialization has succeeded (a run refused before changes
    nothing there), then the writers and the manifest ("running"), completed at the end."""

    def __init__(self, scenario: Scenario, out: Path, plots: bool, flag: SignalFlag, checks: dict | None = None):
        self.scenario, self.out, self.plots, self.flag = scenario, Path(out), plots, flag
        self.checks = dict(checks or {})
        self.folder = OutputFolder(out)
        self.writers = []
        self.files: list[str] = []
        self.opened = False

    def claim(self) -> None:
        self.folder.claim()

    def _ours(self) -> list[str]:
        """Every name this run may write in its folder: results, plots, the manifest, and the
        files its FMUs are told to write there."""
        names = [WRITERS[f].file_name for f in self.scenario.formats] + [p.file for p in self.scenario.plots]
        folder = Path(os.path.realpath(self.out))
        names += [Path(p).name for p in self.scenario.output_paths().values() if Path(p).parent == folder]
        return names + ["manifest.json"]

    def open(self, columns: Columns) -> list:
        self.folder.retire_previous(self._ours())
        self.opened = True
        self.writers = [WRITERS[f](self.folder, columns) for f in self.scenario.formats]
        self.files = list(self.folder.written)       # the streamed files exist now; the others at the end
        write_manifest(self.folder, manifest(self.scenario, "running", "initialized; running",
                                             self.files + ["manifest.json"], checks=self.checks))
        return [w.rows for w in self.writers]

    def stuck(self, error: Exception) -> None:
        """The run cannot end (a call stuck in native code, an FMU ending the process): the
        manifest says so now."""
        if self.opened:
            write_manifest(self.folder, manifest(self.scenario, "failed", str(error),
                                                 list(self.folder.written) + ["manifest.json"], checks=self.checks))

    def close(self, outcome: RunOutcome) -> None:
        """Complete every file: the writers, the plots (skipped after a second signal), the
        final manifest. A file that cannot be written fails the run (unless it had failed
        already) and the manifest says which; the manifest is written whatever happened."""
        problems: list[str] = []
        for w in self.writers:
            try:
                w.close(outcome.data)
            except WriteError as exc:
                problems.append(str(exc))
        if self.plots and not self.flag.hurry:
            try:
                write_plots(self.folder, self.scenario, outcome.data, outcome.names)
            except WriteError as exc:
                problems.append(str(exc))
        elif self.plots and self.scenario.plots:
            problems.append("plots skipped: a second signal asked for a quick shutdown")
        if self.flag.hit[0] and outcome.error is None:
            # the run had ended; the signal came while its files were written
            outcome.error = Interrupted(self.flag.hit[0], outcome.end_time, "while the results were written")
        if problems and outcome.error is None:
            outcome.error = WriteError(self.out, OSError(0, "; ".join(problems)))
        order = {n: i for i, n in enumerate(self._ours())}
        self.files = sorted((n for n in self.folder.written if n != "manifest.json"),
                            key=lambda n: order.get(n, len(order))) + ["manifest.json"]
        status, message = run_status(outcome)
        if problems and not isinstance(outcome.error, WriteError):
            message += " (" + "; ".join(problems) + ")"
        write_manifest(self.folder, manifest(self.scenario, status, message, self.files, outcome, self.checks))

    def release(self) -> None:
        self.folder.release(remove_if_unused=True)


class RunResult:
    """A finished run: the scenario, what happened, where the files are. ``results`` (a
    structured array, as ``simulate`` returns) is built on first use."""

    def __init__(self, scenario: Scenario, outcome: RunOutcome, out_dir: Path | None, files: list[str]):
        self.scenario, self.outcome, self.out_dir, self.files = scenario, outcome, out_dir, files
        self._results = None

    @property
    def results(self) -> np.ndarray:
        if self._results is None:
            self._results = self.outcome.structured()
        return self._results


def run(scenario: "str | Path | ScenarioSpec | Scenario", out_dir: str | Path | None = None,
        progress: bool = False, plots: bool = True, exit_when_stuck: bool = False,
        checks: dict | None = None) -> RunResult:
    """Run a scenario and write the result files of its ``output.formats``, the manifest and
    the plots to ``out_dir`` (default ``results/<scenario>/``).

    Nothing is written before initialization has succeeded; then the manifest says
    "running" and the rows are streamed while the run goes; at the end the files are
    completed on every path (a failing FMU or a stop condition, which are then re-raised
    with the results attached). A call stuck in an in-process FMU's native code past the
    watchdog (:mod:`master.watchdog`) gets the manifest written ("failed") from the
    watchdog's thread; with ``exit_when_stuck`` (the command line) the process then ends
    with exit code 3, otherwise this call stays blocked inside the FMU. ``checks`` (what
    the caller checked before the run, by name) go into the manifest."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    out = Path(out_dir) if out_dir is not None else default_out_dir(sc)
    check_folder_name(out)
    if sc.output_folder is None or Path(os.path.realpath(sc.output_folder)) != Path(os.path.realpath(out)):
        sc = sc.for_output(out)     # the files FMUs write go beside this run's results
    # the handlers are installed before the first FMU call and stay until the last file
    with SignalFlag() as flag:
        files = _Files(sc, out, plots, flag, checks)
        files.claim()
        execution = Execution(sc, progress=progress, sinks=files.open, on_stuck=files.stuck,
                              exit_when_stuck=exit_when_stuck)

        def process_ended(status, frame):
            error = execution.process_ended(status, frame)     # the rows so far flushed
            files.stuck(error)
            return error

        try:
            with exit_guard(process_ended):
                outcome = execution.run()
                if files.opened:
                    files.close(outcome)
        finally:
            files.release()
    result = RunResult(sc, outcome, out, files.files)
    if outcome.error is not None:
        outcome.error.run_result = result       # its results are built on first use
        raise outcome.error
    return result


__all__ = ["load", "simulate", "run", "run_status", "RunResult", "SimulationError", "StopConditionMet"]
