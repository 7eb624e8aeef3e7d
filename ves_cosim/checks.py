"""Scenario rules that need the physics, applied when a scenario loads.

The master copies values and knows nothing of what they mean. Some parameters of
different instances must agree because one component derives something from another's
number; the scenario states that with a shared parameter (``[parameters.<name>]``, bound
into both), and this module refuses a scenario where they disagree, naming both
instances, before anything runs.
"""
from __future__ import annotations

from master.errors import Problem
from master.scenario import Scenario

#: Components whose instances are the leg loops a controller commands.
_ACTUATORS = ("actuators", "actuators_c")


def _value(scenario: Scenario, instance: str, name: str):
    """The value an instance's parameter will have: the scenario's, else the FMU's start."""
    inst = scenario.instances[instance]
    if name in inst.parameters:
        return float(inst.parameters[name])
    var = inst.variables.get(name)
    return None if var is None or var.start in (None, "") else float(var.start)


def _where(scenario: Scenario, instance: str, name: str) -> str:
    for shared in scenario.shared:
        if any(r.instance == instance and r.variable == name for r in shared.targets):
            return f"parameters.{shared.name}"
    if name in scenario.instances[instance].parameters:
        return f"instances.{instance}.parameters.{name}"
    return f"instances.{instance}"


def leg_gain_problems(scenario: Scenario) -> list[Problem]:
    """A controller derives its position-error limit from ``leg.kp``, the Kp of the legs
    it commands (components/controller/safety.py): it must equal that actuators
    instance's ``kp``."""
    problems = []
    for con in scenario.connections:
        src, dst = con.source, con.target
        if not (src.variable == "leg.command[1]" and dst.variable == "leg.command[1]"):
            continue
        controller, actuators = src.instance, dst.instance
        if (scenario.instances[controller].component != "controller"
                or scenario.instances[actuators].component not in _ACTUATORS):
            continue
        kp_controller = _value(scenario, controller, "leg.kp")
        kp_legs = _value(scenario, actuators, "kp")
        if kp_controller is None or kp_legs is None or kp_controller == kp_legs:
            continue
        problems.append(Problem(
            str(scenario.path), _where(scenario, actuators, "kp"),
            f"{actuators}.kp = {kp_legs:g} but {controller}.leg.kp = {kp_controller:g}: the controller "
            f"derives its position-error limit from the Kp of the legs it commands, so '{controller}' "
            f"and '{actuators}' must use one gain; bind both to one shared parameter, e.g. "
            f"[parameters.leg_kp] value = {kp_legs:g}, bind = [\"{actuators}.kp\", \"{controller}.leg.kp\"]"))
    return problems


def check(scenario: Scenario) -> list[Problem]:
    """Every rule of this module."""
    return leg_gain_problems(scenario)
