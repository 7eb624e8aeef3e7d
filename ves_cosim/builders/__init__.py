"""FMU builders of the built-in components.

Two kinds: the Python components of ``components/`` packaged with pythonfmu (FMI 2.0)
and pythonfmu3 (FMI 3.0) by :mod:`.pythonfmu`, and the native C twins ``actuators_c``,
``robot_c`` and ``sensor_c`` (FMI 2.0 and 3.0) compiled with the system compiler by
:mod:`.native`. :func:`ensure_built` gives the path
of a component's FMU in the FMU folder, building it first when it is missing or was
built from other sources (decided by content hash, see each builder).
"""
from __future__ import annotations

from pathlib import Path

from components.registry import COMPONENTS

from ..paths import default_fmu_dir
from . import native, pythonfmu
from .archive import built_hash

#: Built from native sources: name -> the FMI versions built.
NATIVE = {name: native.FMI_VERSIONS for name in native.TWINS}
#: The Python component each native one is the twin of (what to use without a compiler).
PYTHON_TWINS = {name: twin.reference for name, twin in native.TWINS.items()}


def component_names() -> list[str]:
    """Every built-in component: the pythonfmu ones, then the native ones."""
    return sorted(COMPONENTS) + sorted(NATIVE)


def fmu_path(component: str, fmi: str = "2.0", fmu_dir: Path | None = None) -> Path:
    """Where a built-in component's FMU lives: ``<fmu_dir>/<component>.fmu`` (FMI 2.0) or
    ``<fmu_dir>/fmi3/<component>.fmu``."""
    base = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    return base / f"{component}.fmu" if fmi == "2.0" else base / "fmi3" / f"{component}.fmu"


def _check_known(component: str, fmi: str) -> None:
    if component in NATIVE:
        if fmi not in NATIVE[component]:
            raise KeyError(f"the native component '{component}' is built for FMI "
                           + ", ".join(NATIVE[component]) + " only")
    elif component not in COMPONENTS:
        raise KeyError(f"unknown component '{component}'; built-in components are: "
                       + ", ".join(component_names()))
    if fmi not in ("2.0", "3.0"):
        raise KeyError(f"FMI version {fmi!r}: choose 2.0 or 3.0")


def build(component: str, fmi: str = "2.0", fmu_dir: Path | None = None) -> Path:
    """Build a component's FMU now (even if an up-to-date one exists); returns its path."""
    _check_known(component, fmi)
    if component in NATIVE:
        return native.build_native(component, fmi, fmu_dir, force=True)
    return pythonfmu.build_component(component, fmi, fmu_path(component, fmi, fmu_dir))


def ensure_built(component: str, fmi: str = "2.0", fmu_dir: Path | None = None) -> Path:
    """Path of the component's FMU, built first if missing or built from other sources."""
    _check_known(component, fmi)
    if component in NATIVE:
        return native.build_native(component, fmi, fmu_dir)
    path = fmu_path(component, fmi, fmu_dir)
    if not path.is_file() or built_hash(path) != pythonfmu.source_hash(component):
        pythonfmu.build_component(component, fmi, path)
    return path


def share_host_modules(component: str, fmi: str, path: Path) -> bool:
    """Let the current FMU ``path`` of a pythonfmu component (just given by
    :func:`ensure_built`) use this process's own ``components`` modules when instantiated
    here (:func:`.pythonfmu.share_host_modules`); False for a native one, or when it cannot."""
    if component in NATIVE:
        return False
    digest = built_hash(path)
    return digest is not None and pythonfmu.share_host_modules(component, fmi, digest)


def build_all(fmi_versions=("2.0",), fmu_dir: Path | None = None) -> list[Path]:
    """Build every pythonfmu component for the given FMI versions."""
    return [build(c, fmi, fmu_dir) for c in sorted(COMPONENTS) for fmi in fmi_versions]
