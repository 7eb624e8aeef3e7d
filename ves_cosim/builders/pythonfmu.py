"""The FMU build pipeline: every built-in component becomes a self-contained FMU.

An FMU built here contains (FMI 2.0 co-simulation, run by pythonfmu's native wrapper):

- ``resources/ves_<component>_<hash>_lib/``: a copy of the whole ``components`` package
  under a name unique to this component and source version, so two FMUs (or two
  versions of one) never share a module in one Python interpreter; the package imports
  itself only relatively, which is what makes the renaming safe;
- ``resources/ves_<component>_<hash>.py``: the entry module pythonfmu loads
  (``slavemodule.txt``), one line importing the adapter class;
- ``resources/pythonfmu/``: pythonfmu's Python runtime, as pythonfmu's own builder embeds it;
- ``binaries/``: pythonfmu's native FMI wrapper, named after the model identifier;
- ``modelDescription.xml`` written from the adapter's variable table, complete with units,
  descriptions, ModelStructure/Outputs dependencies and InitialUnknowns, so the FMU passes
  ``fmpy validate`` and the master knows which outputs depend on which inputs.

We assemble the archive ourselves instead of calling pythonfmu's builder because that
builder cannot express units or dependencies, and it imports the model module into the
building process with a permanent ``sys.path`` change.

Staleness is decided by content, not by file times: each FMU records the hash of the
sources it was built from (``resources/ves_build.json``), and ``ensure_built`` rebuilds
when the current sources hash differently (a fresh checkout has new mtimes but the same
content; an edit keeps old mtimes on other files but changes the hash).
"""
from __future__ import annotations

import hashlib
import importlib
import json
import os
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, tostring

import components
from components.fmu_adapter import Var
from components.registry import COMPONENTS

from .timebase import parse_time
from .units import UNITS

BUILDER_VERSION = "2"   #: bump when the archive layout or the XML writer changes
_GUID_NAMESPACE = uuid.UUID("6f1d2c3a-9b7e-4b8e-a1f0-5e4d3c2b1a00")
COMPONENTS_DIR = Path(components.__file__).parent
PROJECT_DIR = COMPONENTS_DIR.parent


def default_fmu_dir() -> Path:
    """``$VES_FMU_DIR`` if set, else ``fmus/`` beside the ``components`` package."""
    env = os.environ.get("VES_FMU_DIR")
    return Path(env) if env else PROJECT_DIR / "fmus"


