"""Helpers of the sweep tests: probe scenarios and sweep files written on the fly, the
command run in this process or as a child (for the signal tests)."""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from conftest import ROOT, probe_system


def probe_scenario(folder: Path, stop: str = "1", **a_parameters) -> Path:
    """Probe ``a`` (with ``a_parameters``) driving probe ``b`` at 1 kHz, ``a.y`` and
    ``b.u_seen`` recorded."""
    a = {"step": "0.001", **({"parameters": a_parameters} if a_parameters else {})}
    spec = probe_system({"a": a, "b": {"step": "0.001"}}, [("a.y", "b.u")], stop=stop,
                        record=("a.y", "b.u_seen"))
    path = Path(folder) / "probe.toml"
    path.write_text(spec.to_toml(), encoding="utf-8")
    return path


#: probe ``a``'s offset x slope over 4 x 4 values (16 runs of :func:`probe_scenario`)
PROBE_GRID = """
[sweep]
scenario = "probe.toml"
[[grid]]
key = "a.offset"
values = [0.0, 1.0, 2.0, 3.0]
[[grid]]
key = "a.slope"
values = [0.0, 0.001, 0.002, 0.003]
"""


def write_sweep(folder: Path, text: str, name: str = "sweep") -> Path:
    path = Path(folder) / f"{name}.toml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def sweep(path: Path, out: Path, *options: str) -> int:
    """``ves-cosim sweep`` in this process; its exit code."""
    from ves_cosim.cli import main
    return main(["sweep", str(path), "--out", str(out), *options])


def sweep_process(path: Path, out: Path, *options: str) -> subprocess.Popen:
    """``ves-cosim sweep`` as a child process (stdout and stderr piped)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-m", "ves_cosim.cli", "sweep", str(path), "--out", str(out), *options],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def table(out: Path) -> list[dict]:
    with open(Path(out) / "summary.csv", newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def records(out: Path) -> dict[str, dict]:
    """Every run's record by its folder name (the key)."""
    return {p.parent.name: json.loads(p.read_text()) for p in (Path(out) / "runs").glob("*/sweep.json")}
