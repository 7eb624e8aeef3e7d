"""An FMI co-simulation master: FMI only, no physics.

Public API: ``load``, ``simulate``, ``run`` (see ``master.api``) and the errors in
``master.errors``. Built-in components come from a component resolver the caller passes
or an installed application registers (``master.resolver``); FMUs given by path need
none. The ``ves-cosim`` command is the application's (``ves_cosim.cli``).
"""
from .api import RunResult, load, run, simulate
from .errors import ExitCode, ScenarioError, SimulationError, StopConditionMet, VesError

__all__ = ["load", "simulate", "run", "RunResult", "ExitCode", "ScenarioError",
           "SimulationError", "StopConditionMet", "VesError"]
