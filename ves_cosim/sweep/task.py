"""One run of a sweep as a task: its key, the run into its own folder, and its record.

**The key** of a run is the SHA-256 of its specification (the scenario text with every file
reference absolute, :meth:`master.spec.ScenarioSpec.to_toml`), the SHA-256 of every FMU it
instantiates and of every data file its parameters name (``{ path = ... }``), its reference
run's specification and files, and the version of the ``ves-cosim`` package. The run's
folder is ``runs/<key>/`` in the sweep's output folder, and the record of a finished run
(``sweep.json`` there, written by the process that dispatched it) carries the key: a rerun
of the sweep skips every run whose folder holds a complete record of its key, so a changed
FMU, data file or package version reruns the runs that use it and nothing else, and a
sweep interrupted half way resumes where it stopped.

**The record** (a dict, JSON) is what the summary table shows of a run: its status as the
run itself ended (``ok``, ``stopped``, ``terminated``, ``failed``, ``interrupted``), the
message, the metrics, the wall time and the host. A run is complete when its status is
ok, stopped, terminated or failed (failed runs are not retried unless asked:
``--rerun-failed``), and its record's metric definitions are the sweep's.
"""
from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path

from master.spec import ScenarioSpec

from .metrics import UNRECORDED, Signals, compute, stability_columns

RECORD = "sweep.json"
REFERENCE_FOLDER = "reference"
COMPLETE = ("ok", "stopped", "terminated", "failed")
#: statuses of a sweep that ends with exit 0
SUCCESS = ("ok", "stopped", "terminated")


@dataclass(frozen=True)
class Task:
    """What a worker needs to run one point (picklable: it travels to worker processes and
    to Dask workers)."""

    index: int
    key: str
    spec: ScenarioSpec
    folder: str                                 #: absolute path of the run's folder
    metrics: tuple = ()
    reference: ScenarioSpec | None = None
    plots: bool = False
    fmus: dict = field(default_factory=dict)    #: instance -> the SHA-256 the key was made with
    fmu_dir: str | None = None
    max_ticks: int = 10**9


@functools.lru_cache(maxsize=8)
def components_for(fmu_dir: str | None):
    from ..components import BuiltinComponents
    return BuiltinComponents(fmu_dir)


@functools.lru_cache(maxsize=1)
def package_version() -> str:
    from importlib import metadata
    try:
        return metadata.version("ves-cosim")
    except metadata.PackageNotFoundError:
        return "unknown"


@functools.lru_cache(maxsize=4096)
def _file_hash(path: str, size: int, mtime_ns: int) -> str:
    from master.fmi import sha256_of
    return sha256_of(Path(path))


