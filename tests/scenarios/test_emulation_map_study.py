"""Study 2, can the VES emulate it (sweeps/emulation_map_*.toml, analysis/emulation_map.py):
the classes every point falls in, the sweep's points paired with their direct runs, and a
reduced grid run end to end."""
from __future__ import annotations

import pytest

from conftest import ROOT, load_analysis
from ves_cosim.cli import main
from ves_cosim.sweep import read_sweep
from ves_cosim.sweep.summary import read_table

ROBOTS = ("puma560", "doss")
OK = {"status": "ok", "message": "completed at t = 9 s", "stability.verdict": "stable", "stability": "-0.2",
      "stability.frequency_hz": "0.3", "loop_mode.class": "decaying", "loop_mode": "-0.5", "adc_peak": "9000"}


def _sweep(robot: str):
    return read_sweep(ROOT / "sweeps" / f"emulation_map_{robot}.toml")


@pytest.mark.parametrize("row, expected", [
    ({"status": "failed", "message": "an FMU returned NaN"}, "failed"),
    ({"stability.verdict": "unstable", "stability": "0.4", "stability.frequency_hz": "2.7"}, "unstable"),
    ({"loop_mode.class": "growing", "loop_mode": "0.3"}, "unstable"),
    ({"status": "stopped", "message": "stopped at t = 2 s: controller.safety.ok == false "
                                      "(controller.safety.code = 1 (velocity))"}, "outside the envelope"),
    ({"adc_peak": "32767"}, "outside the envelope"),
    ({"fidelity.faithful": "true", "fidelity.peak_ratio": "1.02", "fidelity.correlation": "0.99",
      "fidelity.frequency_error": "0.01", "fidelity.damping_error": "0.1"}, "faithful"),
    ({"fidelity.faithful": "false", "fidelity.peak_ratio": "0.7", "fidelity.correlation": "0.9",
      "fidelity.frequency_error": "0.01", "fidelity.damping_error": "2.0"}, "unfaithful"),
    ({}, "ran"),
])
def test_every_point_gets_one_class_in_the_documented_order(row, expected):
    script = load_analysis("emulation_map")
    cls, why = script.classify({**OK, **row})
    assert cls == expected and why
    if expected == "outside the envelope" and "status" in row:
        assert why == "safety stop: velocity"


def test_a_predicted_instability_is_unstable_even_when_a_safety_check_stopped_the_run():
    script = load_analysis("emulation_map")
    row = {**OK, "status": "stopped", "message": "(controller.safety.code = 1)", "stability.verdict": "unstable"}
    assert script.classify(row)[0] == "unstable"


@pytest.mark.parametrize("robot, joint", [("puma560", 1), ("doss", 3)])
def test_each_point_is_paired_with_the_direct_run_of_the_same_motion_payload_and_configuration(robot, joint):
    sweep = _sweep(robot)
    points = sweep.points()
    assert len(points) == 4 * 4 * 2 * max(1, len({p.columns.get("case") for p in points}))
    for p in points[::7]:
        ves, direct = sweep.spec_of(p).to_dict(), sweep.reference_of(p).to_dict()
        vp, dp = ves["instances"]["robot"]["parameters"], direct["instances"]["robot"]["parameters"]
        assert dp[f"joint.duration[{joint}]"] == vp[f"joint.duration[{joint}]"] == p.columns["motion_time"]
        assert dp["payload.mass"] == vp["payload.mass"] == ves["instances"]["controller"]["parameters"]["payload.mass"]
        assert direct["instances"]["srms"]["parameters"]["modal.configuration"] == \
            ves["instances"]["controller"]["parameters"]["modal.configuration"]
        assert direct["simulation"]["stop"] == ves["simulation"]["stop"] == pytest.approx(p.columns["motion_time"] + 8)