def source_hash() -> str:
    """Hash of every file of the ``components`` package (what each FMU vendors)."""
    h = hashlib.sha256(BUILDER_VERSION.encode())
    for path in sorted(_source_files()):
        h.update(str(path.relative_to(COMPONENTS_DIR)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _source_files() -> list[Path]:
    return [p for p in COMPONENTS_DIR.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts and p.suffix in (".py", ".toml", ".json", ".csv")]


def model_identifier(component: str) -> str:
    return f"ves_{component}"


def fmu_path(component: str, fmi: str = "2.0", fmu_dir: Path | None = None) -> Path:
    base = fmu_dir or default_fmu_dir()
    return base / f"{component}.fmu" if fmi == "2.0" else base / "fmi3" / f"{component}.fmu"


def adapter_class(component: str):
    if component not in COMPONENTS:
        raise KeyError(f"unknown component '{component}'; built-in components are: "
                       + ", ".join(sorted(set(COMPONENTS) | set(NATIVE))))
    module, cls = COMPONENTS[component]
    return getattr(importlib.import_module(f"components.{module}"), cls)


def built_hash(path: Path) -> str | None:
    """Source hash recorded in a built FMU, or None if it has none or is unreadable."""
    try:
        with zipfile.ZipFile(path) as z:
            return json.loads(z.read("resources/ves_build.json"))["source_hash"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


#: Components built from native sources (not pythonfmu): name -> module with its builder.
NATIVE = {"actuators_c": "master.native"}


def ensure_built(component: str, fmi: str = "2.0", fmu_dir: Path | None = None) -> Path:
    """Path of the component's FMU, built first if missing or built from other sources."""
    if component in NATIVE:
        if fmi != "2.0":
            raise KeyError(f"the native component '{component}' is built for FMI 2.0 only")
        from .native import build_native_actuators
        return build_native_actuators(fmu_dir)
    path = fmu_path(component, fmi, fmu_dir)
    adapter_class(component)  # unknown names fail here, with the list of known ones
    if not path.is_file() or built_hash(path) != source_hash():
        build_component(component, fmi, fmu_dir)
    return path


def build_all(fmi_versions=("2.0",), fmu_dir: Path | None = None) -> list[Path]:
    return [build_component(c, fmi, fmu_dir) for c in sorted(COMPONENTS) for fmi in fmi_versions]


_RUNTIME = {"2.0": "pythonfmu", "3.0": "pythonfmu3"}   #: the Python runtime each FMI version embeds


def build_component(component: str, fmi: str = "2.0", fmu_dir: Path | None = None) -> Path:
    """Build one component into an FMI 2.0 or 3.0 co-simulation FMU; returns its path."""
    if fmi not in _RUNTIME:
        raise ValueError(f"FMI version {fmi!r}: choose 2.0 or 3.0")
    cls = adapter_class(component)
    digest = source_hash()
    # unique per component, FMI version and source version: no two FMUs share a module
    tag = f"{model_identifier(component)}_{'fmi3_' if fmi == '3.0' else ''}{digest[:10]}"
    path = fmu_path(component, fmi, fmu_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    guid = str(uuid.uuid5(_GUID_NAMESPACE, f"{component}:{fmi}:{digest}"))
    write_xml = model_description_xml if fmi == "2.0" else model_description_xml3
    xml = write_xml(cls, model_identifier(component), guid, component)
    module, class_name = COMPONENTS[component]
    runtime = _runtime_dir(_RUNTIME[fmi])
    # a private temporary name, then an atomic rename: concurrent builds never see a half file
    fd, tmp_name = tempfile.mkstemp(prefix=f".{component}.", suffix=".fmu.partial", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        z.writestr("resources/slavemodule.txt", tag)
        z.writestr(f"resources/{tag}.py", _entry_module(component, tag, module, class_name, fmi))
        z.writestr("resources/ves_build.json", json.dumps(
            {"component": component, "fmi": fmi, "source_hash": digest,
             "builder_version": BUILDER_VERSION}, indent=2))
        for src in sorted(_source_files()):
            z.write(src, f"resources/{tag}_lib/{src.relative_to(COMPONENTS_DIR).as_posix()}")
        for src in sorted(runtime.glob("*.py")):
            z.write(src, f"resources/{_RUNTIME[fmi]}/{src.name}")
        for lib in sorted((runtime / "resources" / "binaries").rglob("*")):
            if lib.suffix in (".so", ".dll", ".dylib"):
                platform = lib.parent.name
                z.write(lib, f"binaries/{platform}/{model_identifier(component)}{lib.suffix}")
    tmp.chmod(0o644)
    tmp.replace(path)
    return path


def _runtime_dir(package: str) -> Path:
    """The installed pythonfmu(3) package with its native binaries.

    Located through the installed distribution, not by importing: a process that has
    loaded a pythonfmu FMU has that FMU's resources folder on ``sys.path``, with a copy of
    the runtime's Python files but not its binaries.
    """
    from importlib.metadata import PackageNotFoundError, distribution
    try:
        path = Path(distribution(package).locate_file(package))
    except PackageNotFoundError:
        raise RuntimeError(f"{package} is not installed; pip install {package}") from None
    if not any((path / "resources" / "binaries").rglob("*.so")) and not any(
            (path / "resources" / "binaries").rglob("*.dll")):
        raise RuntimeError(f"{package} at {path} ships no native binaries; reinstall it")
    return path


def _entry_module(component: str, tag: str, module: str, class_name: str, fmi: str) -> str:
    """The module pythonfmu(3) loads: the adapter combined with the FMI base class.

    pythonfmu3 finds the class by a regular expression on this file (a ``class`` line
    naming ``Fmi3Slave``); pythonfmu 0.7 executes this file again at every instantiation
    and then releases a reference to its namespace that it never took (a borrowed
    reference from PyModule_GetDict), so the second instantiation in a process would find
    the namespace freed. Taking one reference per execution balances it exactly.
    """
    base, methods, runtime = (("Fmi2Slave", "Fmi2Methods", "pythonfmu") if fmi == "2.0"
                              else ("Fmi3Slave", "Fmi3Methods", "pythonfmu3"))
    return (f'"""Entry module of the {component} FMU, FMI {fmi} (generated by ves-cosim build)."""\n'
            f"from {runtime} import {base}\n"
            f"from {tag}_lib.{module} import {class_name} as _Adapter\n"
            f"from {tag}_lib.fmu_adapter import {methods}, keep_alive as _keep_alive\n\n\n"
            f"class {class_name}({methods}, _Adapter, {base}):\n"
            f'    """The {component} adapter as an FMI {fmi} co-simulation slave."""\n\n\n'
            "_keep_alive(globals())\n")


# -- model description ---------------------------------------------------------------------

#: The log categories pythonfmu and pythonfmu3 use for the messages they forward.
LOG_CATEGORIES = {
    "logStatusWarning": "Log messages with warning status.",
    "logStatusDiscard": "Log messages with discard status.",
    "logStatusError": "Log messages with error status.",
    "logStatusFatal": "Log messages with fatal status.",
    "logAll": "Log all messages.",
}

def _common(root: Element, cls, table: list[Var], extra_units: tuple[str, ...] = ()) -> None:
    """UnitDefinitions, LogCategories and DefaultExperiment (the same in FMI 2.0 and 3.0)."""
    defs = SubElement(root, "UnitDefinitions")
    for u in sorted({v.unit for v in table if v.unit} | set(extra_units)):
        base = {k: (repr(val) if k == "factor" else str(int(val))) for k, val in UNITS[u].items()}
        SubElement(SubElement(defs, "Unit", {"name": u}), "BaseUnit", base)
    cats = SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        SubElement(cats, "Category", {"name": name, "description": text})
    SubElement(root, "DefaultExperiment", {"startTime": "0.0",
                                           "stepSize": repr(float(parse_time(cls.DEFAULT_STEP)))})


def _root(cls, component: str, fmi: str, guid: str) -> Element:
    import pythonfmu
    from importlib.metadata import version
    runtime = "pythonfmu " + pythonfmu.__version__
    if fmi == "3.0":
        runtime = "pythonfmu3 " + version("pythonfmu3")
    return Element("fmiModelDescription", {
        "fmiVersion": fmi,
        "modelName": cls.MODEL_NAME or component,
        ("guid" if fmi == "2.0" else "instantiationToken"): "{" + guid + "}",
        "description": cls.DESCRIPTION,
        "version": version("ves-cosim"),
        "generationTool": f"ves-cosim build ({runtime})",
        "variableNamingConvention": "structured",
        **({"numberOfEventIndicators": "0"} if fmi == "2.0" else {}),
    })


def _serialize(root: Element) -> bytes:
    indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


#: FMI ``initial`` attribute by causality (outputs: the default, calculated).
_INITIAL = {"parameter": "exact", "calculatedParameter": "calculated"}


def _initial_unknowns(table: list[Var]) -> list[Var]:
    """FMI 2.0 section 2.2.8 / FMI 3.0 2.4.8: outputs and calculated parameters, in
    value-reference order."""
    return [v for v in table if v.causality in ("output", "calculatedParameter")]


def _init_dependencies(table: list[Var], v: Var, ref) -> list:
    """What an output's initial value depends on: the parameters, and the inputs if it says so."""
    return sorted(ref(u) for u in table if u.causality == "parameter"
                  or (u.causality == "input" and v.init_depends_on_inputs))


def model_description_xml(cls, identifier: str, guid: str, component: str) -> bytes:
    """FMI 2.0 modelDescription.xml for an adapter class, from its variable table."""
    table: list[Var] = cls.VARIABLES
    _check_table(table, component)
    root = _root(cls, component, "2.0", guid)
    SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier,
        "needsExecutionTool": "true",   # pythonfmu FMUs need a Python host process
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "false",
        "canSerializeFMUstate": "false",
    })
    _common(root, cls, table)
    mv = SubElement(root, "ModelVariables")
    for vr, v in enumerate(table):
        attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
                 "causality": v.causality, "variability": v.effective_variability}
        if v.causality in _INITIAL:
            attrs["initial"] = _INITIAL[v.causality]
        sv = SubElement(mv, "ScalarVariable", attrs)
        tag = {"real": "Real", "integer": "Integer", "boolean": "Boolean", "string": "String"}[v.kind]
        type_attrs = {}
        if v.start is not None:
            type_attrs["start"] = _xml_value(v.start, v.kind)
        if v.unit and v.kind == "real":
            type_attrs["unit"] = v.unit
        SubElement(sv, tag, type_attrs)
    ms = SubElement(root, "ModelStructure")
    index = {v.name: i + 1 for i, v in enumerate(table)}  # FMI 2.0 refers by 1-based index
    outputs = [v for v in table if v.causality == "output"]
    if outputs:
        out = SubElement(ms, "Outputs")
        for v in outputs:  # discrete components: no direct feedthrough within a step
            SubElement(out, "Unknown", {"index": str(index[v.name]), "dependencies": ""})
    if outputs or any(v.causality == "calculatedParameter" for v in table):
        init = SubElement(ms, "InitialUnknowns")
        for v in _initial_unknowns(table):
            deps = _init_dependencies(table, v, lambda u: index[u.name])
            SubElement(init, "Unknown", {"index": str(index[v.name]), "dependencies": " ".join(map(str, deps))})
    return _serialize(root)


def model_description_xml3(cls, identifier: str, guid: str, component: str) -> bytes:
    """FMI 3.0 modelDescription.xml for an adapter class (integers as Int32; the
    independent variable ``time`` takes the value reference after the table's)."""
    table: list[Var] = cls.VARIABLES
    _check_table(table, component)
    root = _root(cls, component, "3.0", guid)
    SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier,
        "needsExecutionTool": "true",   # pythonfmu3 FMUs need a Python host process
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "false",
        "canSerializeFMUState": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "providesIntermediateUpdate": "false",
        "canReturnEarlyAfterIntermediateUpdate": "false",
        "hasEventMode": "false",
    })
    _common(root, cls, table, extra_units=("s",))  # the independent variable is in s
    mv = SubElement(root, "ModelVariables")
    SubElement(mv, "Float64", {"name": "time", "valueReference": str(len(table)),
                               "causality": "independent", "variability": "continuous",
                               "description": "Simulation time", "unit": "s"})
    for vr, v in enumerate(table):
        tag = {"real": "Float64", "integer": "Int32", "boolean": "Boolean", "string": "String"}[v.kind]
        attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
                 "causality": v.causality, "variability": v.effective_variability}
        if v.causality in _INITIAL:
            attrs["initial"] = _INITIAL[v.causality]
        if v.unit and v.kind == "real":
            attrs["unit"] = v.unit
        if v.start is not None and v.kind != "string":
            attrs["start"] = _xml_value(v.start, v.kind)
        el = SubElement(mv, tag, attrs)
        if v.start is not None and v.kind == "string":
            SubElement(el, "Start", {"value": str(v.start)})
    ms = SubElement(root, "ModelStructure")
    vr_of = {v.name: i for i, v in enumerate(table)}   # FMI 3.0 refers by value reference
    outputs = [v for v in table if v.causality == "output"]
    for v in outputs:
        SubElement(ms, "Output", {"valueReference": str(vr_of[v.name]), "dependencies": ""})
    for v in _initial_unknowns(table):
        deps = _init_dependencies(table, v, lambda u: vr_of[u.name])
        SubElement(ms, "InitialUnknown", {"valueReference": str(vr_of[v.name]),
                                          "dependencies": " ".join(map(str, deps))})
    return _serialize(root)


def _xml_value(value, kind: str) -> str:
    if kind == "boolean":
        return "true" if value else "false"
    if kind == "real":
        return repr(float(value))
    if kind == "integer":
        return str(int(value))
    return str(value)


def _check_table(table: list[Var], component: str) -> None:
    problems = []
    seen = set()
    for v in table:
        where = f"{component}: {v.name}"
        if v.name in seen:
            problems.append(f"{where}: declared twice")
        seen.add(v.name)
        if v.unit and v.unit not in UNITS:
            problems.append(f"{where}: unit '{v.unit}' is not in master/units.py")
        if v.kind == "real" and not v.unit:
            problems.append(f"{where}: a Real variable needs a unit")
        if not v.description:
            problems.append(f"{where}: needs a description")
        if v.causality in ("parameter", "input") and v.start is None:
            problems.append(f"{where}: parameters and inputs need a start value")
        if v.causality == "calculatedParameter" and v.start is not None:
            problems.append(f"{where}: a calculated parameter has no start value")
    if problems:
        raise ValueError("bad variable table:\n  " + "\n  ".join(problems))

