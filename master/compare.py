"""Comparing results against a reference within tolerance tubes (``ves-cosim compare``).

In the manner of the FMI cross-check rules and csv-compare: each variable of the
reference gets a tube ``|actual - reference| <= atol + rtol * |reference|`` around it,
sample by sample on the reference's time grid; a variable passes if it stays inside.
Tolerances come per unit (quantized signals are compared in their own counts and digits)
with per-variable overrides, from a TOML file (``tests/regression/tolerances.toml`` is the
project's). Results are CSV files as ``ves-cosim run`` writes them, run directories, or
the compressed ``.npz`` goldens of the regression suite.
"""
from __future__ import annotations

import csv
import fnmatch
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import Problem, ScenarioError


@dataclass(frozen=True)
class Tolerance:
    atol: float
    rtol: float


@dataclass(frozen=True)
class Tolerances:
    """Tolerance per variable: the first matching ``variables`` pattern, else its unit's,
    else the default. ``scenarios`` holds rules for the scenarios whose name matches a
    pattern (``[scenarios."srms_*_direct"]``): :meth:`for_scenario` puts them first."""

    default: Tolerance
    by_unit: dict[str, Tolerance]
    by_pattern: dict[str, Tolerance]
    scenarios: dict[str, "Tolerances"] = None

    def of(self, name: str, unit: str | None) -> Tolerance:
        for pattern, tol in self.by_pattern.items():
            if fnmatch.fnmatchcase(name, pattern):
                return tol
        return self.by_unit.get(unit or "", self.default)

    def for_scenario(self, scenario: str) -> "Tolerances":
        """These tolerances with the rules of every matching scenario section first."""
        out = Tolerances(self.default, dict(self.by_unit), dict(self.by_pattern))
        for pattern, rules in (self.scenarios or {}).items():
            if fnmatch.fnmatchcase(scenario, pattern):
                patterns = dict(rules.by_pattern)      # the scenario's rules are tried first
                for key, value in out.by_pattern.items():
                    patterns.setdefault(key, value)
                out = Tolerances(rules.default or out.default, {**out.by_unit, **rules.by_unit}, patterns)
        return out


def load_tolerances(path: Path | None) -> Tolerances:
    if path is None:
        return Tolerances(Tolerance(1e-9, 1e-9), {}, {})
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(Problem(str(path), "", f"cannot read tolerances: {exc}")) from None

    def tol(entry, key):
        if not isinstance(entry, dict) or set(entry) - {"atol", "rtol"} or not all(
                isinstance(entry.get(k, 0.0), (int, float)) and entry.get(k, 0.0) >= 0 for k in ("atol", "rtol")):
            raise ScenarioError(Problem(str(path), key, "must be a table with non-negative atol and rtol"))
        return Tolerance(float(entry.get("atol", 0.0)), float(entry.get("rtol", 0.0)))

    def rules(table, where, default_required):
        default = tol(table["default"], f"{where}default") if "default" in table else (
            Tolerance(1e-9, 1e-9) if default_required else None)
        units = {u: tol(e, f"{where}units.{u}") for u, e in table.get("units", {}).items()}
        patterns = {p: tol(e, f"{where}variables.{p}") for p, e in table.get("variables", {}).items()}
        return default, units, patterns

    scenarios = {name: Tolerances(*rules(t, f"scenarios.{name}.", False))
                 for name, t in data.get("scenarios", {}).items()}
    return Tolerances(*rules(data, "", True), scenarios)


@dataclass(frozen=True)
class Results:
    """Recorded results: time, named columns, and (if known) units and run status."""

    time: np.ndarray
    columns: dict[str, np.ndarray]
    units: dict[str, str]
    status: str | None = None
    source: str = ""


def read_results(path: str | Path) -> Results:
    """A results.csv, a run directory holding one, or a golden .npz."""
    path = Path(path)
    if path.is_dir():
        path = path / "results.csv"
    if not path.is_file():
        raise ScenarioError(Problem(str(path), "", "results file not found"))
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            names = meta["names"]
            data = z["data"]
        return Results(data[:, 0], {n: data[:, i + 1] for i, n in enumerate(names)},
                       meta.get("units", {}), meta.get("status"), str(path))
    with open(path, encoding="utf-8", newline="") as f:
        header = next(csv.reader(f), [])       # quoted names may hold commas and quotes
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if not header or header[0] != "time":
        raise ScenarioError(Problem(str(path), "", "first column must be 'time'"))
    units, status = {}, None
    manifest = path.parent / "manifest.json"
    if manifest.is_file():
        meta = json.loads(manifest.read_text())
        status = meta.get("status")
        units = meta.get("units", {})
    return Results(data[:, 0], {n: data[:, i] for i, n in enumerate(header) if i}, units, status, str(path))


@dataclass(frozen=True)
class Deviation:
    name: str
    max_abs: float           #: largest |actual - reference|
    time: float              #: when it happens
    allowed: float           #: the tube's half width there
    worst_ratio: float       #: max over samples of deviation / tube width (<= 1 passes)
    worst_time: float
    passed: bool
    missing: bool = False


