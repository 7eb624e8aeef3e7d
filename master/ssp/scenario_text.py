"""The scenario an archive amounts to, as TOML text: what the manifest of an SSP run keeps
(and hashes), so the run can be audited and reproduced as a plain scenario file."""
from __future__ import annotations

import json
import re
from pathlib import Path

def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "inf" if value > 0 else "-inf"
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):       # an inline table (a { path = ... } in an array of tables)
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")


def toml_text(data: dict) -> str:
    """TOML for the scenario data structure (tables, arrays of tables, scalars, lists)."""
    lines: list[str] = []

    def table(prefix: str, content: dict) -> None:
        scalars = {k: v for k, v in content.items() if not isinstance(v, dict)
                   and not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v))}
        if prefix:
            lines.append("")
            lines.append(f"[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for k, v in content.items():
            if isinstance(v, dict):
                table(f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k), v)
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for item in v:
                    lines.append("")
                    lines.append(f"[[{prefix + '.' if prefix else ''}{_toml_key(k)}]]")
                    for ik, iv in item.items():
                        lines.append(f"{_toml_key(ik)} = {_toml_value(iv)}")

    table("", data)
    return "\n".join(lines).lstrip("\n") + "\n"


def absolute_references(data: dict, base_dir: Path) -> dict:
    """Scenario ``data`` read from a file in ``base_dir`` with every relative file
    reference (an instance's ``fmu``, a ``{ path = ... }`` value anywhere) made absolute as
    the loader resolves it, so the data can be written to a file in another folder."""
    def absolute(v):
        if isinstance(v, dict):
            if set(v) == {"path"} and isinstance(v["path"], str):
                return {"path": str((base_dir / Path(v["path"]).expanduser()).resolve())}
            return {k: absolute(x) for k, x in v.items()}
        if isinstance(v, list):
            return [absolute(x) for x in v]
        return v

    data = absolute(data)
    for inst in data.get("instances", {}).values():
        if isinstance(inst, dict) and isinstance(inst.get("fmu"), str):
            inst["fmu"] = str((base_dir / inst["fmu"]).resolve())
    return data