def file_hash(path: Path) -> str | None:
    """The SHA-256 of a file (cached by path, size and modification time), None if absent."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return _file_hash(str(path), st.st_size, st.st_mtime_ns)


class Keys:
    """Computes run keys (module doc), resolving each built-in component once per sweep
    (which builds its FMU first if it is missing or stale, before any worker starts)."""

    def __init__(self, fmu_dir: str | None = None):
        self.components = components_for(fmu_dir)
        self._resolved: dict = {}

    def fmu_paths(self, spec: ScenarioSpec) -> dict[str, Path]:
        out = {}
        for name, inst in spec.data.get("instances", {}).items():
            if inst.get("fmu"):
                out[name] = (spec.base_dir / Path(inst["fmu"]).expanduser()).resolve()
            elif inst.get("component"):
                token = (inst["component"], str(inst.get("fmi", "2.0")))
                if token not in self._resolved:
                    self._resolved[token] = Path(self.components.resolve(*token))
                out[name] = self._resolved[token]
        return out

    def _part(self, spec: ScenarioSpec) -> tuple[dict, dict]:
        fmus = {name: file_hash(p) for name, p in self.fmu_paths(spec).items()}
        files = {p: file_hash(Path(p)) for p in _paths(spec.to_dict(), spec.base_dir)}
        return {"scenario": spec.to_toml(absolute=True), "fmus": fmus, "files": files}, fmus

    def key(self, spec: ScenarioSpec, reference: ScenarioSpec | None = None) -> tuple[str, dict]:
        """(the run's key, its FMUs' SHA-256 by instance)."""
        run, fmus = self._part(spec)
        content = {"run": run, "reference": self._part(reference)[0] if reference is not None else None,
                   "version": package_version()}
        digest = hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()
        return digest[:24], fmus


def _paths(data, base_dir: Path) -> list[str]:
    """Every ``{ path = ... }`` value in scenario data, absolute."""
    out = []
    if isinstance(data, dict):
        if set(data) == {"path"} and isinstance(data["path"], str):
            return [str((base_dir / Path(data["path"]).expanduser()).resolve())]
        for v in data.values():
            out += _paths(v, base_dir)
    elif isinstance(data, list):
        for v in data:
            out += _paths(v, base_dir)
    return out


def metrics_hash(metrics) -> str:
    return hashlib.sha256(json.dumps([m.as_dict() for m in metrics], sort_keys=True).encode()).hexdigest()[:16]


# -- in the worker ------------------------------------------------------------------------------

#: set by the worker's signal handler between runs (a signal during a run is the run's own)
STOP = {"signal": 0}


def run_task(task: Task) -> dict:
    """Run one point (in a worker process) and return its record; never raises for what
    the run does (a failed load, a failed run, a metric that cannot be computed: each is
    the record's status and message)."""
    start = time.perf_counter()
    record = {"index": task.index, "key": task.key, "status": "failed", "message": "", "metrics": {},
              "metrics_hash": metrics_hash(task.metrics), "host": socket.gethostname(),
              "pid": os.getpid(), "started_at": time.time()}
    try:
        if STOP["signal"]:
            record.update(status="interrupted", message="interrupted before the run started")
            return record
        checks: dict = {}
        signals, reference, notes = _run(task, record, checks)
        if record["status"] in SUCCESS:
            record["metrics"] = _metrics(task.metrics, signals, record["status"] == "stopped", reference, notes)
        for metric in task.metrics:     # a prediction is the scenario's, whatever the run did
            if metric.kind == "stability":
                record["metrics"].update(stability_columns(metric, checks.get("stability")))
        if notes:
            record["message"] += "; " + "; ".join(notes)
    except Exception as exc:        # a bug here must not end the worker, which serves other runs
        record.update(status="failed", message=f"internal error: {type(exc).__name__}: {exc}")
    finally:
        record["wall_s"] = time.perf_counter() - start
    return record


def _load(spec: ScenarioSpec, task: Task, folder: Path):
    import master
    from master.limits import Limits
    return master.load(spec, components=components_for(task.fmu_dir),
                       limits=Limits(max_ticks=task.max_ticks, output_folder=str(folder), write_folders=(str(folder),)))


def _execute(spec: ScenarioSpec, task: Task, folder: Path, expected: dict | None = None,
             checks: dict | None = None, warnings: list | None = None):
    """Run a scenario into ``folder``: (status, message, results or None). With ``checks``
    (a dict) the scenario's stability prediction goes into it, and into the run's manifest,
    as ``ves-cosim run`` puts it there; with ``warnings`` (a list) the scenario's warnings
    (key and message, without the point's file name) are appended to it."""
    from master import api
    from master.errors import StopConditionMet, VesError
    from master.interrupts import Interrupted
    try:
        scenario = _load(spec, task, folder)
        if warnings is not None:
            warnings.extend(f"{w.key}: {w.message}" if w.key else w.message for w in scenario.warnings)
        if expected:
            differ = [n for n, inst in scenario.instances.items() if n in expected and inst.fmu.sha256 != expected[n]]
            if differ:
                return "failed", (f"the FMU of {', '.join(differ)} on this worker ({socket.gethostname()}) is not the "
                                  "one the sweep's key was made with: install the same FMUs on every worker"), None
        if checks is not None:
            from ..stability import predict
            checks["stability"] = predict(scenario).as_dict()
        if STOP["signal"]:      # a signal during the load: the run does not start
            return "interrupted", "interrupted before the run started", None
        result = api.run(scenario, folder, plots=task.plots, exit_when_stuck=True, checks=checks)
    except StopConditionMet as exc:
        return "stopped", str(exc), exc.results
    except Interrupted as exc:
        return "interrupted", str(exc), None
    except VesError as exc:     # a failed run, a refused scenario, a write error
        return "failed", str(exc), None
    status, message = api.run_status(result.outcome)
    return status, message, result.results


def _run(task: Task, record: dict, checks: dict):
    folder = Path(task.folder)
    notes: list[str] = []
    reference = None
    if task.reference is not None:
        status, message, data = _execute(task.reference, task, folder / REFERENCE_FOLDER)
        if status == "interrupted":
            record.update(status=status, message=f"the reference run: {message}")
            return None, None, notes
        if data is None:
            notes.append(f"the reference run {status}: {message}")
        else:
            reference = Signals(data)
    wants = any(metric.kind == "stability" for metric in task.metrics)
    record["warnings"] = []
    status, message, data = _execute(task.spec, task, folder, task.fmus, checks if wants else None,
                                     record["warnings"])
    record.update(status=status, message=message)
    return (Signals(data) if data is not None else None), reference, notes


def _metrics(metrics, signals: Signals | None, tripped: bool, reference, notes: list[str]) -> dict:
    out = {}
    for metric in metrics:
        if metric.kind in UNRECORDED:
            continue
        try:
            if signals is None or signals.time.size == 0:
                raise ValueError("the run recorded no rows")
            out.update(compute(metric, signals, tripped, reference))
        except ValueError as exc:
            out.update({c: math.nan for c in metric.columns()})
            notes.append(f"metric {metric.name}: {exc}")
    return out


# -- records on disk ----------------------------------------------------------------------------

def read_record(folder: Path) -> dict | None:
    try:
        return json.loads((Path(folder) / RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def write_record(folder: Path, record: dict) -> None:
    """The record into the run's folder, whole or not at all (written aside, renamed)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / f".{RECORD}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(record, indent=1, default=_json_default, allow_nan=True) + "\n", encoding="utf-8")
    os.replace(tmp, folder / RECORD)


def _json_default(v):
    if hasattr(v, "item"):
        return v.item()
    raise TypeError(f"{type(v).__name__} in a record")


def complete(record: dict | None, key: str, mhash: str, rerun_failed: bool = False) -> bool:
    if record is None or record.get("key") != key or record.get("metrics_hash") != mhash:
        return False
    return record.get("status") in COMPLETE and not (rerun_failed and record.get("status") == "failed")
