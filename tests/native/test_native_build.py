"""The native actuators FMU as an artefact: valid, the Python FMU's interface, no Python
inside, complete sources, and rebuilt exactly when what it is made from changes."""
from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from components.actuators.fmu import Actuators
from components.fmu_adapter import Var
from ves_cosim import builders as build
from ves_cosim.builders import native
from ves_cosim.paths import COMPONENTS_DIR

from native_support import HOME_COUNTS, TICK

FMI2_CS_FUNCTIONS = [
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
    "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
    "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
]


@pytest.fixture(scope="module")
def fmu() -> Path:
    return native.build_native_actuators()


def test_passes_fmpy_validate(fmu):
    assert validate_fmu(str(fmu)) == []


def test_interface_is_the_python_fmus(fmu):
    ours = read_model_description(str(fmu))
    theirs = read_model_description(str(build.ensure_built("actuators")))
    key = lambda v: (v.name, v.valueReference, v.type, v.causality, v.variability, v.initial,  # noqa: E731
                     v.unit, v.start, v.description)
    assert [key(v) for v in ours.modelVariables] == [key(v) for v in theirs.modelVariables]
    assert len(ours.modelVariables) == len(Actuators.VARIABLES)
    assert [(u.variable.name, [d.name for d in u.dependencies]) for u in ours.initialUnknowns] == \
           [(u.variable.name, [d.name for d in u.dependencies]) for u in theirs.initialUnknowns]
    assert all(u.dependencies == [] for u in ours.outputs)
    cs = ours.coSimulation
    assert cs.modelIdentifier == native.MODEL_IDENTIFIER and not cs.needsExecutionTool
    assert theirs.coSimulation.needsExecutionTool
    assert ours.defaultExperiment.stepSize == theirs.defaultExperiment.stepSize
    (config,) = ours.buildConfigurations
    assert config.sourceFileSets[0].sourceFiles == list(native.C_SOURCES)


def test_binary_exports_fmi2_and_needs_no_python(fmu, tmp_path):
    with zipfile.ZipFile(fmu) as z:
        z.extract(f"binaries/linux64/{native.MODEL_IDENTIFIER}.so", tmp_path)
    lib = tmp_path / "binaries" / "linux64" / f"{native.MODEL_IDENTIFIER}.so"
    needed = subprocess.run(["readelf", "-d", str(lib)], capture_output=True, text=True, check=True).stdout
    needed = [line.split("[")[1].rstrip("]") for line in needed.splitlines() if "(NEEDED)" in line]
    assert needed and not any("python" in n for n in needed), needed
    assert set(needed) <= {"libm.so.6", "libc.so.6"}, needed
    symbols = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True,
                             check=True).stdout
    exported = {line.split()[-1] for line in symbols.splitlines() if " T " in line}
    assert exported == set(FMI2_CS_FUNCTIONS)   # everything else stays hidden


def test_runs_in_fmpy_simulate_fmu_with_default_inputs(fmu):
    result = fmpy.simulate_fmu(str(fmu), stop_time=20 * TICK, step_size=TICK)
    assert len(result) == 21
    reals = [n for n in result.dtype.names if result.dtype[n].kind == "f"]
    assert all(np.all(np.isfinite(result[n])) for n in reals)
    # the default leg commands (home, 3726 counts) are a rest state: nothing moves, exactly
    for i in range(1, 7):
        assert np.all(result[f"leg.counts[{i}]"] == HOME_COUNTS)
        assert np.all(result[f"leg.velocity[{i}]"] == 0.0) and np.all(result[f"leg.da_word[{i}]"] == 0.0)
        assert np.all(result[f"platform.pose[{i}]"] == result[f"platform.pose[{i}]"][0])
    python = fmpy.simulate_fmu(str(build.ensure_built("actuators")), stop_time=20 * TICK, step_size=TICK)
    for name in reals:
        # pose at rest: Newton converged from home; the x/y/angle components are ~1e-17
        assert np.allclose(result[name], python[name], rtol=1e-13, atol=1e-15), name


@pytest.mark.slow
def test_sources_in_the_fmu_compile_on_their_own(fmu, tmp_path):
    """The sources/ folder (FMI 2.0 section 2.3) builds a working binary with nothing else."""
    copy = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path / "x")
    src = tmp_path / "x" / "sources"
    lib = tmp_path / "x" / "binaries" / "linux64" / f"{native.MODEL_IDENTIFIER}.so"
    lib.unlink()
    files = read_model_description(str(fmu)).buildConfigurations[0].sourceFileSets[0].sourceFiles
    subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-ffp-contract=off", "-o", str(lib),
                    *[str(src / f) for f in files], "-lm"], check=True, capture_output=True)
    with zipfile.ZipFile(copy, "w") as z:
        for p in sorted((tmp_path / "x").rglob("*")):
            if p.is_file():
                z.write(p, p.relative_to(tmp_path / "x").as_posix())
    start = {f"leg.command[{i}]": HOME_COUNTS + 100 * i for i in range(1, 7)}
    a = fmpy.simulate_fmu(str(copy), stop_time=50 * TICK, step_size=TICK, start_values=start)
    assert a["leg.counts[6]"][-1] == HOME_COUNTS + 600  # initialized at rest at its command