def renamed(name: str, available, renames: dict[str, list[str]]) -> str | None:
    """The column of ``available`` that holds ``name`` under a newer variable name: for
    ``instance.old`` with ``old`` in ``renames``, the first ``instance.new`` present."""
    if "." not in name:
        return None
    instance, variable = name.split(".", 1)
    for new in renames.get(variable, ()):
        if f"{instance}.{new}" in available:
            return f"{instance}.{new}"
    return None


def compare(actual: Results, reference: Results, tolerances: Tolerances,
            renames: dict[str, list[str]] | None = None) -> list[Deviation]:
    """Per variable of the reference: largest deviation, when, and pass/fail.

    The time grids must agree (same simulation, same record interval); a variable
    missing from ``actual`` fails, unless ``renames`` (former variable name -> its newer
    names) says under which name ``actual`` has it: results written before a rename
    compare with results written after.
    """
    n = len(reference.time)
    if len(actual.time) < n or not np.allclose(actual.time[:n], reference.time, rtol=0, atol=1e-12):
        # different grids: the run ended early, or it is not the same experiment
        t_end = float(actual.time[-1]) if len(actual.time) else math.nan
        return [Deviation("time", math.inf, t_end, 0.0, math.inf, t_end, False,
                          missing=len(actual.time) < n)]
    out = []
    for name, ref in reference.columns.items():
        key = name if name in actual.columns else renamed(name, actual.columns, renames or {})
        if key is None:
            out.append(Deviation(name, math.inf, math.nan, 0.0, math.inf, math.nan, False, missing=True))
            continue
        act = actual.columns[key][:n]
        tol = tolerances.of(name, reference.units.get(name))
        dev = np.abs(act - ref)
        width = tol.atol + tol.rtol * np.abs(ref)
        bad = ~np.isfinite(act) & np.isfinite(ref)
        dev = np.where(bad, np.inf, np.nan_to_num(dev, nan=0.0))
        i = int(np.argmax(dev))
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(width > 0, dev / width, np.where(dev > 0, np.inf, 0.0))
        j = int(np.argmax(ratio))
        out.append(Deviation(name, float(dev[i]), float(reference.time[i]), float(width[i]),
                             float(ratio[j]), float(reference.time[j]), bool(ratio[j] <= 1.0)))
    return out


def report(deviations: list[Deviation], label: str = "", only_failures: bool = False) -> str:
    """A table: variable, largest deviation, when, allowed there, pass/fail."""
    lines = []
    head = f"{'variable':44s} {'max |dev|':>12s} {'at t [s]':>10s} {'allowed':>11s}  result"
    lines.append(head)
    for d in deviations:
        if only_failures and d.passed:
            continue
        if d.missing:
            what = "ended early" if d.name == "time" else "missing"
            lines.append(f"{d.name:44s} {what:>12s} {d.time:10.4g} {'':>11s}  FAIL")
            continue
        verdict = "ok" if d.passed else f"FAIL (x{d.worst_ratio:.3g} at t = {d.worst_time:.6g} s)"
        lines.append(f"{d.name:44s} {d.max_abs:12.4g} {d.time:10.6g} {d.allowed:11.3g}  {verdict}")
    failed = [d for d in deviations if not d.passed]
    summary = f"{label}: " if label else ""
    summary += (f"{len(failed)} of {len(deviations)} variables outside their tolerance" if failed
                else f"all {len(deviations)} variables within tolerance")
    return "\n".join(lines + [summary])


def first_failure(deviations: list[Deviation], label: str) -> str | None:
    """One sentence naming the worst failing variable, its time and deviation."""
    failed = [d for d in deviations if not d.passed]
    if not failed:
        return None
    d = max(failed, key=lambda x: x.worst_ratio)
    if d.missing and d.name == "time":
        return f"{label}: the new run ended at t = {d.time:.6g} s, before the reference"
    if d.missing:
        return f"{label}: {d.name} missing from the new results"
    return (f"{label}: {d.name} deviates by {d.max_abs:.6g} at t = {d.time:.6g} s "
            f"(allowed {d.allowed:.3g}; worst {d.worst_ratio:.3g}x the tube at t = {d.worst_time:.6g} s); "
            f"{len(failed)} variable(s) fail")


def plot_failures(actual: Results, reference: Results, deviations: list[Deviation], out_dir: Path,
                  tolerances: Tolerances) -> list[Path]:
    """One PNG per failing variable: reference with its tube, and the new result."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    n = len(reference.time)
    for d in deviations:
        if d.passed or d.missing or d.name not in reference.columns:
            continue
        ref = reference.columns[d.name]
        tol = tolerances.of(d.name, reference.units.get(d.name))
        width = tol.atol + tol.rtol * np.abs(ref)
        fig, ax = plt.subplots(figsize=(7.5, 4), layout="constrained")
        ax.fill_between(reference.time, ref - width, ref + width, color="0.85", label="tolerance tube")
        ax.plot(reference.time, ref, color="0.3", label="reference")
        ax.plot(reference.time, actual.columns[d.name][:n], color="C3", lw=1, label="new")
        ax.axvline(d.worst_time, color="C3", ls=":", lw=0.8)
        ax.set_title(f"{d.name}: max deviation {d.max_abs:.3g} at t = {d.time:.4g} s")
        ax.set_xlabel("time [s]")
        ax.legend(fontsize="small")
        path = out_dir / (d.name.replace("[", "_").replace("]", "").replace(".", "_") + ".png")
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written
