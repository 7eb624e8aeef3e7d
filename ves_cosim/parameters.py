"""A scenario instance's settings, through its component's own typed parameters.

The one place the application turns what a scenario sets into what a component means:
``instance_parameters`` asks the component (``components.registry.parameters_of``) to
build its core's parameters from the instance's values, as its FMU would at that step.
Nothing else here reads a parameter by its FMI name or a scenario's text; an instance of
an FMU given by path (another tool's) has no typed parameters: None.
"""
from __future__ import annotations

from components.registry import COMPONENTS, TWINS, parameters_of


def is_builtin(instance) -> bool:
    """Whether the instance is a built-in component (or its native twin)."""
    return instance.component is not None and TWINS.get(instance.component, instance.component) in COMPONENTS


#: The typed parameters built for the last scenario asked about: [scenario, {name: params}].
#: Loading a scenario asks for them three times (the checks, the emulation rule's modes,
#: its warnings) and ``run``'s stability prediction once more; a scenario never changes once
#: built (master.scenario.Scenario), and the parameter objects are frozen. A refusal is not
#: kept: it is raised anew each time.
_LAST: list = [None, {}]


def instance_parameters(scenario, name: str):
    """The typed parameters of instance ``name`` (its core's), or None for another tool's FMU."""
    inst = scenario.instances[name]
    if not is_builtin(inst):
        return None
    if _LAST[0] is not scenario:
        _LAST[:] = [scenario, {}]
    built = _LAST[1]
    if name not in built:
        built[name] = parameters_of(inst.component, dict(scenario.values_to_set(name)), float(inst.step))
    return built[name]


def component_parameters(component: str, values: dict, period_s: float):
    """The typed parameters of a built-in ``component`` for parameter ``values`` (the rest:
    its start values) at step ``period_s``."""
    return parameters_of(component, values, period_s)
