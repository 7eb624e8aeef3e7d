"""Build the native (C) twins of the hardware-rate FMUs: ``actuators_c``, ``robot_c`` and
``sensor_c``, each for FMI 2.0 (``fmus/<twin>.fmu``) and FMI 3.0 (``fmus/fmi3/<twin>.fmu``).

The pythonfmu FMUs need a Python host; these are plain C against the FMI 2.0 and 3.0 headers
(fmpy ships them) and run in any FMI tool. Their sources are ``fmus/<twin>/`` (the model)
and ``fmus/native_common/`` (the FMI 2.0 and 3.0 layers every twin shares, the TOML reader,
linear algebra, filters, the noise generator; see fmus/README.md and docs/native_twins.md).
This module generates what the C code must not repeat by hand, compiles it with the system
C compiler and packs the FMU:

- ``ves_<model>_generated.h``, written from the single sources of every number: the Python
  adapter's variable table (names, value references, kinds, causalities, start values; the
  C code addresses variables only through the generated ``VR_*`` macros, and the build
  refuses a table that differs from what the C code implements, :data:`TWINS` ``expected``)
  and the constants of the Python core that are not FMU parameters (the servo loop's fixed
  fields, the forward-kinematics tolerances, gravity, the sensor's initial discretization
  step, ...), every double as a C99 hexadecimal literal, so the C code sees the same bits;
- ``modelDescription.xml`` from the same table with ``ves_cosim.builders.model_description``
  (the writer of every VES FMU), then marked as native: ``needsExecutionTool`` false, the
  model name, the generation tool and the source files (FMI 2.0 ``SourceFiles``, FMI 3.0
  ``sources/buildDescription.xml``);
- ``binaries/<platform>/<identifier>.so`` compiled with ``gcc -O2 -shared -fPIC`` (plus
  ``-std=c99 -ffp-contract=off``: no fused multiply-adds, so the arithmetic is the IEEE
  double arithmetic numpy does, op for op) and ``-lm``;
- ``resources/``: the data files the twin reads at run time when a parameter names a
  built-in (``robots/puma560.toml``, ``mounting.toml``, ``sensor.toml``, ``geometry.toml``:
  copies of the ones in ``components/``, which the Python FMUs read);
- ``sources/``: the C sources, the generated header and the FMI headers, so the FMU can be
  recompiled on another platform.

Staleness is decided by content, as the pythonfmu builds do: the FMU records the hash of
everything it was built from (``resources/ves_build.json``): the C sources, the FMI
headers, the Python files its generated header and model description are derived from
(the reference adapter's modules and what they import, the modules of the constants, and
the data files beside them: :func:`python_sources`), the README packed as documentation,
the compiler flags and the builder's files. The files are hashed, not imported: deciding
whether a twin is current imports nothing of the physics. :func:`build_native` rebuilds
when that hash differs and otherwise returns the existing FMU.
"""
from __future__ import annotations

import hashlib
import inspect
import math
import os
import shutil
import subprocess
import tempfile
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable
from xml.etree.ElementTree import Element, SubElement, fromstring, indent, tostring

from ..paths import PROJECT_DIR, default_fmu_dir
from .archive import atomic_archive, built_hash
from .model_description import model_description_xml, model_description_xml3

FMUS_DIR = PROJECT_DIR / "fmus"
COMMON_DIR = FMUS_DIR / "native_common"
#: Sources of every twin (the FMI layer of the version is added per build).
COMMON_SOURCES = ("ves_fmu.c", "ves_toml.c", "ves_datafile.c", "ves_linalg.c", "ves_filters.c", "ves_rng.c")
FMI_LAYER = {"2.0": "ves_fmi2.c", "3.0": "ves_fmi3.c"}
FMI_HEADERS = {"2.0": ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               "3.0": ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
FMI_VERSIONS = ("2.0", "3.0")
NATIVE_BUILDER_VERSION = "3"              #: bump when the archive layout changes
CFLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-ffp-contract=off", "-fvisibility=hidden",
          "-Wall", "-Wextra")
LDFLAGS = ("-lm", "-Wl,-z,defs")
_GUID_NAMESPACE = uuid.UUID("0b6f1b7e-64a2-4f43-9a55-1c3c2de4a7c1")
_GUID_PLACEHOLDER = "00000000-0000-0000-0000-000000000000"


