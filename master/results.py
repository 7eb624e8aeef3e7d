"""The run manifest, the scenario's plots and summaries (the row files: :mod:`.writers`)."""
from __future__ import annotations

import functools
import gc
import hashlib
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

from . import test_hooks
from .errors import StopConditionMet
from .matfile import column as read_column, release_heap
from .scenario import Scenario
from .timebase import format_time

_PACKAGES = ("ves-cosim", "numpy", "scipy", "fmpy", "pythonfmu", "pythonfmu3", "matplotlib", "libcosimpy")


@functools.lru_cache(maxsize=1)
def _installed_versions() -> tuple[tuple[str, str], ...]:
    # read once per process: each lookup parses a distribution's metadata (some 6 ms),
    # twice per run for eight packages, and the installed versions do not change under
    # a running process in any way a manifest could follow
    from importlib import metadata     # here: commands that write no manifest need none of it
    versions = {"python": sys.version.split()[0]}
    for p in _PACKAGES:
        try:
            versions[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            pass
    return tuple(versions.items())


def package_versions() -> dict[str, str]:
    """Python's version and those of the packages a run depends on (read once per process)."""
    return dict(_installed_versions())


def _listed(scenario: Scenario, files: list[str]) -> list[str]:
    """``files`` and the files the FMUs are told to write: by name inside the output
    folder, else by absolute path (so that the manifest lists every file a run writes)."""
    folder = Path(os.path.realpath(scenario.output_folder)) if scenario.output_folder is not None else None
    extra = []
    for path in scenario.output_paths().values():
        p = Path(path)
        name = p.relative_to(folder).as_posix() if folder is not None and folder in p.parents else path
        if name not in files and name not in extra:
            extra.append(name)
    return list(files) + extra


def _stop(outcome) -> dict | None:
    """The stop condition that ended the run, when, and the reported values."""
    error = outcome.error if outcome is not None else None
    if not isinstance(error, StopConditionMet):
        return None
    return {"condition": error.condition, "time": error.time, "report": dict(error.report)}


def _terminated(outcome) -> dict | None:
    """The FMU that asked to end the run (status "terminated"), its last successful time
    and the end of the step it asked in (the run's last row)."""
    request = outcome.terminated if outcome is not None else None
    if request is None:
        return None
    return {"instance": request.instance, "last_successful_time": request.last_successful_time,
            "step_start": request.step_start, "step_end": request.step_end}


def manifest(scenario: Scenario, status: str, message: str, files: list[str], outcome=None,
             checks: dict | None = None) -> dict:
    """Everything needed to reproduce or audit a run; ``outcome`` None while it runs;
    ``checks`` what the application checked before the run (e.g. its stability verdict)."""
    stats = outcome.stats if outcome is not None else None
    content = {
        "scenario": {
            "name": scenario.name,
            "path": str(scenario.path),
            "sha256": hashlib.sha256(scenario.text.encode()).hexdigest(),
            "text": scenario.text,
        },
        "status": status,
        "message": message,
        "start_time": float(scenario.start),
        "stop_time": float(scenario.stop),
        "end_time": outcome.end_time if outcome is not None else None,
        "base_step": format_time(scenario.base_step),
        "algorithm": scenario.algorithm,
        "order": scenario.order,
        "seed": scenario.seed,
        "record_interval": format_time(scenario.record_interval),
        "units": {str(r): scenario.variable(r).unit or "" for r in scenario.record},
        "shared_parameters": {s.name: {"value": s.value, "bound_to": [str(r) for r in s.targets]}
                              for s in scenario.shared},
        "instances": {
            name: {
                "component": inst.component,
                "fmu": str(inst.fmu.path),
                "fmi_version": inst.fmu.fmi_version,
                "guid": inst.fmu.guid,
                "sha256": inst.fmu.sha256,
                "step": format_time(inst.step),
                "decimation": inst.decimation,
                "parameters": inst.parameters,
                "steps_taken": stats.steps.get(name, 0) if stats else 0,
                "wall_time_inside_s": round(stats.inside_fmus.get(name, 0.0), 6) if stats else 0.0,
            }
            for name, inst in scenario.instances.items()
        },
        "packages": package_versions(),
        "machine": {"platform": platform.platform(), "processor": platform.machine(),
                    "python_implementation": platform.python_implementation()},
        "wall_time_s": round(stats.wall, 6) if stats else None,
        "initialization_s": round(stats.initialization, 6) if stats else None,
        "tick_loop": stats.loop if stats else None,
        "real_time": stats.pacing if stats else None,
        "rows": int(len(outcome.data)) if outcome is not None else 0,
        "summary": (summary(outcome.data, outcome.names, [str(r) for r in scenario.summarize])
                    if outcome is not None and len(outcome.data) else {}),
        "stop": _stop(outcome),
        "terminated": _terminated(outcome),
        "checks": dict(checks or {}),
        "output_files": scenario.output_paths(),
        "files": _listed(scenario, files),
    }
    return content


def write_manifest(folder, content: dict) -> None:
    """``manifest.json`` in the run's :class:`.output_folder.OutputFolder`, through a fresh
    temporary file and a rename: a reader (or a kill) never sees half of it."""
    folder.write_bytes("manifest.json", (json.dumps(content, indent=2, default=str) + "\n").encode("utf-8"))


def write_plots(folder, scenario: Scenario, data: np.ndarray, names: list[str]) -> list[str]:
    """One PNG per ``[[plots]]`` entry from the recorded rows ``data`` (time first, then
    ``names``), each written into the run's :class:`.output_folder.OutputFolder` under a
    temporary name and renamed into place; returns the file names written."""
    if not scenario.plots or len(data) == 0:
        return []
    column = {n: j for j, n in enumerate(names, start=1)}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    written = []
    t = read_column(data, 0)
    for plot in scenario.plots:
        test_hooks.reached("plot")
        fig, ax = plt.subplots(figsize=(7.5, 4.2), layout="constrained")
        for ref, label in zip(plot.signals, plot.labels):
            y = read_column(data, column[str(ref)])
            y *= plot.scale     # in place: the values of y * scale, without a second copy
            ax.plot(t, y, label=label)
            del y
        if plot.difference is not None:
            a, b = (read_column(data, column[str(r)]) for r in plot.difference)
            a -= b
            del b
            a *= plot.scale
            ax.plot(t, a, label=f"{plot.difference[0]} - {plot.difference[1]}")
            del a
        ax.set_title(plot.title)
        ax.set_xlabel(plot.xlabel)
        ax.set_ylabel(plot.ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        with folder.replace(plot.file) as f:
            fig.savefig(f, dpi=110, format="png")
        plt.close(fig)
        written.append(plot.file)
        # A figure of long lines holds a lot until it is collected: its lines' copies of the
        # data and the Agg renderer, whose rasterizer keeps its cells (some 50 MB for an
        # hour at 100 Hz). The figure sits in reference cycles, so without a collection
        # here the next figure's would come on top of this one's; then the C heap gives
        # the freed memory back to the system.
        del fig, ax
        gc.collect()
        release_heap()
    return written


def summary(data: np.ndarray, columns: list[str], names: list[str]) -> dict[str, dict[str, float]]:
    """Per variable of ``names``: mean, min, max, peak |x| and RMS over the recorded rows
    ``data`` (time first, then ``columns``)."""
    out = {}
    index = {n: j for j, n in enumerate(columns, start=1)}
    for n in names:
        x = read_column(data, index[n])
        out[n] = {"mean": float(np.mean(x)), "min": float(np.min(x)), "max": float(np.max(x)),
                  "peak": float(np.max(np.abs(x))), "rms": float(np.sqrt(np.mean(x * x)))}
    return out


def summary_table(stats: dict[str, dict[str, float]], units: dict[str, str]) -> str:
    lines = [f"{'variable':40s} {'unit':>6s} {'mean':>11s} {'min':>11s} {'max':>11s} {'peak':>11s} {'rms':>11s}"]
    for n, st in stats.items():
        lines.append(f"{n:40s} {units.get(n, ''):>6s} " + " ".join(f"{st[k]:11.4g}" for k in
                                                                     ("mean", "min", "max", "peak", "rms")))
    return "\n".join(lines)
