"""The FMU build pipeline: every built-in component becomes a self-contained FMU.

An FMU built here contains (FMI 2.0 co-simulation, run by pythonfmu's native wrapper):

- ``resources/ves_<component>_<hash>_lib/``: the component's own package and the shared
  modules of ``components`` it imports, with their data files (:mod:`.closure`: found from
  the import statements; no other subsystem, and the probe's fault injection only in the
  probe), under a name unique to this component and source version, so two FMUs (or two
  versions of one) never share a module in one Python interpreter; the package imports
  itself only relatively, which is what makes the renaming safe (in the application's
  own process an FMU that carries exactly the files of its ``components`` uses those
  modules instead of importing the copy again: :func:`share_host_modules`);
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
files it carries and of the builder (``resources/ves_build.json``), and
:func:`ves_cosim.builders.ensure_built` rebuilds when they hash differently now (a fresh
checkout has new mtimes but the same content; an edit changes the hash of exactly the
FMUs that carry the file). Deciding it reads the files and imports none of them.
"""
from __future__ import annotations

import hashlib
import importlib
import os
import sys
import uuid
from pathlib import Path

from components.registry import COMPONENTS

from ..paths import COMPONENTS_DIR
from . import closure
from .archive import atomic_archive

BUILDER_VERSION = "3"   #: bump when the archive layout or the XML writer changes
_GUID_NAMESPACE = uuid.UUID("6f1d2c3a-9b7e-4b8e-a1f0-5e4d3c2b1a00")


#: The builder's own files: an FMU built by an older writer is stale too.
_BUILDER_FILES = [Path(__file__).with_name(n) for n in ("pythonfmu.py", "model_description.py", "units.py",
                                                          "archive.py")]


def modules(component: str) -> list[str]:
    """The modules an FMU of ``component`` is built from: its adapter's, and the adapter
    helpers every entry module imports."""
    if component not in COMPONENTS:
        raise KeyError(f"'{component}' is not a pythonfmu component")
    return [f"components.{COMPONENTS[component][0]}", "components.fmu_adapter"]


def source_files(component: str, root: Path = COMPONENTS_DIR) -> list[Path]:
    """Every file of ``components`` the FMU of ``component`` carries (:mod:`.closure`)."""
    return closure.component_files(modules(component), root)


#: The files of the last hash :func:`source_hash` gave per component of ``COMPONENTS_DIR``:
#: component -> (hash, files), for :func:`share_host_modules`.
_HASHED: dict[str, tuple[str, list[Path]]] = {}


def source_hash(component: str, root: Path = COMPONENTS_DIR) -> str:
    """Hash of the files the FMU of ``component`` carries and of the builder that writes
    the archive and its model description; reads them, imports nothing of them."""
    h = hashlib.sha256(f"{BUILDER_VERSION}:{component}".encode())
    files = source_files(component, root)
    for path in files:
        h.update(str(path.relative_to(root).as_posix()).encode() + b"\0")
        h.update(path.read_bytes())
    for path in _BUILDER_FILES:
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    digest = h.hexdigest()
    if root == COMPONENTS_DIR:
        _HASHED[component] = (digest, files)
    return digest


def model_identifier(component: str) -> str:
    return f"ves_{component}"


def entry_tag(component: str, fmi: str, digest: str) -> str:
    """The FMU's entry module's name, its package's ``<tag>_lib``: unique per component, FMI
    version and source version (``digest``), so no two versions share a module."""
    return f"{model_identifier(component)}_{'fmi3_' if fmi == '3.0' else ''}{digest[:10]}"