class NativeBuildError(RuntimeError):
    """A native FMU cannot be built (no compiler, a compile error, a changed interface)."""


class NoCompiler(NativeBuildError):
    """No C compiler: ``$CC`` is unset or not on PATH, and neither ``gcc`` nor ``cc`` is."""


# -- what the C code of each twin implements -------------------------------------------------

def _vec(name, macro, kind, causality, n):
    return (name, macro, kind, causality, n)


def _actuators_expected():
    return [
        ("geometry.file", "VR_GEOMETRY_FILE", "string", "parameter", 1),
        ("kp", "VR_KP", "real", "parameter", 1),
        ("kd", "VR_KD", "real", "parameter", 1),
        ("valve.gain_extend", "VR_VALVE_GAIN_EXTEND", "real", "parameter", 1),
        ("valve.gain_retract", "VR_VALVE_GAIN_RETRACT", "real", "parameter", 1),
        ("valve.tau", "VR_VALVE_TAU", "real", "parameter", 1),
        ("quantize.transducer", "VR_QUANTIZE_TRANSDUCER", "boolean", "parameter", 1),
        ("quantize.da", "VR_QUANTIZE_DA", "boolean", "parameter", 1),
        ("quantize.command", "VR_QUANTIZE_COMMAND", "boolean", "parameter", 1),
        *[(f"filter{n}.{field}", f"VR_FILTER{n}_{field.upper()}", kind, "parameter", 1)
          for n in (1, 2, 3) for field, kind in (("location", "string"), ("order", "integer"), ("cutoff", "real"))],
        ("leg.command", "VR_LEG_COMMAND", "real", "input", 6),
        ("leg.counts", "VR_LEG_COUNTS", "real", "output", 6),
        ("leg.length", "VR_LEG_LENGTH", "real", "output", 6),
        ("leg.velocity", "VR_LEG_VELOCITY", "real", "output", 6),
        ("leg.acceleration", "VR_LEG_ACCELERATION", "real", "output", 6),
        ("leg.da_word", "VR_LEG_DA_WORD", "real", "output", 6),
        ("leg.current", "VR_LEG_CURRENT", "real", "output", 6),
        ("platform.pose", "VR_PLATFORM_POSE", "real", "output", 6),
        ("platform.velocity", "VR_PLATFORM_VELOCITY", "real", "output", 6),
        ("platform.acceleration", "VR_PLATFORM_ACCELERATION", "real", "output", 6),
    ]


_ROBOT_JOINTS = 7      #: the C code's slots (robot.c publishes VES_MAX_JOINTS of them)


def _robot_expected():
    j = _ROBOT_JOINTS
    return [
        ("robot", "VR_ROBOT", "string", "parameter", 1),
        ("mounting.file", "VR_MOUNTING_FILE", "string", "parameter", 1),
        ("gravity", "VR_GRAVITY", "boolean", "parameter", 1),
        ("payload.mass", "VR_PAYLOAD_MASS", "real", "parameter", 1),
        ("payload.distance", "VR_PAYLOAD_DISTANCE", "real", "parameter", 1),
        ("top_plate.mass", "VR_TOP_PLATE_MASS", "real", "parameter", 1),
        ("adapter_plate.mass", "VR_ADAPTER_PLATE_MASS", "real", "parameter", 1),
        ("joint.motion", "VR_JOINT_MOTION", "string", "parameter", 1),
        *[(f"joint.{f}", f"VR_JOINT_{f.upper()}", "real", "parameter", j)
          for f in ("initial", "final", "start", "duration", "amplitude", "frequency")],
        ("base.pose", "VR_BASE_POSE", "real", "input", 6),
        ("base.velocity", "VR_BASE_VELOCITY", "real", "input", 6),
        ("base.acceleration", "VR_BASE_ACCELERATION", "real", "input", 6),
        ("wrench.sensor", "VR_WRENCH_SENSOR", "real", "output", 6),
        ("wrench.base", "VR_WRENCH_BASE", "real", "output", 6),
        ("wrench.static", "VR_WRENCH_STATIC", "real", "output", 6),
        ("q", "VR_Q", "real", "output", j),
        ("qd", "VR_QD", "real", "output", j),
        ("qdd", "VR_QDD", "real", "output", j),
        ("tau", "VR_TAU", "real", "output", j),
        ("mass", "VR_MASS", "real", "output", 1),
        ("com", "VR_COM", "real", "output", 3),
        ("inertia", "VR_INERTIA", "real", "output", 6),
    ]


