"""The three layers and their import rules (docs/ARCHITECTURE.md), read from the import
statements themselves, and the master running FMUs with the other two layers absent."""
from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import ROOT

from ves_cosim.builders.closure import from_module

#: Helpers every adapter may use besides its own package (docs/ARCHITECTURE.md).
ADAPTER_HELPERS = {"components.fmu_adapter", "components.frames", "components.stewart.mounting",
                   "components.stewart.fmu_support", "components.datafile", "components.facts",
                   # the shared data readers: robot files and motions, modal data files
                   "components.manipulator", "components.manipulator.model", "components.manipulator.trajectory",
                   "components.modal.data", "components.modal.structure"}
PROJECT_PACKAGES = ("components", "master", "ves_cosim")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> set[str]:
    """Absolute names of the project modules a file imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = from_module(node, package)
            # "from . import x" names modules: count each
            found.update(f"{module}.{a.name}" if not node.module else module for a in node.names)
    return {m for m in found if m.split(".")[0] in PROJECT_PACKAGES}


def files(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def _violations(package: str, rule) -> list[str]:
    out = []
    for path in files(package):
        for module in sorted(imports_of(path)):
            why = rule(path, module)
            if why:
                out.append(f"{path.relative_to(ROOT)} imports {module}: {why}")
    return out


def test_the_import_parser_sees_relative_and_absolute_imports():
    found = imports_of(ROOT / "components" / "controller" / "fmu.py")
    assert "components.fmu_adapter" in found and "components.controller.setup" in found


def test_components_import_neither_the_master_nor_the_application():
    def rule(path, module):
        top = module.split(".")[0]
        return f"components may not import {top}" if top in ("master", "ves_cosim") else None
    assert not _violations("components", rule)


def test_the_master_imports_neither_components_nor_the_application():
    def rule(path, module):
        top = module.split(".")[0]
        return f"the master knows FMI only, not {top}" if top in ("components", "ves_cosim") else None
    assert not _violations("master", rule)


def test_components_import_each_other_relatively():
    bad = []
    for path in files("components"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").startswith("components"):
                bad.append(str(path.relative_to(ROOT)))
            if isinstance(node, ast.Import) and any(a.name.startswith("components") for a in node.names):
                bad.append(str(path.relative_to(ROOT)))
    assert not bad, "the FMU builder renames the package: import relatively (docs/CONVENTIONS.md)"


def test_adapters_import_only_their_package_and_the_shared_helpers():
    adapters = [p for p in files("components") if p.name == "fmu.py" or p.name.endswith("_fmu.py")]
    assert len(adapters) >= 7
    bad = []
    for path in adapters:
        own = _module_name(path).rsplit(".", 1)[0]
        for module in imports_of(path):
            if not (module == own or module.startswith(own + ".") or module in ADAPTER_HELPERS):
                bad.append(f"{path.relative_to(ROOT)} imports {module}")
    assert not bad, "adapters only map variables: " + "; ".join(bad)


#: The physical subsystems, each an FMU (or a few) of its own: siblings that import none of
#: each other, only what they share (the shared packages and modules of ``components``).
SUBSYSTEMS = ("actuators", "controller", "robot", "sensor", "srms", "payload", "probe")
#: Analyses over the subsystems (linear models of their loops): they may read every one.
ANALYSES = ("stability",)


def test_no_subsystem_imports_another_only_what_they_share():
    def rule(path, module):
        parts = path.relative_to(ROOT / "components").parts
        own = parts[0] if len(parts) > 1 else None
        if own not in SUBSYSTEMS:
            return None
        target = module.split(".")
        other = target[1] if len(target) > 1 else None
        if other in SUBSYSTEMS and other != own:
            return (f"a subsystem imports no other ({other}); what they share lives in shared modules "
                    "(manipulator, stewart, modal, sensor_data, frames, ...)")
        return None
    assert not _violations("components", rule)


def test_shared_modules_import_no_subsystem():
    def rule(path, module):
        parts = path.relative_to(ROOT / "components").parts
        own = parts[0] if len(parts) > 1 else parts[0].removesuffix(".py")
        if own in SUBSYSTEMS or own in ANALYSES:
            return None
        target = module.split(".")
        if len(target) > 1 and target[1] in SUBSYSTEMS:
            return f"a shared module imports no subsystem ({target[1]})"
        return None
    assert not _violations("components", rule)


BLOCKED_RUN = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("components", "ves_cosim"):
            raise ImportError(f"{name} is blocked for this test")
sys.meta_path.insert(0, Block())
import master
r = master.simulate(sys.argv[1])
assert not any(m.split(".")[0] in ("components", "ves_cosim") for m in sys.modules), "leaked"
print(len(r), float(r["time"][-1]), float(r["b.u_seen"][-1]))
try:
    master.load(sys.argv[2])
except master.ScenarioError as exc:
    print("REFUSED", exc)
"""


