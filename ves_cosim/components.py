"""The component resolver of the built-in components (registered for the master under the
entry-point group ``master.component_resolvers``, see ``pyproject.toml``)."""
from __future__ import annotations

import os
from pathlib import Path


class BuiltinComponents:
    """Resolves ``component = "<name>"`` to the built FMU in ``fmu_dir`` (a path or a
    string), building it first when it is missing or stale, and checks the rules of
    :mod:`.checks`. The builders and the checks are imported on first use: a scenario of
    other tools' FMUs loads without importing any of the physics."""

    def __init__(self, fmu_dir: str | os.PathLike | None = None):
        self.fmu_dir = Path(fmu_dir) if fmu_dir is not None else None

    def resolve(self, component: str, fmi: str) -> Path:
        from master.resolver import ComponentUnavailable

        from . import builders
        from .builders.native import NoCompiler
        try:
            path = builders.ensure_built(component, fmi, self.fmu_dir)
        except NoCompiler as exc:
            # no silent substitution: the user chose the native FMU, so say what to do
            twin = builders.PYTHON_TWINS.get(component)
            instead = f', or use component = "{twin}" (the Python FMU of the same model)' if twin else ""
            raise ComponentUnavailable(
                f"component '{component}' is a native C FMU compiled on this machine, but {exc}: install a "
                f"C compiler (e.g. gcc), set CC to one{instead}") from None
        builders.share_host_modules(component, fmi, path)
        return path

    def check(self, scenario) -> list:
        if not any(inst.component for inst in scenario.instances.values()):
            return []       # the rules are about built-in components; none is used
        from . import checks
        return checks.check(scenario)

    def refine(self, scenario):
        """The scenario's specification with the emulation rule's modes settled where a
        controller asks for them (``modal.modes = -1``, :func:`.emulation.rule_overrides`),
        or None when none does."""
        if not any(inst.component for inst in scenario.instances.values()):
            return None
        from . import checks
        return checks.refined(scenario)

    def warnings(self, scenario) -> list:
        if not any(inst.component for inst in scenario.instances.values()):
            return []
        from . import checks
        return checks.warnings(scenario)


def default() -> BuiltinComponents:
    """The entry point's factory: FMUs in ``$VES_FMU_DIR`` or ``fmus/``."""
    return BuiltinComponents()
