"""A built-in FMU run in the master's process uses the application's own ``components``
modules when it carries exactly their files (ves_cosim/builders/pythonfmu.py,
``share_host_modules``), and its own copy otherwise; the results are the same."""
from __future__ import annotations

import json
import subprocess
import sys

from conftest import ROOT

RUN = """
import json, sys
import components.controller.fmu
from master import api
from ves_cosim import builders
from ves_cosim.components import BuiltinComponents
if sys.argv[1] == "edited":     # every file the FMU carries newer than this process
    builders.pythonfmu._process_started = lambda: 0.0
scenario = api.load(sys.argv[2], components=BuiltinComponents())
result = api.run(scenario, sys.argv[3], plots=False)
libs = sorted(m for m in sys.modules if m.startswith("ves_controller_") and m.endswith("_lib"))
fmu = sys.modules[libs[0] + ".controller.fmu"]
print(json.dumps({"libs": libs, "shared": fmu is components.controller.fmu,
                  "copy_core": libs[0] + ".controller.core" in sys.modules,
                  "rows": len(result.outcome.data)}))
"""


def _run(how: str, scenario, out) -> dict:
    done = subprocess.run([sys.executable, "-c", RUN, how, str(scenario), str(out)], capture_output=True,
                          text=True, cwd=ROOT, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_an_fmu_of_the_applications_sources_uses_its_modules_and_else_its_own_copy(tmp_path):
    text = (ROOT / "scenarios" / "trajectory_z_sine.toml").read_text()
    assert "\nstop = 3\n" in text
    scenario = tmp_path / "z_sine.toml"
    scenario.write_text(text.replace("\nstop = 3\n", "\nstop = 0.2\n"))
    shared = _run("current", scenario, tmp_path / "shared")
    assert len(shared["libs"]) == 1 and shared["shared"] and not shared["copy_core"]
    own = _run("edited", scenario, tmp_path / "own")
    assert own["libs"] == shared["libs"] and not own["shared"] and own["copy_core"]
    assert shared["rows"] == own["rows"] > 0
    assert (tmp_path / "shared" / "results.csv").read_bytes() == (tmp_path / "own" / "results.csv").read_bytes()
