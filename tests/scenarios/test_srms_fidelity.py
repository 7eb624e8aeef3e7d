"""The report 4.3 comparison's goal held where it is met: the VES's end-effector motion
against the direct simulation on the same modes, peak ratio within 0.8-1.25 and
correlation at least 0.9 over the significant coordinates (definitions:
ves_cosim/srms_comparison.py).

With the committed scenarios (the plates compensated, the robot's inertia fed back through
the measured wrench as on the hardware) no case meets it: the filtered, delayed inertial
feedback adds damping and the peaks fall to 0.66-0.87 of the direct ones (README). With
the robot carried in the admittance's augmented modal mass (``compensate.robot``) the
four DOSS cases and the PUMA 560's low hover meet it; the other three PUMA cases miss
(their sub-millimetre motion is where the gravity-compensation leak and the sensor noise
weigh most, README), so they are not held here. The stricter goal of the compensated
emulation (the legs' lag compensated too, scenarios/srms_<case>_ves_compensated.toml) is
test_srms_compensated.py's.
"""
from __future__ import annotations

import pytest

from ves_cosim import srms_comparison as sc

ROBOT_IN_THE_MODAL_MASS = (("controller", "compensate.robot", True),)
MEETS_THE_GOAL = ("unberth_doss", "low_hover_doss", "deploy_doss", "capture_doss", "low_hover_puma560")


@pytest.mark.slow
@pytest.mark.parametrize("case", MEETS_THE_GOAL)
def test_the_ves_with_the_robot_in_its_modal_mass_meets_the_goal(case):
    row = sc.figures(sc.simulate(case, overrides=ROBOT_IN_THE_MODAL_MASS))
    for kind, ratio, corr in zip(("translation", "rotation"), row.peak_ratio, row.correlation):
        assert 0.8 <= ratio <= 1.25, (case, kind, ratio)
        assert corr >= 0.9, (case, kind, corr)


@pytest.mark.slow
def test_the_committed_scenario_misses_it_by_the_damping_the_report_names():
    """The baseline the gain is measured from (read from the golden, no run): the VES's
    peaks fall short and its residual vibration is damped several times more than the
    direct simulation's, the report's 4.3 observation."""
    row = sc.figures(sc.simulate("unberth_doss"))
    assert max(row.peak_ratio) < 0.8
    assert row.damping["ves"] > 2 * row.damping["direct"]