@pytest.mark.slow
def test_rebuilds_only_when_its_sources_change(tmp_path, monkeypatch):
    path = native.build_native_actuators(tmp_path)
    stamp = path.stat().st_mtime_ns
    assert native.build_native_actuators(tmp_path).stat().st_mtime_ns == stamp
    assert build.built_hash(path) == native.native_source_hash()
    # an edited C source of the twin
    src = tmp_path / "src"
    shutil.copytree(native.SOURCE_DIR, src / "actuators_c")
    (src / "actuators_c" / "ves_servo.c").write_text((src / "actuators_c" / "ves_servo.c").read_text() + "\n/* edited */\n")
    monkeypatch.setattr(native, "FMUS_DIR", src)
    edited = native.native_source_hash()
    assert edited != build.built_hash(path)
    native.build_native_actuators(tmp_path)
    assert build.built_hash(path) == edited
    # an edited shared source (the FMI layer every twin is built with)
    common = tmp_path / "common"
    shutil.copytree(native.COMMON_DIR, common)
    (common / "ves_fmi2.c").write_text((common / "ves_fmi2.c").read_text() + "\n/* edited */\n")
    monkeypatch.setattr(native, "COMMON_DIR", common)
    assert native.native_source_hash() != edited
    edited = native.native_source_hash()
    # another default geometry: the data file packed as resources/geometry.toml changes, so does the
    # hash (it covers the files of components/ the twin is derived from, read, not imported)
    tree = tmp_path / "components"
    shutil.copytree(COMPONENTS_DIR, tree, ignore=shutil.ignore_patterns("__pycache__"))
    assert native.native_source_hash(root=tree) == edited
    geometry = tree / "stewart" / "geometry.toml"
    geometry.write_text(geometry.read_text().replace("leg_max_m = 1.49", "leg_max_m = 1.5"))
    assert native.native_source_hash(root=tree) != edited


def test_refuses_a_variable_table_the_c_code_does_not_implement(monkeypatch):
    extra = Var("valve.leak", "real", "parameter", "A leak the C code knows nothing of", "1", 0.0)
    monkeypatch.setattr(Actuators, "VARIABLES", [*Actuators.VARIABLES, extra])
    with pytest.raises(native.NativeBuildError, match="valve.leak: in Actuators.VARIABLES but not implemented"):
        native.generated_header("x")
    retyped = [Var(v.name, "integer", v.causality, v.description, None, 8500) if v.name == "kp" else v
               for v in Actuators.VARIABLES if v.name != "valve.leak"]
    monkeypatch.setattr(Actuators, "VARIABLES", retyped)
    with pytest.raises(native.NativeBuildError, match="kp: is integer parameter, the C code expects real"):
        native.generated_header("x")


def test_the_default_geometry_ships_as_the_python_fmus_data_file(fmu):
    """The geometry is read at run time: the FMU carries components/stewart/geometry.toml, byte
    for byte, as resources/geometry.toml (what an empty geometry.file reads)."""
    from components.stewart.geometry import DEFAULT_GEOMETRY_FILE
    with zipfile.ZipFile(fmu) as z:
        assert z.read("resources/geometry.toml") == DEFAULT_GEOMETRY_FILE.read_bytes()


@pytest.mark.parametrize("twin", ["robot_c", "sensor_c"])
def test_every_twin_refuses_a_python_table_its_c_code_does_not_implement(twin, monkeypatch):
    """An edit to the Python adapter's table without the C code fails the build, for each twin."""
    cls = native.TWINS[twin].adapter_class()
    extra = Var("spare.gain", "real", "parameter", "A parameter the C code knows nothing of", "1", 1.0)
    monkeypatch.setattr(cls, "VARIABLES", [*cls.VARIABLES, extra])
    for fmi in ("2.0", "3.0"):
        with pytest.raises(native.NativeBuildError, match="spare.gain: in .*VARIABLES but not implemented"):
            native.generated_header("x", twin, fmi)
    first = cls.VARIABLES[0]
    retyped = [Var(v.name, "integer", v.causality, v.description, None, 0) if v is first else v
               for v in cls.VARIABLES if v is not extra]
    monkeypatch.setattr(cls, "VARIABLES", retyped)
    with pytest.raises(native.NativeBuildError, match=f"{first.name}: is integer parameter, the C code expects"):
        native.generated_header("x", twin)