def _sensor_expected():
    return [
        ("sensor.file", "VR_SENSOR_FILE", "string", "parameter", 1),
        ("seed", "VR_SEED", "integer", "parameter", 1),
        ("noise.enabled", "VR_NOISE_ENABLED", "boolean", "parameter", 1),
        ("excitation_noise.enabled", "VR_EXCITATION_NOISE_ENABLED", "boolean", "parameter", 1),
        ("drift.enabled", "VR_DRIFT_ENABLED", "boolean", "parameter", 1),
        ("quantize", "VR_QUANTIZE", "boolean", "parameter", 1),
        ("saturate", "VR_SATURATE", "boolean", "parameter", 1),
        ("bias", "VR_BIAS", "real", "parameter", 6),
        ("wrench", "VR_WRENCH", "real", "input", 6),
        ("adc", "VR_ADC", "real", "output", 6),
    ]


# -- helpers for the generated headers ---------------------------------------------------------

def _hex(x: float) -> str:
    x = float(x)
    if not math.isfinite(x):
        raise NativeBuildError(f"cannot bake the non-finite number {x!r} into C")
    return f"{x.hex()} /* {x!r} */"


def _c_string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif 32 <= ord(ch) < 127:
            out.append(ch)
        else:
            out.extend(f"\\{b:03o}" for b in ch.encode("utf-8"))
    return '"' + "".join(out) + '"'


def _rel(path: Path) -> str:
    try:
        return Path(path).resolve().relative_to(PROJECT_DIR.resolve()).as_posix()
    except ValueError:
        return str(path)


def _actuators_constants() -> list[str]:
    from components.actuators import servo
    from components.stewart import kinematics
    from components.stewart.geometry import DEFAULT_GEOMETRY_FILE, load_geometry
    from components.units import INCH_M
    if tuple(servo.FILTER_LOCATIONS) != ("reference", "velocity", "acceleration", "none"):
        raise NativeBuildError(f"servo.FILTER_LOCATIONS changed to {servo.FILTER_LOCATIONS}; "
                               "update LOCATION_NAMES in fmus/actuators_c/actuators.c")
    # the fixed ServoParams fields do not depend on the geometry: any geometry gives them
    p = servo.ServoParams.from_geometry(load_geometry(DEFAULT_GEOMETRY_FILE))
    fk = inspect.signature(kinematics.forward_kinematics).parameters
    return [
        "/* -- fixed ServoParams fields (not FMU parameters) -- */",
        f"#define VES_SAMPLE_PERIOD_S {_hex(p.sample_period_s)}",
        f"#define VES_SAMPLES_PER_UPDATE {int(p.samples_per_update)}",
        f"#define VES_SAMPLES_AVERAGED {int(p.samples_averaged)}",
        f"#define VES_DERIVATIVE_LAG {int(p.derivative_lag)}",
        f"#define VES_DA_PRESCALE {_hex(p.da_prescale)}",
        f"#define VES_DA_MAX_WORD {_hex(p.da_max_word)}",
        f"#define VES_DA_VOLTS_PER_DIGIT {_hex(p.da_volts_per_digit)}",
        f"#define VES_SERVO_AMP_MA_PER_V {_hex(p.servo_amp_mA_per_V)}",
        f"#define VES_INCH_M {_hex(INCH_M)}",
        "",
        "/* -- forward kinematics (kinematics.forward_kinematics defaults, _ROUNDOFF_STEP) -- */",
        f"#define VES_FK_TOL {_hex(fk['tol'].default)}",
        f"#define VES_FK_MAX_ITER {int(fk['max_iter'].default)}",
        f"#define VES_FK_ROUNDOFF_STEP {_hex(kinematics._ROUNDOFF_STEP)}",
        "",
        "/* -- the Stewart geometry: read at initialization (geometry.file; empty: resources/) -- */",
        f"#define VES_DEFAULT_GEOMETRY_RESOURCE {_c_string('geometry.toml')}",
        f"#define VES_DEFAULT_GEOMETRY_SOURCE {_c_string(_rel(DEFAULT_GEOMETRY_FILE))}",
    ]


def _actuators_tables() -> list[str]:
    return [f"static const int VR_FILTER_{f.upper()}[3] = "
            f"{{VR_FILTER1_{f.upper()}, VR_FILTER2_{f.upper()}, VR_FILTER3_{f.upper()}}};"
            for f in ("location", "order", "cutoff")]