def test_the_master_runs_fmus_by_path_without_components_or_application(tmp_path):
    from ves_cosim.builders import ensure_built
    probe = ensure_built("probe", "2.0")
    (tmp_path / "by_path.toml").write_text(textwrap.dedent(f"""
        [simulation]
        stop = 0.05
        [instances.a]
        fmu = "{probe}"
        step = 0.01
        [instances.b]
        fmu = "{probe}"
        step = 0.01
        [[connections]]
        from = "a.y"
        to = "b.u"
        """))
    (tmp_path / "builtin.toml").write_text(textwrap.dedent("""
        [simulation]
        stop = 0.05
        [instances.legs]
        component = "actuators"
        step = "1/2900"
        """))
    proc = subprocess.run([sys.executable, "-c", BLOCKED_RUN, str(tmp_path / "by_path.toml"),
                           str(tmp_path / "builtin.toml")], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows, last, _ = proc.stdout.splitlines()[0].split()
    assert int(rows) == 6 and float(last) == pytest.approx(0.05)
    refusal = proc.stdout.split("REFUSED", 1)[1]
    assert "instances.legs.component" in refusal and "'legs'" in refusal and "no component resolver" in refusal


#: Where a scenario's parameter values may be read by name: the one place that turns them into
#: a component's typed parameters (and the builders, which write the variable tables).
PARAMETER_READERS = {"ves_cosim/parameters.py"}


def _reads_of_parameters(path: Path) -> list[str]:
    """Reading an instance's parameter values or start values by name (``x.parameters[...]``,
    ``x.parameters.get(...)``, ``x.variables[...].start``) and recognising a component by its
    name (``x.component == "..."``, ``x.component in (...)``)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Attribute) \
                and node.value.attr == "parameters":
            out.append(f"line {node.lineno}: reads .parameters[...]")
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get" \
                and isinstance(node.func.value, ast.Attribute) and node.func.value.attr in ("parameters", "variables"):
            out.append(f"line {node.lineno}: reads .{node.func.value.attr}.get(...)")
        elif isinstance(node, ast.Attribute) and node.attr == "start" and isinstance(node.value, ast.Subscript) \
                and isinstance(node.value.value, ast.Attribute) and node.value.value.attr == "variables":
            out.append(f"line {node.lineno}: reads a start value by name")
        elif isinstance(node, ast.Compare) and isinstance(node.left, ast.Attribute) and node.left.attr == "component" \
                and any(isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn)) for op in node.ops):
            out.append(f"line {node.lineno}: recognises a component by its name")
    return out


def test_the_application_reads_parameters_through_the_components_types():
    """ves_cosim/, analysis/ and benchmarks/ read what a scenario sets a component to through
    the component's typed parameters (ves_cosim/parameters.py), never by FMI names, and
    recognise components by those types, never by comparing names."""
    bad = []
    for package in ("ves_cosim", "analysis", "benchmarks"):
        for path in files(package):
            rel = path.relative_to(ROOT).as_posix()
            if rel in PARAMETER_READERS or rel.startswith("ves_cosim/builders/"):
                continue
            bad += [f"{rel} {why}" for why in _reads_of_parameters(path)]
    assert not bad, "; ".join(bad)


def test_the_parameter_rule_sees_what_it_forbids(tmp_path):
    path = tmp_path / "x.py"
    path.write_text('a = inst.parameters["mode"]\nb = inst.parameters.get("x")\n'
                    'c = inst.variables["x"].start\nd = inst.component == "controller"\n'
                    'e = inst.component in ("actuators", "actuators_c")\n')
    assert len(_reads_of_parameters(path)) == 5
