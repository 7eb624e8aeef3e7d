"""The Python API: ``load``, ``simulate`` (results in memory) and ``run`` (results on disk).

    >>> import master
    >>> result = master.simulate("scenarios/trajectory_z_sine.toml")
    >>> result["time"][:3], result["actuators.platform.pose[3]"][:3]

``simulate`` returns a numpy structured array with ``time`` first, as fmpy does. Both raise
``SimulationError`` or ``StopConditionMet`` when the run ends early; the partial results
are attached to the exception as ``exc.results`` (and, for ``run``, already written).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import SimulationError, StopConditionMet
from .execution import Execution, RunOutcome
from .results import manifest, write_csv, write_manifest, write_mat, write_plots
from .resolver import ComponentResolver, default_resolver
from .scenario import Scenario, load_scenario


@dataclass
class RunResult:
    scenario: Scenario
    results: np.ndarray
    outcome: RunOutcome
    out_dir: Path | None
    files: list[str]


def load(path: str | Path, components: ComponentResolver | None = None) -> Scenario:
    """Load and validate a scenario (raises ``ScenarioError`` listing every problem).

    Built-in components are resolved by ``components`` or, without one, by the resolver
    an installed application registers (:mod:`master.resolver`), which may build their
    FMUs first. A ``.ssp`` file is read as an SSP 1.0 archive (``master.ssp.load_ssp``)."""
    if components is None:
        components = default_resolver()
    if Path(path).suffix.lower() == ".ssp":
        from .ssp import load_ssp
        return load_ssp(path, components)
    return load_scenario(path, components)


def _execute(scenario: Scenario, progress: bool) -> tuple[np.ndarray, RunOutcome]:
    outcome = Execution(scenario, progress=progress).run()
    return outcome.structured(), outcome


def simulate(scenario: str | Path | Scenario, progress: bool = False) -> np.ndarray:
    """Run a scenario and return its recorded results; writes no files."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    results, outcome = _execute(sc, progress)
    if outcome.error is not None:
        outcome.error.results = results
        raise outcome.error
    return results


def default_out_dir(scenario: Scenario) -> Path:
    return Path(scenario.directory) if scenario.directory else Path("results") / scenario.name


def run(scenario: str | Path | Scenario, out_dir: str | Path | None = None,
        progress: bool = False, plots: bool = True) -> RunResult:
    """Run a scenario and write ``results.csv``, ``results.mat``, ``manifest.json`` and the
    plots to ``out_dir`` (default ``results/<scenario>/``). The files are written on every
    path, including a failing FMU or a stop condition, which are then re-raised."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    out = Path(out_dir) if out_dir is not None else default_out_dir(sc)
    out.mkdir(parents=True, exist_ok=True)
    results, outcome = _execute(sc, progress)
    files = []
    if "csv" in sc.formats:
        write_csv(out / "results.csv", results)
        files.append("results.csv")
    if "mat" in sc.formats:
        write_mat(out / "results.mat", results)
        files.append("results.mat")
    if plots:
        files += write_plots(out, sc, results)
    error = outcome.error
    if error is None:
        status, message = "ok", f"completed at t = {outcome.end_time:g} s"
    elif isinstance(error, StopConditionMet):
        status, message = "stopped", str(error)
    else:
        status, message = "failed", str(error)
    write_manifest(out / "manifest.json", manifest(sc, outcome, files + ["manifest.json"], status, message))
    files.append("manifest.json")
    result = RunResult(sc, results, outcome, out, files)
    if error is not None:
        error.results = results
        error.run_result = result
        raise error
    return result


__all__ = ["load", "simulate", "run", "RunResult", "SimulationError", "StopConditionMet"]