def _actuators_resources() -> dict[str, Path]:
    from components.stewart.geometry import DEFAULT_GEOMETRY_FILE
    return {"geometry.toml": Path(DEFAULT_GEOMETRY_FILE)}


def _robot_constants() -> list[str]:
    from components.environment import GRAVITY_M_S2
    from components.manipulator import trajectory
    from components.robot import fmu as robot_fmu
    from components.manipulator.model import BUILTIN_ROBOTS
    from components.stewart.mounting import DEFAULT_MOUNTING_FILE
    if robot_fmu.MAX_JOINTS != _ROBOT_JOINTS:
        raise NativeBuildError(f"the robot FMU is sized for {robot_fmu.MAX_JOINTS} joints, the C code for "
                               f"{_ROBOT_JOINTS}; update _ROBOT_JOINTS in ves_cosim/builders/native.py")
    if tuple(trajectory.KINDS) != ("hold", "quintic", "ramp", "sine"):
        raise NativeBuildError(f"trajectory.KINDS changed to {trajectory.KINDS}; update "
                               "fmus/robot_c/ves_robot_core.c")
    names = sorted(BUILTIN_ROBOTS)
    return [
        f"#define VES_MAX_JOINTS {robot_fmu.MAX_JOINTS}",
        f"#define VES_GRAVITY_M_S2 {_hex(GRAVITY_M_S2)}",
        "#define VES_BUILTIN_ROBOTS {" + ", ".join(_c_string(n) for n in names) + ", NULL}",
        f"#define VES_BUILTIN_ROBOTS_TEXT {_c_string(', '.join(sorted(BUILTIN_ROBOTS)))}",
        f"#define VES_MOTION_KINDS {_c_string(', '.join(trajectory.KINDS))}",
        f"#define VES_DEFAULT_MOUNTING_RESOURCE {_c_string('mounting.toml')}",
        f"#define VES_DEFAULT_MOUNTING_SOURCE {_c_string(_rel(DEFAULT_MOUNTING_FILE))}",
    ]


def _robot_resources() -> dict[str, Path]:
    from components.manipulator.model import BUILTIN_ROBOTS, ROBOTS_DIR
    from components.stewart.mounting import DEFAULT_MOUNTING_FILE
    return {**{f"robots/{n}.toml": ROBOTS_DIR / f"{n}.toml" for n in sorted(BUILTIN_ROBOTS)},
            "mounting.toml": Path(DEFAULT_MOUNTING_FILE)}


def _sensor_constants() -> list[str]:
    from components.sensor import core
    init = inspect.signature(core.initial_state).parameters
    if tuple(core.NOISE_DISCRETIZATIONS) != ("exact", "held"):
        raise NativeBuildError(f"sensor NOISE_DISCRETIZATIONS changed to {core.NOISE_DISCRETIZATIONS}; "
                               "update fmus/sensor_c/")
    return [
        f"#define VES_SENSOR_CHANNELS {core.N_CHANNELS}",
        "/* CoreAdapter.initialize calls core.initial_state without a step: its default */",
        f"#define VES_SENSOR_INITIAL_STEP_S {_hex(float(init['step_s'].default))}",
        f"#define VES_SENSOR_STEP_RTOL {_hex(core.STEP_RTOL)}",
        f"#define VES_DEFAULT_SENSOR_RESOURCE {_c_string('sensor.toml')}",
        f"#define VES_DEFAULT_SENSOR_SOURCE {_c_string(_rel(core.DEFAULT_SENSOR_FILE))}",
    ]


def _sensor_resources() -> dict[str, Path]:
    from components.sensor.core import DEFAULT_SENSOR_FILE
    return {"sensor.toml": Path(DEFAULT_SENSOR_FILE)}


