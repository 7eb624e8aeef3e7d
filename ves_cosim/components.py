"""The component resolver of the built-in components (registered for the master under the
entry-point group ``master.component_resolvers``, see ``pyproject.toml``)."""
from __future__ import annotations

from pathlib import Path

from . import builders, checks


class BuiltinComponents:
    """Resolves ``component = "<name>"`` to the built FMU in ``fmu_dir``, building it
    first when it is missing or stale, and checks the rules of :mod:`.checks`."""

    def __init__(self, fmu_dir: Path | None = None):
        self.fmu_dir = fmu_dir

    def resolve(self, component: str, fmi: str) -> Path:
        return builders.ensure_built(component, fmi, self.fmu_dir)

    def check(self, scenario) -> list:
        return checks.check(scenario)


def default() -> BuiltinComponents:
    """The entry point's factory: FMUs in ``$VES_FMU_DIR`` or ``fmus/``."""
    return BuiltinComponents()
