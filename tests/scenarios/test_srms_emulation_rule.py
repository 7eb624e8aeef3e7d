"""The rule that picks the modes the VES emulates (ves_cosim/emulation.py), read from a
scenario through the components' typed parameters, and the warning before a run whose
modes appendix E's E.20 says the sampled loop cannot hold."""
from __future__ import annotations

import numpy as np
import pytest

import master
from components.manipulator import trajectory as tr
from components.manipulator.model import load_robot
from components.modal.structure import ModalSelection, ModalSource
from components.stewart.geometry import load_geometry
from components.stewart.servo_params import ServoParams
from conftest import ROOT, edit, load_analysis
from master.spec import ScenarioSpec
from ves_cosim import emulation

SERVO = ServoParams.from_geometry(load_geometry())          # Kp 8500, filter 1 on the reference
#: The modes the VES scenarios emulated when they listed them by hand (3 for the PUMA, 2 or 3
#: for the DOSS): what the rule, computing the legs' bandwidth, must still select at Kp 8500.
COMMITTED_MODES = {"unberth_puma560": 3, "low_hover_puma560": 3, "deploy_puma560": 3, "capture_puma560": 3,
                   "unberth_doss": 2, "low_hover_doss": 2, "deploy_doss": 3, "capture_doss": 2}


def _case(configuration, robot, joint, plates=True):
    model = load_robot(robot)
    motions = [tr.hold(0.0)] * model.n
    motions[joint] = tr.quintic(0.0, np.radians(30.0), 0.0, 5.0)
    return emulation.EmulationCase(ModalSelection(ModalSource(configuration), emulation.RULE_MODES), model,
                                   tr.make_trajectory(model, motions), 15.0, 100.0, SERVO,
                                   plates_fed_back=plates)


def test_the_rule_keeps_the_modes_below_the_legs_bandwidth_and_drops_until_e20_holds():
    v = emulation.rule_modes(_case("unberth", "puma560", 0, plates=False))
    assert v.n_modes == 3 and max(v.frequencies_hz) <= v.leg_bandwidth_hz and v.follows_rule
    doss = _case("capture", "doss", 2, plates=False)
    assert not emulation.verdict(doss, modes=3, max_frequency_hz=0.0).stable   # the third mode breaks E.20
    v = emulation.rule_modes(doss)
    assert v.n_modes == 2 and v.stable
    # the plates above the load cells count unless compensated: they raise R's eigenvalues
    with_plates = emulation.verdict(_case("capture", "doss", 2), modes=2, max_frequency_hz=0.0)
    assert with_plates.max_eigenvalue > v.max_eigenvalue


@pytest.mark.parametrize("case", sorted(COMMITTED_MODES))
def test_every_ves_scenario_asks_for_the_rule_and_gets_the_committed_modes(case):
    path = ROOT / "scenarios" / f"srms_{case}_ves.toml"
    assert ScenarioSpec.from_file(path).to_dict()["instances"]["controller"]["parameters"]["modal.modes"] == -1
    scenario = master.load(path)
    (v,) = emulation.scenario_verdicts(scenario).values()
    assert v.follows_rule and v.n_modes == COMMITTED_MODES[case], (case, str(v))
    settled = scenario.spec.to_dict()["instances"]["controller"]["parameters"]
    assert settled["modal.modes"] == COMMITTED_MODES[case] and settled["modal.max_frequency"] == 0.0


def test_the_legs_bandwidth_follows_kp_and_matches_the_measured_one_at_half_kp():
    """Rule 1's bandwidth is computed from the scenario's servo: at Kp 4250 within 5 % of
    what analysis/leg_bandwidth.py measures on the nonlinear servo (the slower, retracting
    direction); at Kp 8500 the 1.91 Hz the rule once froze."""
    lb = load_analysis("leg_bandwidth")
    half = ServoParams.from_geometry(load_geometry(), kp=4250.0)
    measured = min(lb.measure_bandwidth(half, d) for d in ("extend", "retract"))
    assert emulation.leg_bandwidth_hz(half) == pytest.approx(measured, rel=0.05)
    assert emulation.leg_bandwidth_hz(SERVO) == pytest.approx(1.91, abs=0.01)
    assert emulation.leg_bandwidth_hz(half) < 0.75 * emulation.leg_bandwidth_hz(SERVO)


def test_at_half_kp_the_scenario_keeps_fewer_modes(tmp_path):
    """The scenario's Kp (the shared leg.kp of the controller and the actuators) reaches the
    rule: at Kp 4250 the legs are slower and the capture PUMA case keeps fewer modes."""
    spec = ScenarioSpec.from_file(ROOT / "scenarios" / "srms_capture_puma560_ves.toml")
    half = spec.with_overrides({"controller.leg.kp": 4250.0, "actuators.kp": 4250.0})
    (v,) = emulation.scenario_verdicts(master.load(half)).values()
    assert v.leg_bandwidth_hz < 1.5 and v.n_modes < COMMITTED_MODES["capture_puma560"]
    assert max(v.frequencies_hz) <= v.leg_bandwidth_hz


def test_a_case_violating_e20_is_warned_about_before_the_run():
    spec = ScenarioSpec.from_file(ROOT / "scenarios" / "srms_capture_doss_ves.toml")
    spec = spec.with_overrides({"controller.modal.modes": 3, "controller.compensate.plates": False})
    sc = master.load(spec)
    (w,) = sc.warnings
    assert w.key == "instances.controller.parameters" and "E.20" in w.message and "UNSTABLE" in w.message


def test_a_robot_compensation_without_the_joint_angles_connected_is_refused():
    """compensate.robot carries the robot at its joint angles: the controller declares the
    robot.q inputs it needs, and a scenario that does not connect them is refused at load."""
    spec = ScenarioSpec.from_file(ROOT / "scenarios" / "srms_capture_doss_ves.toml")
    data = spec.with_overrides({"controller.compensate.robot": True}).to_dict()
    data["connections"] = [c for c in data["connections"] if "robot.q" not in str(c.get("to", ""))]
    with pytest.raises(master.ScenarioError) as e:
        master.load(ScenarioSpec(data, spec.path, spec.base_dir))
    assert "controller.compensate.robot" in str(e.value) and "robot.q[1]" in str(e.value)


def test_a_robot_compensation_without_an_emulated_structure_is_refused_naming_it():
    spec = ScenarioSpec.from_file(ROOT / "scenarios" / "srms_capture_doss_ves.toml")
    spec = spec.with_overrides({"controller.compensate.robot": True, "controller.modal.configuration": ""})
    with pytest.raises(master.ScenarioError) as e:
        master.load(spec)
    assert "compensate.robot" in str(e.value) and "an emulated structure" in str(e.value)


def test_the_rules_placeholder_is_refused_by_the_controller_where_nobody_settles_it():
    """``modal.modes = -1`` is the application's to settle: a master that does not (here the
    built-in FMUs without ves-cosim's resolver hooks) gets the controller's refusal at its
    set-up, saying what to give instead."""
    from conftest import FmusOnly
    spec = ScenarioSpec.from_file(ROOT / "scenarios" / "srms_capture_doss_ves.toml").with_overrides(
        {"simulation.stop": 0.02})
    with pytest.raises(master.SimulationError) as e:
        master.simulate(master.load(spec, FmusOnly()))
    assert e.value.instance == "controller" and "modal.modes = -1" in str(e.value)
    assert master.simulate(master.load(spec)).shape[0] > 0       # settled by ves-cosim, it runs