@dataclass(frozen=True)
class Twin:
    """One native twin: its Python reference, its sources and what is generated for it."""

    component: str                       #: the FMU's name: fmus/<component>.fmu
    reference: str                       #: the pythonfmu component it is the twin of
    adapter: str                         #: "module:Class" of the Python adapter (its VARIABLES)
    sources: tuple[str, ...]             #: the model's C files in fmus/<component>/
    expected: Callable[[], list]         #: what the C code implements (name, macro, kind, causality, n)
    constants: Callable[[], list[str]]   #: header lines with the core's numbers
    resources: Callable[[], dict]        #: resources/<name> -> data file
    tables: Callable[[], list[str]] = lambda: []   #: more static tables (inside VES_GENERATED_TABLES)

    @property
    def model_identifier(self) -> str:
        return f"ves_{self.component}"

    @property
    def source_dir(self) -> Path:
        return FMUS_DIR / self.component

    @property
    def generated_header(self) -> str:
        return f"ves_{self.reference}_generated.h"

    def adapter_class(self):
        import importlib
        module, cls = self.adapter.split(":")
        return getattr(importlib.import_module(module), cls)


TWINS: dict[str, Twin] = {t.component: t for t in (
    Twin("actuators_c", "actuators", "components.actuators.fmu:Actuators",
         ("actuators.c", "ves_servo.c", "ves_kinematics.c", "ves_geometry.c"),
         _actuators_expected, _actuators_constants, _actuators_resources, _actuators_tables),
    Twin("robot_c", "robot", "components.robot.fmu:Robot",
         ("robot.c", "ves_robot_core.c", "ves_robot_model.c"),
         _robot_expected, _robot_constants, _robot_resources),
    Twin("sensor_c", "sensor", "components.sensor.fmu:Sensor",
         ("sensor.c", "ves_sensor_model.c"),
         _sensor_expected, _sensor_constants, _sensor_resources),
)}

# The actuators twin under its former module-level names (tests and benchmarks use them).
COMPONENT = "actuators_c"
MODEL_IDENTIFIER = TWINS[COMPONENT].model_identifier
SOURCE_DIR = TWINS[COMPONENT].source_dir
GENERATED_HEADER = TWINS[COMPONENT].generated_header


def _twin(component: str) -> Twin:
    if component not in TWINS:
        raise KeyError(f"'{component}' is not a native twin; the twins are {', '.join(TWINS)}")
    return TWINS[component]


def c_sources(component: str = COMPONENT, fmi: str = "2.0") -> list[str]:
    """The C files a binary is compiled from (all inside the FMU's sources/)."""
    return [*_twin(component).sources, FMI_LAYER[fmi], *COMMON_SOURCES]


#: The FMI 2.0 actuators binary's C files (tests compile the FMU's sources/ with them).
C_SOURCES = tuple(c_sources(COMPONENT, "2.0"))


def native_fmu_path(fmu_dir: Path | None = None, component: str = COMPONENT, fmi: str = "2.0") -> Path:
    base = Path(fmu_dir or default_fmu_dir())
    return base / f"{component}.fmu" if fmi == "2.0" else base / "fmi3" / f"{component}.fmu"


# -- generated header --------------------------------------------------------------------------

def _table_macros(twin: Twin, table) -> list[str]:
    """``#define VR_...`` lines for every variable the C code uses; checks the table."""
    cls = twin.adapter.split(":")[1]
    index = {v.name: i for i, v in enumerate(table)}
    problems, lines, covered = [], [], set()
    for name, macro, kind, causality, n in twin.expected():
        names = [name] if n == 1 else [f"{name}[{i + 1}]" for i in range(n)]
        for k, full in enumerate(names):
            if full not in index:
                problems.append(f"{full}: missing from {cls}.VARIABLES")
                continue
            v = table[index[full]]
            covered.add(full)
            if (v.kind, v.causality) != (kind, causality):
                problems.append(f"{full}: is {v.kind} {v.causality}, the C code expects {kind} {causality}")
            if index[full] != index.get(names[0], -1) + k:
                problems.append(f"{full}: the elements of {name} are not consecutive value references")
        if names[0] in index:
            lines.append(f"#define {macro} {index[names[0]]}" + (f"  /* {name}[1..{n}] */" if n > 1 else ""))
    extra = [v.name for v in table if v.name not in covered]
    problems += [f"{name}: in {cls}.VARIABLES but not implemented by the C code" for name in extra]
    if problems:
        raise NativeBuildError(f"the {twin.reference} variable table and fmus/{twin.component}/ disagree "
                               "(update the C code and ves_cosim/builders/native.py TWINS):\n  "
                               + "\n  ".join(problems))
    return lines


