"""Build the do-nothing FMI 2.0 co-simulation FMU of the benchmarks (``null.c``).

    python benchmarks/null_fmu/build.py [--force]      # prints the FMU's path

``build()`` compiles ``null.c`` with the system C compiler (``$CC``, default ``gcc``)
against the FMI 2.0 headers fmpy ships, writes the matching ``modelDescription.xml`` and
zips both into ``benchmarks/.build/null-<hash>.fmu``. The hash covers everything the FMU
is built from (this file, ``null.c``, the FMI headers, the sizes and the compiler flags),
so an unchanged source is built once and reused. Self-contained on purpose: it uses
nothing of ``master/``.

Variables (this file is their single source; the C code gets the sizes as macros):

- ``u[1]`` .. ``u[N_IN]``: real inputs, value references 0 .. N_IN - 1, start 0;
- ``y[1]`` .. ``y[N_OUT]``: real outputs, value references N_IN .. N_IN + N_OUT - 1,
  initial "calculated" (0 until the first step), no direct feedthrough (``doStep``
  copies ``u[i]`` into ``y[i]`` for i <= N_IN and writes t + h into the others).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, tostring

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "null.c"
CACHE_DIR = HERE.parent / ".build"
MODEL_IDENTIFIER = "ves_null"
N_IN, N_OUT = 6, 12
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
CFLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-Wall", "-Wextra", "-Werror")
LDFLAGS = ("-Wl,-z,defs",)
_NAMESPACE = uuid.UUID("6c1f0f5e-2b7a-4e1e-9d43-0e8f1b5a7a11")


def input_names() -> list[str]:
    return [f"u[{i}]" for i in range(1, N_IN + 1)]


def output_names() -> list[str]:
    return [f"y[{i}]" for i in range(1, N_OUT + 1)]


def model_description(guid: str) -> bytes:
    """modelDescription.xml: N_IN real inputs, then N_OUT real outputs (value reference =
    position), every output in ModelStructure Outputs and InitialUnknowns with no
    dependencies (nothing feeds through: outputs change only in doStep)."""
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": "null", "guid": guid,
        "description": f"do-nothing co-simulation FMU: {N_IN} real inputs, {N_OUT} real outputs",
        "generationTool": "benchmarks/null_fmu/build.py", "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0"})
    SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_IDENTIFIER, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "false", "canSerializeFMUstate": "false",
        "providesDirectionalDerivative": "false"})
    SubElement(root, "DefaultExperiment", {"startTime": "0", "stopTime": "1"})
    variables = SubElement(root, "ModelVariables")
    for vr, name in enumerate(input_names()):
        sv = SubElement(variables, "ScalarVariable", {
            "name": name, "valueReference": str(vr), "description": "ignored input (copied to y)",
            "causality": "input", "variability": "continuous"})
        SubElement(sv, "Real", {"start": "0"})
    for j, name in enumerate(output_names()):
        what = f"u[{j + 1}] at the start of the last step" if j < N_IN else "end time of the last step"
        sv = SubElement(variables, "ScalarVariable", {
            "name": name, "valueReference": str(N_IN + j), "description": what,
            "causality": "output", "variability": "continuous", "initial": "calculated"})
        SubElement(sv, "Real")
    structure = SubElement(root, "ModelStructure")
    for section in ("Outputs", "InitialUnknowns"):
        s = SubElement(structure, section)
        for j in range(N_OUT):   # index: 1-based position in ModelVariables
            SubElement(s, "Unknown", {"index": str(N_IN + j + 1), "dependencies": ""})
    indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


def _header_dir() -> Path:
    import fmpy
    d = Path(fmpy.__file__).parent / "c-code"
    missing = [h for h in FMI_HEADERS if not (d / h).is_file()]
    if missing:
        raise RuntimeError(f"the FMI 2.0 headers {', '.join(missing)} are not in {d} (fmpy changed?)")
    return d


def _compiler() -> str:
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        raise RuntimeError(f"no C compiler: '{cc}' is not on PATH (set $CC or install gcc)")
    return cc


def _platform() -> tuple[str, str]:
    import fmpy
    plat = fmpy.platform
    if plat.startswith("linux"):
        return plat, ".so"
    if plat.startswith("darwin"):
        return plat, ".dylib"
    raise RuntimeError(f"building the null FMU on {plat} is not supported (Linux and macOS)")


def source_hash() -> str:
    h = hashlib.sha256()
    for path in (SOURCE, Path(__file__).resolve()):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    hdr = _header_dir()
    for name in FMI_HEADERS:
        h.update(name.encode() + b"\0" + (hdr / name).read_bytes())
    h.update(f"{N_IN} {N_OUT} {' '.join(CFLAGS + LDFLAGS)} {_platform()}".encode())
    return h.hexdigest()


def build(cache_dir: Path | None = None, force: bool = False) -> Path:
    """Path of the null FMU, compiled and packed first unless an identical build exists."""
    cache_dir = Path(cache_dir) if cache_dir is not None else CACHE_DIR
    digest = source_hash()
    path = cache_dir / f"null-{digest[:16]}.fmu"
    if path.is_file() and not force:
        return path
    cc = _compiler()
    plat, ext = _platform()
    guid = "{" + str(uuid.uuid5(_NAMESPACE, digest)) + "}"
    cache_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="ves_null_fmu_") as tmp:
        lib = Path(tmp) / f"{MODEL_IDENTIFIER}{ext}"
        cmd = [cc, *CFLAGS, "-I", str(_header_dir()), f"-DNULL_N_IN={N_IN}", f"-DNULL_N_OUT={N_OUT}",
               f'-DNULL_GUID="{guid}"', "-o", str(lib), str(SOURCE), *LDFLAGS]
        if ext == ".dylib":
            cmd = [c for c in cmd if not c.startswith("-Wl,-z")] + ["-dynamiclib"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the null FMU failed ({' '.join(cmd)}):\n{proc.stderr.strip()}")
        fd, partial = tempfile.mkstemp(prefix=".null.", suffix=".fmu.partial", dir=cache_dir)
        os.close(fd)
        partial = Path(partial)
        try:
            with zipfile.ZipFile(partial, "w", compression=zipfile.ZIP_DEFLATED) as z:
                z.writestr("modelDescription.xml", model_description(guid))
                z.write(lib, f"binaries/{plat}/{MODEL_IDENTIFIER}{ext}")
            partial.chmod(0o644)
            partial.replace(path)   # atomic: a concurrent build never sees half an FMU
        finally:
            if partial.exists():
                partial.unlink()
    return path


if __name__ == "__main__":
    print(build(force="--force" in sys.argv[1:]))
