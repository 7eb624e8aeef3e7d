"""Variable tables (name, causality, type, unit, start, description) from model descriptions.

The docs' FMU tables are generated with this (``ves-cosim describe --all``), so they always
match the built FMUs.
"""
from __future__ import annotations

from pathlib import Path

from .fmi import FmuFile


def variable_table(fmu: str | Path) -> str:
    """The variable table of an FMU file, as markdown."""
    f = FmuFile(Path(fmu))
    md = f.model_description
    order = {"parameter": 0, "input": 1, "output": 2}
    rows = sorted(f.variables.values(), key=lambda v: (order.get(v.causality, 3), v.vr))
    lines = [f"## `{md.modelName}` (FMI {f.fmi_version})", "", md.description or "", ""]
    lines.append("| name | causality | type | unit | start | description |")
    lines.append("|---|---|---|---|---|---|")
    for v in rows:
        lines.append(f"| `{v.name}` | {v.causality} | {v.type} | {v.unit or ''} | "
                     f"{'' if v.start is None else v.start} | {v.description or ''} |")
    return "\n".join(lines)