def generated_header(guid: str, component: str = COMPONENT, fmi: str = "2.0") -> str:
    """The C header with every number the C code takes from the Python sources."""
    twin = _twin(component)
    table = twin.adapter_class().VARIABLES
    kinds = {"real": "VES_KIND_REAL", "integer": "VES_KIND_INTEGER", "boolean": "VES_KIND_BOOLEAN",
             "string": "VES_KIND_STRING"}
    caus = {"parameter": "VES_CAUSALITY_PARAMETER", "input": "VES_CAUSALITY_INPUT",
            "output": "VES_CAUSALITY_OUTPUT"}
    guard = f"VES_{twin.reference.upper()}_GENERATED_H"
    L = [
        "/* GENERATED by ves_cosim/builders/native.py (ves-cosim build): do not edit.",
        f" * Sources: {twin.adapter.replace(':', '.')}.VARIABLES (variables) and the Python core's",
        " * constants named below. */",
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        '#include "ves_fmu.h"',
        "",
        f"#define VES_MODEL_IDENTIFIER {_c_string(twin.model_identifier)}",
        f"#define VES_GUID {_c_string('{' + guid + '}')}",
        f"#define VES_FMI_VERSION {_c_string(fmi)}",
        "",
        f"/* -- variables (value reference = index in {twin.adapter.split(':')[1]}.VARIABLES) -- */",
        f"#define VES_N_VARS {len(table)}",
        *_table_macros(twin, table),
        "",
        *twin.constants(),
        "",
        "#ifdef VES_GENERATED_TABLES",
        "static const VesVarInfo VES_VARS[VES_N_VARS] = {",
    ]
    for vr, v in enumerate(table):
        if v.kind == "string":
            start, sstart = "0.0", _c_string("" if v.start is None else str(v.start))
        else:
            start = _hex(0.0 if v.start is None else float(v.start))
            sstart = "0"
        L.append(f"    {{{_c_string(v.name)}, {kinds[v.kind]}, {caus[v.causality]}, {start}, {sstart}}},"
                 f"  /* {vr} */")
    L += ["};", "", *twin.tables(), "#endif /* VES_GENERATED_TABLES */", "", "#endif", ""]
    return "\n".join(L)


# -- model description ---------------------------------------------------------------------------

def native_model_description(guid: str, compiler: str = "", component: str = COMPONENT, fmi: str = "2.0") -> bytes:
    """modelDescription.xml: the Python adapter's table through the shared writer, marked
    as a native FMU (no execution tool) with its source files listed (FMI 2.0)."""
    twin = _twin(component)
    cls = twin.adapter_class()
    write = model_description_xml if fmi == "2.0" else model_description_xml3
    root = fromstring(write(cls, twin.model_identifier, guid, twin.reference))
    root.set("modelName", twin.component)
    root.set("description", f"Native C twin of the {twin.reference} FMU (no Python needed): "
             + root.get("description", ""))
    root.set("generationTool", "ves-cosim native build (ves_cosim/builders/native.py"
             + (f", {compiler}" if compiler else "") + ")")
    cs = root.find("CoSimulation")
    cs.set("needsExecutionTool", "false")
    if fmi == "2.0":
        # canNotUseMemoryManagementFunctions stays true: the C code uses malloc, not the callbacks
        files = SubElement(cs, "SourceFiles")
        for name in c_sources(component, fmi):
            SubElement(files, "File", {"name": name})
    indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


def build_description(component: str = COMPONENT) -> bytes:
    """sources/buildDescription.xml of an FMI 3.0 twin (FMI 3.0 section 2.5.1)."""
    twin = _twin(component)
    root = Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = SubElement(root, "BuildConfiguration", {"modelIdentifier": twin.model_identifier})
    files = SubElement(config, "SourceFileSet", {"language": "C99", "compiler": "gcc",
                                                 "compilerOptions": "-ffp-contract=off"})
    for name in c_sources(component, "3.0"):
        SubElement(files, "SourceFile", {"name": name})
    SubElement(config, "Library", {"name": "m"})
    indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


# -- build -----------------------------------------------------------------------------------------

def _fmi_header_dir(fmi: str = "2.0") -> Path:
    import fmpy
    d = Path(fmpy.__file__).parent / "c-code"
    if not all((d / h).is_file() for h in FMI_HEADERS[fmi]):
        raise NativeBuildError(f"the FMI {fmi} headers {', '.join(FMI_HEADERS[fmi])} are not in {d} (fmpy changed?)")
    return d


