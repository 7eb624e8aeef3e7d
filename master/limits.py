"""Limits on what the master reads and runs, checked before anything is allocated, and the
one careful reader of the text files it takes (scenarios, sidecars, tolerance files).

A hostile or mistyped file must end in one clear problem naming the file, never in a
traceback, a hang or an allocation that exhausts the machine. The defaults admit every
run of the report, the 24 h drift run at 2900 Hz included; ``--max-ticks`` (CLI) or
``Limits(max_ticks=...)`` (``master.load``) raise the tick limit.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from .errors import Problem


@dataclass(frozen=True)
class Limits:
    """Largest inputs the master accepts, and where a run may write (all checked at load)."""

    #: base ticks from start to stop: 10^9 is 96 h at 2900 Hz (the 24 h drift run needs 2.5e8)
    max_ticks: int = 10**9
    #: size of a scenario, sidecar or tolerance file
    max_file_bytes: int = 16 << 20
    #: nesting of tables and arrays in a TOML file (a scenario needs 4)
    max_depth: int = 32
    #: the run's output folder, where relative output-file parameters resolve
    #: (:mod:`.output_files`); None: the scenario's default (``output.directory`` or
    #: ``results/<name>``). The CLI's ``--out``.
    output_folder: str | None = None
    #: folders beyond the scenario's and the output folder that FMUs may be told to write
    #: into (the CLI's ``--allow-write``)
    write_folders: tuple[str, ...] = ()


DEFAULT_LIMITS = Limits()


def _depth(value, limit: int) -> int:
    """Nesting depth of parsed TOML data, iteratively (no recursion to exhaust)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, (dict, list)):
            deepest = max(deepest, d)
            if deepest > limit:
                return deepest
            stack.extend((c, d + 1) for c in (v.values() if isinstance(v, dict) else v))
    return deepest


def read_text(path: Path, what: str, limits: Limits = DEFAULT_LIMITS) -> tuple[str | None, Problem | None]:
    """The UTF-8 text of a file, or the problem that prevents reading it."""
    source = str(path)
    try:
        size = path.stat().st_size
        if size > limits.max_file_bytes:
            return None, Problem(source, "", f"the {what} is {size} bytes; at most {limits.max_file_bytes} are read")
        raw = path.read_bytes()
    except FileNotFoundError:
        return None, Problem(source, "", f"{what} not found")
    except OSError as exc:
        return None, Problem(source, "", f"cannot read the {what}: {exc.strerror or exc}")
    try:
        return raw.decode("utf-8"), None
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        return None, Problem(source, "", f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at line {line}); "
                             f"save the {what} as UTF-8")


def parse_toml(text: str, source: str, what: str, limits: Limits = DEFAULT_LIMITS) -> tuple[dict | None, Problem | None]:
    """Parse TOML text, refusing what tomllib or Python cannot hold (deep nesting, integers
    of thousands of digits) with one problem."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        return None, Problem(source, "", f"not valid TOML: {exc}")
    except RecursionError:
        return None, Problem(source, "", f"nested deeper than {limits.max_depth} levels; not a {what}")
    except (ValueError, MemoryError) as exc:   # e.g. an integer beyond Python's 4300 digits
        return None, Problem(source, "", f"cannot be read as TOML: {exc}")
    if _depth(data, limits.max_depth) > limits.max_depth:
        return None, Problem(source, "", f"nested deeper than {limits.max_depth} levels; not a {what}")
    return data, None


def read_toml(path: Path, what: str, limits: Limits = DEFAULT_LIMITS) -> tuple[str | None, dict | None, Problem | None]:
    """(text, data, problem) of a TOML file."""
    text, problem = read_text(Path(path), what, limits)
    if problem is not None:
        return None, None, problem
    data, problem = parse_toml(text, str(path), what, limits)
    return text, data, problem
