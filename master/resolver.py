"""Where built-in components come from: a component resolver, given by the caller.

The master knows FMI and nothing of the components a project ships. A scenario that says
``component = "actuators"`` needs a *component resolver*: an object with

- ``resolve(component, fmi) -> Path``: the FMU of that component for FMI version ``fmi``
  ("2.0" or "3.0"), built first if the resolver builds FMUs; raise ``KeyError`` with a
  message for a name it does not know, and :class:`ComponentUnavailable` with a message
  saying what to do when it knows the component but cannot provide its FMU here (say, a
  native FMU to compile and no compiler);
- optionally ``check(scenario) -> list[Problem]``: rules of the domain that the master
  cannot know (for example that two instances' parameters must agree); each problem
  names the file and the key, and the scenario is refused with all of them;
- optionally ``warnings(scenario) -> list[Problem]``: what deserves attention but does not
  refuse the scenario; they join its ``warnings`` (and are logged);
- optionally ``refine(scenario) -> ScenarioSpec | None``: a specification with values the
  domain settles from the whole scenario (for example the modes an emulation rule keeps,
  asked for by a placeholder value), or None when there is nothing to settle; the master
  then builds the scenario from that specification instead (once: the refined scenario is
  not refined again), and ``check`` and ``warnings`` see the refined one.

Callers pass one to :func:`master.load` (``components=``). Without one, the master looks
for a factory registered under the entry-point group :data:`ENTRY_POINT_GROUP` (an
installed application registers one in its ``pyproject.toml``) and calls it with no
arguments; with none registered, a scenario naming a built-in component is refused
(exit 2), naming the instance. FMUs given by path never need a resolver.
"""
from __future__ import annotations

import logging
from pathlib import Path
from typing import Protocol, runtime_checkable

ENTRY_POINT_GROUP = "master.component_resolvers"

_log = logging.getLogger(__name__)


class ComponentUnavailable(Exception):
    """A resolver knows the component but cannot provide its FMU on this machine; the
    message says why and what to do. The scenario is refused (exit 2) naming the instance."""


@runtime_checkable
class ComponentResolver(Protocol):
    def resolve(self, component: str, fmi: str) -> Path:
        """The FMU of a built-in component (KeyError for an unknown name)."""


def default_resolver() -> ComponentResolver | None:
    """The registered resolver (the first by entry-point name), or None if none is
    registered or it cannot be imported."""
    from importlib.metadata import entry_points   # only when the caller gives no resolver
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        try:
            return ep.load()()
        except Exception as exc:  # an uninstalled or broken application: no resolver
            _log.debug("component resolver %s (%s) unavailable: %s", ep.name, ep.value, exc)
    return None


def domain_problems(resolver, scenario) -> list:
    """The resolver's own checks of a loaded scenario (none if it has no ``check``)."""
    check = getattr(resolver, "check", None)
    return list(check(scenario)) if check is not None else []


def domain_refinement(resolver, scenario):
    """The resolver's refined specification of a loaded scenario (None: nothing to settle,
    or no ``refine``)."""
    refine = getattr(resolver, "refine", None)
    return refine(scenario) if refine is not None else None


def domain_warnings(resolver, scenario) -> list:
    """The resolver's warnings about a loaded scenario (none if it has no ``warnings``)."""
    warn = getattr(resolver, "warnings", None)
    return list(warn(scenario)) if warn is not None else []
