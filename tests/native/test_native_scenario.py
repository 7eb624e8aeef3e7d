"""The native FMU swapped into the report's z-sine run (scenarios/trajectory_z_sine.toml) by
one line, ``fmu = "..."`` in place of ``component = "actuators"``: the same results as with
the Python FMU.

Quantization is on (the scenario's default), so the leg counts the controller reads are
integers: with exactly equal counts the controller, a Python FMU in both runs, computes
exactly equal commands and safety states, and the actuator outputs differ only by the
round-off of the continuous parts (metric of native_support, tolerance 1e-12). A count
differing by one would show as a different leg command (none does).
"""
from __future__ import annotations

import re

import numpy as np
import pytest

import master
from conftest import ROOT, load_analysis
from ves_cosim.builders import native

from native_support import full_scales

SCENARIO = ROOT / "scenarios" / "trajectory_z_sine.toml"
tracking = load_analysis("tracking")


def swapped_in(tmp_path):
    text = SCENARIO.read_text()
    fmu = native.build_native_actuators()
    pattern = r'(\[instances\.actuators\]\n)component = "actuators"'
    new, n = re.subn(pattern, lambda m: m[1] + f'fmu = "{fmu.as_posix()}"', text)
    assert n == 1, "the scenario no longer has the line to swap"
    assert len(new.splitlines()) == len(text.splitlines())
    assert sum(a != b for a, b in zip(new.splitlines(), text.splitlines())) == 1  # one line changed
    path = tmp_path / "trajectory_z_sine_native.toml"
    path.write_text(new)
    return path


@pytest.mark.slow
def test_z_sine_with_the_native_fmu_gives_the_python_fmus_results(tmp_path):
    native_run = master.simulate(swapped_in(tmp_path))
    python_run = master.simulate(SCENARIO)
    assert native_run.dtype.names == python_run.dtype.names
    assert np.array_equal(native_run["time"], python_run["time"]) and len(native_run) == 301
    scales = full_scales({})
    for name in native_run.dtype.names[1:]:
        a, b = native_run[name], python_run[name]
        if name.startswith("controller."):
            assert np.array_equal(a, b), name
        else:
            var = name.split(".", 1)[1]
            dev = np.max(np.abs(a - b) / np.maximum(np.abs(b), scales[var]))
            assert dev <= 1e-12, f"{name}: {dev:.3e}"
    assert np.all(native_run["controller.safety.ok"] == 1)
    # and the run is the report's: the platform tracks the z sine with the README's lag
    tr = tracking.tracking(native_run["time"], native_run["controller.command.pose[3]"],
                           native_run["actuators.platform.pose[3]"], 0.5)
    lag_ext = tracking.linear_prediction(0.5, "extend")[1]
    lag_ret = tracking.linear_prediction(0.5, "retract")[1]
    assert lag_ext < tr.lag_deg < lag_ret
