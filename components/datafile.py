"""Reading the project's TOML data files (robots, sensor, mounting, admittance models...).

Every loader refuses a malformed file with one ``DataFileError`` that names the file and
lists every problem with its field (``links[2].mass: must be positive, got -1``), so a
user fixes the whole file in one go. ``Reader`` collects the problems while a loader
pulls typed values out of the parsed table.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np


class DataFileError(ValueError):
    """A data file that cannot be used; ``.path`` and ``.problems`` say where and why."""

    def __init__(self, path, problems: list[str], what: str = "data file"):
        self.path = str(path)
        self.problems = list(problems)
        lines = "\n".join(f"  {self.path}: {p}" for p in self.problems)
        super().__init__(f"{self.path}: invalid {what} ({len(self.problems)} problem(s)):\n{lines}")


def read_toml(path, what: str = "data file", text: str | None = None) -> dict:
    """Parse a TOML file (``text``: its text, read before), or raise ``DataFileError`` naming it."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8") if text is None else text)
    except FileNotFoundError:
        raise DataFileError(path, ["file not found"], what) from None
    except OSError as exc:          # a folder, no permission, ...
        raise DataFileError(path, [f"cannot read the file: {exc.strerror or exc}"], what) from None
    except UnicodeDecodeError as exc:
        raise DataFileError(path, [f"not UTF-8 text ({exc.reason} at byte {exc.start})"], what) from None
    except tomllib.TOMLDecodeError as exc:
        raise DataFileError(path, [f"not valid TOML: {exc}"], what) from None


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


class Reader:
    """Typed access to a parsed TOML table that records problems instead of raising.

    Getters return ``None`` (after recording the problem) when a value is missing or
    malformed; call ``finish()`` at the end to raise one error listing them all.
    """

    def __init__(self, data: dict, path, what: str = "data file"):
        self.data = data
        self.path = path
        self.what = what
        self.problems: list[str] = []

    def problem(self, field: str, text: str) -> None:
        self.problems.append(f"{field}: {text}")

    def finish(self) -> None:
        if self.problems:
            raise DataFileError(self.path, self.problems, self.what)

    def table(self, parent: dict, key: str, field: str, required: bool = True) -> dict | None:
        """The sub-table ``parent[key]`` (``field`` is its dotted name for messages)."""
        value = parent.get(key) if isinstance(parent, dict) else None
        if value is None:
            if required:
                self.problem(field, "missing table")
            return None
        if not isinstance(value, dict):
            self.problem(field, "must be a table")
            return None
        return value

    def _raw(self, table: dict, key: str, field: str, required: bool, default):
        if key not in table:
            if required:
                self.problem(field, "missing")
            return default, False
        return table[key], True

    def number(self, table: dict, key: str, field: str, *, required: bool = True, default=None,
               positive: bool = False, nonnegative: bool = False) -> float | None:
        value, present = self._raw(table, key, field, required, default)
        if not present:
            return value
        if not _number(value):
            self.problem(field, f"must be a finite number, got {value!r}")
            return None
        if positive and value <= 0:
            self.problem(field, f"must be positive, got {value!r}")
            return None
        if nonnegative and value < 0:
            self.problem(field, f"must not be negative, got {value!r}")
            return None
        return float(value)

    def integer(self, table: dict, key: str, field: str, *, required: bool = True, default=None,
                minimum: int | None = None) -> int | None:
        value, present = self._raw(table, key, field, required, default)
        if not present:
            return value
        if not isinstance(value, int) or isinstance(value, bool):
            self.problem(field, f"must be an integer, got {value!r}")
            return None
        if minimum is not None and value < minimum:
            self.problem(field, f"must be at least {minimum}, got {value}")
            return None
        return value

    def boolean(self, table: dict, key: str, field: str, *, required: bool = True, default=None):
        value, present = self._raw(table, key, field, required, default)
        if present and not isinstance(value, bool):
            self.problem(field, f"must be true or false, got {value!r}")
            return None
        return value

    def string(self, table: dict, key: str, field: str, *, required: bool = True, default=None,
               choices: tuple[str, ...] | None = None) -> str | None:
        value, present = self._raw(table, key, field, required, default)
        if not present:
            return value
        if not isinstance(value, str):
            self.problem(field, f"must be a string, got {value!r}")
            return None
        if choices is not None and value not in choices:
            self.problem(field, f"must be one of {', '.join(choices)}, got {value!r}")
            return None
        return value

    def array(self, table: dict, key: str, field: str, shape: tuple, *, required: bool = True,
              default=None, nonnegative: bool = False, positive: bool = False) -> np.ndarray | None:
        """A list (or list of lists) of finite numbers of the given shape; ``None`` in a
        shape means any length (at least one)."""
        value, present = self._raw(table, key, field, required, default)
        if not present:
            return None if value is None else np.array(value, dtype=float)
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            self.problem(field, f"must be an array of numbers of shape {_shape_text(shape)}")
            return None
        if isinstance(value, bool) or arr.ndim != len(shape) or any(
                s is not None and s != a for s, a in zip(shape, arr.shape)) or arr.size == 0 \
                or _has_bool(value):
            self.problem(field, f"must be an array of numbers of shape {_shape_text(shape)}, "
                                f"got shape {arr.shape}")
            return None
        if not np.all(np.isfinite(arr)):
            self.problem(field, "must contain finite numbers only")
            return None
        if positive and np.any(arr <= 0):
            self.problem(field, "must be positive")
            return None
        if nonnegative and np.any(arr < 0):
            self.problem(field, "must not be negative")
            return None
        return arr

    def unknown_keys(self, table: dict, allowed: set[str], where: str) -> None:
        for key in table:
            if key not in allowed:
                self.problem(f"{where}.{key}" if where else key,
                             f"unknown field; expected one of {', '.join(sorted(allowed))}")


def _shape_text(shape: tuple) -> str:
    return "(" + ", ".join("n" if s is None else str(s) for s in shape) + (",)" if len(shape) == 1 else ")")


def _has_bool(value) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, list):
        return any(_has_bool(v) for v in value)
    return False