def _source_files(component: str = COMPONENT) -> list[Path]:
    """The twin's and the shared C files and headers (not the generated one)."""
    twin = _twin(component)
    files = []
    for d in (twin.source_dir, COMMON_DIR):
        files += sorted(p for p in d.iterdir() if p.suffix in (".c", ".h") and not p.name.endswith("_generated.h"))
    present = {p.name for p in files}
    missing = [s for s in (*twin.sources, *COMMON_SOURCES, *FMI_LAYER.values()) if s not in present]
    if missing:
        raise NativeBuildError(f"missing C sources for {component}: {', '.join(missing)}")
    names = [p.name for p in files]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise NativeBuildError(f"{component}: {', '.join(dup)} exist both in {twin.source_dir} and {COMMON_DIR}")
    return files


def _readme(component: str) -> Path:
    return _twin(component).source_dir / "README.md"


def _compiler() -> str:
    """``$CC`` if set, else ``gcc``, else ``cc``."""
    cc = os.environ.get("CC")
    if cc:
        if shutil.which(cc) is None:
            raise NoCompiler(f"no C compiler: $CC is '{cc}', which is not on PATH")
        return cc
    for candidate in ("gcc", "cc"):
        if shutil.which(candidate) is not None:
            return candidate
    raise NoCompiler("no C compiler: $CC is not set and neither gcc nor cc is on PATH")


def _compiler_version(cc: str) -> str:
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, check=True).stdout
        return out.splitlines()[0].strip()
    except (OSError, subprocess.CalledProcessError, IndexError):
        return cc


def _platform() -> tuple[str, str, str]:
    """(FMI 2.0 platform folder, FMI 3.0 platform tuple, library suffix)."""
    import fmpy
    plat = fmpy.platform
    if plat.startswith("linux"):
        return plat, "x86_64-linux" if plat == "linux64" else f"{plat}", ".so"
    if plat.startswith("darwin"):
        import platform as _p
        return plat, f"{'aarch64' if _p.machine() == 'arm64' else 'x86_64'}-darwin", ".dylib"
    raise NativeBuildError(f"building the native FMUs on {plat} is not supported (Linux and macOS)")


#: The modules whose numbers the generated header takes besides the adapter's table
#: (each twin's ``constants`` and ``resources`` read them); the hash covers their files.
CONSTANT_MODULES = {
    "actuators_c": ("components.actuators.servo", "components.stewart.kinematics", "components.stewart.geometry",
                    "components.units"),
    "robot_c": ("components.environment", "components.manipulator.trajectory", "components.robot.fmu",
                "components.manipulator.model", "components.stewart.mounting"),
    "sensor_c": ("components.sensor.core",),
}


def python_sources(component: str = COMPONENT, root: Path | None = None) -> list[Path]:
    """The Python files (and data files beside them) a twin's generated header and model
    description are derived from: its reference adapter's closure and the modules of
    :data:`CONSTANT_MODULES` (:mod:`.closure`)."""
    from . import closure
    from ..paths import COMPONENTS_DIR
    twin = _twin(component)
    modules = [twin.adapter.split(":")[0], "components.fmu_adapter", *CONSTANT_MODULES.get(component, ())]
    return closure.component_files(modules, root if root is not None else COMPONENTS_DIR)


