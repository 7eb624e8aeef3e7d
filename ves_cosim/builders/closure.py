"""What an FMU of a built-in component is made of: its modules, found from the import
statements, and the data files beside them; read as text, never imported.

A component's FMU carries its adapter's module, every module of ``components`` that one
imports (transitively, relative and absolute imports alike, as
``tests/architecture/test_layers.py`` reads them), the ``__init__.py`` of every package on
the way, and the data files (``.toml``, ``.json``, ``.csv``) of those packages' folders
and of their folders that hold data only (``manipulator/robots/``, ``srms/modes/``), and
the data files a module names through its own location (``Path(__file__).parent / ...``:
the sensor's file that the shared ``sensor_data`` reads). The
same set is what its up-to-date hash covers: an edit rebuilds exactly the FMUs whose
files it touches, and deciding that imports nothing of the physics (numpy, scipy).
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

from ..paths import COMPONENTS_DIR

PACKAGE = "components"
DATA_SUFFIXES = (".toml", ".json", ".csv")


def _module_file(name: str, root: Path) -> Path | None:
    parts = name.split(".")
    if parts[0] != PACKAGE:
        return None
    base = root.joinpath(*parts[1:])
    if base.with_suffix(".py").is_file() and len(parts) > 1:
        return base.with_suffix(".py")
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    return None


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([PACKAGE, *parts])


#: the import statements of a file and the lines that name ``__file__``: only these are
#: parsed (parsing whole files cost most of a second at every start of the command line)
_IMPORT = re.compile(r"^[ \t]*(?:from[ \t]+[\w.]+[ \t]+import[ \t]*(?:\([^)]*\)|[^\n]*)|import[ \t]+[^\n]*)", re.M)
_FILE_LINE = re.compile(r"^[^\n#]*__file__[^\n]*", re.M)
_PARSED: dict[tuple, ast.Module] = {}


def _statements(path: Path, pattern: re.Pattern) -> ast.Module:
    """The statements of ``path`` that ``pattern`` finds, parsed (each alone, dedented;
    one that does not parse alone, a match inside a string, is left out)."""
    st = path.stat()
    key = (str(path), pattern.pattern, st.st_mtime_ns, st.st_size)
    if key not in _PARSED:
        body = []
        for m in pattern.finditer(path.read_text(encoding="utf-8")):
            text = m.group(0).strip()
            if text.endswith((",", "(", "\\")):
                continue
            try:
                body += ast.parse(text).body
            except SyntaxError:
                continue
        _PARSED[key] = ast.Module(body=body, type_ignores=[])
    return _PARSED[key]


def from_module(node: ast.ImportFrom, package: list[str]) -> str:
    """The absolute name of the module a ``from ... import`` reads, its dots resolved
    against ``package`` (the parts of the importing file's package)."""
    if not node.level:
        return node.module or ""
    base = package[:len(package) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(path: Path, root: Path) -> set[str]:
    """The ``components`` modules a file imports (relative imports resolved; ``from X
    import y`` counts ``X.y`` too where that is a module)."""
    tree = _statements(path, _IMPORT)
    package = _module_name(path, root).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = from_module(node, package)
            if node.module:
                found.add(module)
            found.update(f"{module}.{a.name}" for a in node.names)
    return {m for m in found if m.split(".")[0] == PACKAGE and _module_file(m, root) is not None}


def module_closure(modules, root: Path = COMPONENTS_DIR) -> list[Path]:
    """The files of ``modules`` and of everything they import, with the packages' ``__init__``."""
    todo = list(modules)
    seen: dict[str, Path] = {}
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _module_file(name, root)
        if path is None:
            raise KeyError(f"{name} is not a module of {root}")
        seen[name] = path
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]   # the packages on the way
        todo += sorted(imports_of(path, root))
    return sorted(set(seen.values()))


def _data_folder(folder: Path) -> bool:
    """A folder of data: no Python module in it but (at most) an ``__init__.py``."""
    return folder.name != "__pycache__" and not any(p.suffix == ".py" and p.name != "__init__.py"
                                                    for p in folder.rglob("*.py"))


def data_files(modules: list[Path], root: Path = COMPONENTS_DIR) -> list[Path]:
    """The data files of the folders of ``modules`` and of their data folders (with the
    ``__init__.py`` such a folder may have: ``manipulator/robots/``)."""
    out: set[Path] = set()
    folders = {p.parent for p in modules}
    for folder in folders:
        for p in folder.iterdir():
            if p.is_file() and p.suffix in DATA_SUFFIXES:
                out.add(p)
            elif p.is_dir() and _data_folder(p):
                out.update(q for q in p.rglob("*") if q.is_file() and (q.suffix in DATA_SUFFIXES
                                                                       or q.name == "__init__.py"))
    return sorted(out)


def _path_of(node, module: Path) -> Path | None:
    """The path an expression built from ``__file__`` names (``Path(__file__).parent / "a"``,
    ``Path(__file__).with_name("b")``, ``.resolve()``), or None; a part that is no plain
    string (an f-string) stops at the folder so far."""
    if isinstance(node, ast.Name) and node.id == "__file__":
        return module
    if isinstance(node, ast.Call):
        f = node.func
        if isinstance(f, ast.Name) and f.id == "Path" and len(node.args) == 1:
            return _path_of(node.args[0], module)
        if isinstance(f, ast.Attribute) and f.attr == "resolve":
            return _path_of(f.value, module)
        if isinstance(f, ast.Attribute) and f.attr == "with_name" and len(node.args) == 1:
            base = _path_of(f.value, module)
            arg = node.args[0]
            if base is not None and isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                return base.parent / arg.value
        return None
    if isinstance(node, ast.Attribute) and node.attr == "parent":
        base = _path_of(node.value, module)
        return base.parent if base is not None else None
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
        base = _path_of(node.left, module)
        if base is None:
            return None
        right = node.right
        return base / right.value if isinstance(right, ast.Constant) and isinstance(right.value, str) else base
    return None


def referenced_data(path: Path, root: Path = COMPONENTS_DIR) -> set[Path]:
    """The data files a module names through its own location (a shared reader of a
    subsystem's file: ``sensor_data.py``'s ``sensor/sensor.toml``), whole folders too."""
    out: set[Path] = set()
    for node in ast.walk(_statements(path, _FILE_LINE)):
        target = _path_of(node, path)
        if target is None or target == path:
            continue
        try:
            target.resolve().relative_to(root.resolve())
        except ValueError:
            continue
        if target.is_file() and target.suffix in DATA_SUFFIXES:
            out.add(target)
        elif target.is_dir() and target != path.parent:
            out.update(q for q in target.rglob("*") if q.is_file() and q.suffix in DATA_SUFFIXES)
    return out


def component_files(modules, root: Path = COMPONENTS_DIR) -> list[Path]:
    """Every file an FMU built from ``modules`` (its adapter and the adapter helpers) carries."""
    code = module_closure(modules, root)
    data = set(data_files(code, root))
    for path in code:
        data |= referenced_data(path, root)
    return sorted(set(code) | data)
