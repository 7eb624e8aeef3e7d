"""Former variable names of the built-in components, from their adapters' variable tables
(``Var.aliases``): the same table the FMUs' aliases come from, so ``ves-cosim compare``
and the regression suite match results written before a rename with results after it."""
from __future__ import annotations

from components.registry import COMPONENTS

from .builders.pythonfmu import adapter_class


def former_names() -> dict[str, list[str]]:
    """Former variable name -> the current names it became (one per component that renamed it)."""
    table: dict[str, list[str]] = {}
    for component in sorted(COMPONENTS):
        for var in adapter_class(component).VARIABLES:
            for alias in var.aliases:
                if var.name not in table.setdefault(alias, []):
                    table[alias].append(var.name)
    return table