def native_source_hash(component: str = COMPONENT, fmi: str = "2.0", root: Path | None = None) -> str:
    """Hash of everything a native FMU is built from (see the module docstring): the files
    are read, none is imported, so deciding whether a twin is current imports no physics."""
    from ..paths import COMPONENTS_DIR
    root = root if root is not None else COMPONENTS_DIR
    h = hashlib.sha256(f"{NATIVE_BUILDER_VERSION}:{component}:{fmi}".encode())
    for path in _source_files(component):
        h.update(b"src:" + path.name.encode() + b"\0" + path.read_bytes())
    hdr = _fmi_header_dir(fmi)
    for name in FMI_HEADERS[fmi]:
        h.update(b"fmi:" + name.encode() + b"\0" + (hdr / name).read_bytes())
    for path in python_sources(component, root):
        h.update(b"py:" + path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    readme = _readme(component)
    if readme.is_file():
        h.update(b"doc:" + readme.read_bytes())
    h.update(b"flags:" + " ".join(CFLAGS + LDFLAGS).encode())
    for path in (Path(__file__), Path(__file__).with_name("model_description.py"), Path(__file__).with_name("units.py")):
        h.update(b"builder:" + path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def build_native(component: str = COMPONENT, fmi: str = "2.0", fmu_dir: Path | None = None,
                 force: bool = False) -> Path:
    """Path of a native twin's FMU in ``fmu_dir`` (default ``fmus/``), compiled and packed
    first if missing, built from other sources, or ``force``.

    Raises ``NativeBuildError`` (no compiler, a compile error, or a variable table the C code
    does not implement)."""
    twin = _twin(component)
    if fmi not in FMI_VERSIONS:
        raise KeyError(f"FMI version {fmi!r}: choose 2.0 or 3.0")
    path = native_fmu_path(fmu_dir, component, fmi)
    digest = native_source_hash(component, fmi)
    if not force and path.is_file() and built_hash(path) == digest:
        return path
    cc = _compiler()
    plat2, plat3, ext = _platform()
    plat = plat2 if fmi == "2.0" else plat3
    guid = str(uuid.uuid5(_GUID_NAMESPACE, f"{component}:{fmi}:{digest}"))
    header = generated_header(guid, component, fmi)
    xml = native_model_description(guid, _compiler_version(cc), component, fmi)
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ves_native_") as tmp:
        work = Path(tmp)
        src = work / "sources"
        src.mkdir()
        for f in _source_files(component):
            shutil.copy2(f, src / f.name)
        for name in FMI_HEADERS[fmi]:
            shutil.copy2(_fmi_header_dir(fmi) / name, src / name)
        (src / twin.generated_header).write_text(header, encoding="utf-8")
        if fmi == "3.0":
            (src / "buildDescription.xml").write_bytes(build_description(component))
        lib = work / f"{twin.model_identifier}{ext}"
        cmd = [cc, *CFLAGS, "-I", str(src), "-o", str(lib), *[str(src / s) for s in c_sources(component, fmi)],
               *LDFLAGS]
        if ext == ".dylib":
            cmd = [c for c in cmd if not c.startswith("-Wl,-z")] + ["-dynamiclib"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise NativeBuildError(f"compiling the native {twin.reference} FMU (FMI {fmi}) failed "
                                   f"({' '.join(cmd)}):\n{proc.stderr.strip()}")
        record = {"component": component, "fmi": fmi, "source_hash": digest,
                  "builder_version": NATIVE_BUILDER_VERSION, "compiler": _compiler_version(cc),
                  "command": " ".join(Path(c).name if c.startswith(str(work)) else c for c in cmd),
                  "compiler_warnings": proc.stderr.strip()}
        with atomic_archive(path, record) as z:
            z.writestr("modelDescription.xml", xml)
            z.write(lib, f"binaries/{plat}/{twin.model_identifier}{ext}")
            for f in sorted(src.iterdir()):
                z.write(f, f"sources/{f.name}")
            for name, data_file in sorted(twin.resources().items()):
                z.write(data_file, f"resources/{name}")
            readme = _readme(component)
            if readme.is_file():
                z.write(readme, "documentation/README.md")
    return path


def build_native_actuators(fmu_dir: Path | None = None, force: bool = False) -> Path:
    """``actuators_c.fmu`` (FMI 2.0): :func:`build_native` of the actuators twin."""
    return build_native(COMPONENT, "2.0", fmu_dir, force)


def build_all_native(fmi_versions=FMI_VERSIONS, fmu_dir: Path | None = None, force: bool = False) -> list[Path]:
    return [build_native(c, fmi, fmu_dir, force) for c in TWINS for fmi in fmi_versions]


def main(argv: list[str] | None = None) -> int:
    """``python -m ves_cosim.builders.native [TWIN ...] [--fmi 2.0|3.0|all] [--force] [--fmu-dir DIR]``."""
    import argparse
    ap = argparse.ArgumentParser(description="build the native twins")
    ap.add_argument("twins", nargs="*", metavar="TWIN", help=f"default: all ({', '.join(TWINS)})")
    ap.add_argument("--fmi", choices=["2.0", "3.0", "all"], default="all")
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--fmu-dir", type=Path, default=None)
    args = ap.parse_args(argv)
    versions = FMI_VERSIONS if args.fmi == "all" else (args.fmi,)
    for twin in args.twins or TWINS:
        for fmi in versions:
            print(build_native(twin, fmi, args.fmu_dir, force=args.force))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
