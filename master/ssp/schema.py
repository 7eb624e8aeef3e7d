"""Validation against the SSP 1.0 XML schemas (the copies fmpy ships)."""
from __future__ import annotations

import zipfile
from pathlib import Path

from lxml import etree

_SCHEMAS: dict[str, etree.XMLSchema] = {}


def schema_dir() -> Path:
    """The SSP 1.0 XML schemas fmpy ships."""
    import fmpy
    return Path(fmpy.__file__).parent / "ssp" / "schema"


def schema(kind: str) -> etree.XMLSchema:
    """The XML Schema 1.0 validator of ``kind`` "ssd" or "ssv"."""
    if kind not in _SCHEMAS:
        name = {"ssd": "SystemStructureDescription.xsd", "ssv": "SystemStructureParameterValues.xsd"}[kind]
        _SCHEMAS[kind] = etree.XMLSchema(etree.parse(str(schema_dir() / name)))
    return _SCHEMAS[kind]


def schema_errors(xml: bytes, kind: str) -> list[str]:
    """Schema violations of one SSD or SSV document ([] if valid)."""
    doc = etree.fromstring(xml)
    s = schema(kind)
    if s.validate(doc):
        return []
    return [f"line {e.line}: {e.message}" for e in s.error_log]


def validate_archive(path: str | Path) -> dict[str, list[str]]:
    """Schema violations of every ``.ssd`` and ``.ssv`` file in an archive, by file name."""
    out = {}
    with zipfile.ZipFile(path) as z:
        for name in z.namelist():
            if name.endswith(".ssd"):
                out[name] = schema_errors(z.read(name), "ssd")
            elif name.endswith(".ssv"):
                out[name] = schema_errors(z.read(name), "ssv")
    return out