def _process_started() -> float | None:
    """When this process started, seconds since the epoch (never later than it did), or
    None where ``/proc`` does not say."""
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        boot = next(int(line.split()[1]) for line in Path("/proc/stat").read_text().splitlines()
                    if line.startswith("btime "))
        return boot + int(fields[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, StopIteration):
        return None


def share_host_modules(component: str, fmi: str, digest: str) -> bool:
    """Let the FMU of ``component`` (FMI ``fmi``) built from the sources that hash to
    ``digest`` (what they hash to now: the caller has just compared it, as ``ensure_built``
    does) use this process's own ``components`` modules when it is instantiated in this
    process, instead of importing the copy it carries a second time.

    Its entry module imports the adapter and the adapter helpers as ``<tag>_lib.<module>``
    (:func:`_entry_module`); those names and their packages are bound in ``sys.modules``
    to this process's modules of the same names under ``components`` (imported now if they
    are not yet). That is sound only if those modules are of exactly the files the FMU
    carries: the package must be the one the builder reads (``COMPONENTS_DIR``) and no file
    the FMU carries may have been modified since this process started (a module imported
    before an edit would be stale). Otherwise, or where the process's start is unknown,
    nothing is bound and the FMU imports its own copy, as an instance hosted in a process
    of its own (``isolate``) and any other process loading the FMU do. Returns whether the
    names are bound."""
    if component not in COMPONENTS:
        return False
    lib = f"{entry_tag(component, fmi, digest)}_lib"
    import components
    if lib in sys.modules:
        return sys.modules[lib] is components
    if Path(components.__file__).resolve().parent != COMPONENTS_DIR.resolve():
        return False
    hashed, files = _HASHED.get(component, (None, None))
    started = _process_started()
    if started is None or any(f.stat().st_mtime >= started
                              for f in (files if hashed == digest else source_files(component))):
        return False
    modules = {}
    for name in (COMPONENTS[component][0], "fmu_adapter"):
        parts = name.split(".")
        for i in range(1, len(parts) + 1):
            sub = ".".join(parts[:i])
            modules[f"{lib}.{sub}"] = importlib.import_module(f"components.{sub}")
    sys.modules.update(modules)
    sys.modules[lib] = components
    return True


def adapter_class(component: str):
    if component not in COMPONENTS:
        raise KeyError(f"'{component}' is not a pythonfmu component")
    module, cls = COMPONENTS[component]
    return getattr(importlib.import_module(f"components.{module}"), cls)


_RUNTIME = {"2.0": "pythonfmu", "3.0": "pythonfmu3"}   #: the Python runtime each FMI version embeds


def build_component(component: str, fmi: str, path: Path) -> Path:
    """Build one component into an FMI 2.0 or 3.0 co-simulation FMU at ``path``."""
    if fmi not in _RUNTIME:
        raise ValueError(f"FMI version {fmi!r}: choose 2.0 or 3.0")
    from .model_description import model_description_xml, model_description_xml3
    cls = adapter_class(component)
    digest = source_hash(component)
    tag = entry_tag(component, fmi, digest)
    guid = str(uuid.uuid5(_GUID_NAMESPACE, f"{component}:{fmi}:{digest}"))
    write_xml = model_description_xml if fmi == "2.0" else model_description_xml3
    xml = write_xml(cls, model_identifier(component), guid, component)
    module, class_name = COMPONENTS[component]
    runtime = _runtime_dir(_RUNTIME[fmi])
    record = {"component": component, "fmi": fmi, "source_hash": digest, "builder_version": BUILDER_VERSION}
    with atomic_archive(path, record) as z:
        z.writestr("modelDescription.xml", xml)
        z.writestr("resources/slavemodule.txt", tag)
        z.writestr(f"resources/{tag}.py", _entry_module(component, tag, module, class_name, fmi))
        for src in source_files(component):
            z.write(src, f"resources/{tag}_lib/{src.relative_to(COMPONENTS_DIR).as_posix()}")
        for src in sorted(runtime.glob("*.py")):
            z.write(src, f"resources/{_RUNTIME[fmi]}/{src.name}")
        for lib in sorted((runtime / "resources" / "binaries").rglob("*")):
            if lib.suffix in (".so", ".dll", ".dylib"):
                platform = lib.parent.name
                z.write(lib, f"binaries/{platform}/{model_identifier(component)}{lib.suffix}")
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

    pythonfmu3 imports this module once and finds the class by a regular expression on
    this file (a ``class`` line naming ``Fmi3Slave``). pythonfmu 0.7 imports it and then
    executes its code again at every instantiation, with the module's namespace as
    globals and a fresh dictionary as locals; it looks for the class whose MRO reaches
    ``Fmi2Slave`` deepest among those locals and takes the module's attribute of that
    name. Three things follow:

    - it releases a reference to the module's namespace that it never took (a borrowed
      reference from PyModule_GetDict), so the second instantiation in a process would
      find the namespace freed; taking one reference per execution balances it exactly;
    - it never releases the list it makes of each local class's MRO (nor the text of
      each entry), so every class bound in those locals lives for ever: a class statement
      executed at every instantiation kept a new class (2.5 KB) per instance. The class
      is therefore defined once, at the import, and a repeated execution binds only a
      marker under the slave's name, a bare subclass of ``Fmi2Slave`` whose short MRO
      costs the least of the text that still leaks (about 0.6 KB per instance);
    - the repeated execution must bind no other class (imports included).
    """
    if fmi == "3.0":
        return (f'"""Entry module of the {component} FMU, FMI {fmi} (generated by ves-cosim build)."""\n'
                "from pythonfmu3 import Fmi3Slave\n"
                f"from {tag}_lib.{module} import {class_name} as _Adapter\n"
                f"from {tag}_lib.fmu_adapter import Fmi3Methods, keep_alive as _keep_alive\n\n\n"
                f"class {class_name}(Fmi3Methods, _Adapter, Fmi3Slave):\n"
                f'    """The {component} adapter as an FMI {fmi} co-simulation slave."""\n\n\n'
                "_keep_alive(globals())\n")
    return (f'"""Entry module of the {component} FMU, FMI {fmi} (generated by ves-cosim build)."""\n'
            f'if "{class_name}" not in globals():   # the import; pythonfmu executes this again per instance\n'
            "    from pythonfmu import Fmi2Slave\n"
            f"    from {tag}_lib.{module} import {class_name} as _Adapter\n"
            f"    from {tag}_lib.fmu_adapter import Fmi2Methods, keep_alive as _keep_alive\n\n"
            f"    class {class_name}(Fmi2Methods, _Adapter, Fmi2Slave):\n"
            f'        """The {component} adapter as an FMI {fmi} co-simulation slave."""\n\n'
            "    class _Marker(Fmi2Slave):\n"
            '        """What a repeated execution binds under the slave\'s name (see the builder)."""\n'
            "else:\n"
            f"    {class_name} = _Marker\n"
            "_keep_alive(globals())\n")
