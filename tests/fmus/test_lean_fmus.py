"""Lean FMUs: each carries its component's package and the shared modules it imports
(ves_cosim/builders/closure.py), and its up-to-date hash covers exactly those files, so an
edit rebuilds only the FMUs it touches."""
from __future__ import annotations

import shutil
import zipfile

import pytest

from components.registry import COMPONENTS
from ves_cosim import builders
from ves_cosim.builders import native, pythonfmu
from ves_cosim.paths import COMPONENTS_DIR

#: the subsystems: each FMU's package, none of which may travel in another's FMU
SUBSYSTEMS = {"actuators", "controller", "robot", "sensor", "srms", "payload", "probe"}


def hashes(root) -> dict[str, str]:
    """Every built-in FMU's up-to-date hash over the components tree at ``root``."""
    out = {c: pythonfmu.source_hash(c, root) for c in COMPONENTS}
    out.update({t: native.native_source_hash(t, "2.0", root) for t in native.TWINS})
    return out


@pytest.fixture
def tree(tmp_path):
    root = tmp_path / "components"
    shutil.copytree(COMPONENTS_DIR, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def touched(tree, relative: str) -> set[str]:
    before = hashes(tree)
    path = tree / relative
    path.write_text(path.read_text(encoding="utf-8") + "\n# an edit\n", encoding="utf-8")
    after = hashes(tree)
    return {c for c in before if before[c] != after[c]}


def test_the_hashes_of_a_copy_are_the_trees():
    assert hashes(COMPONENTS_DIR) == hashes(COMPONENTS_DIR)


@pytest.mark.parametrize("component", ["payload", "srms", "probe"])
def test_an_edit_of_a_core_rebuilds_that_components_fmus_only(tree, component):
    core = "probe/fmu.py" if component == "probe" else f"{component}/core.py" if (
        COMPONENTS_DIR / component / "core.py").exists() else f"{component}/fmu.py"
    assert touched(tree, core) == {component}


def test_an_edit_of_the_sensor_core_rebuilds_the_sensor_and_its_twin(tree):
    assert touched(tree, "sensor/core.py") == {"sensor", "sensor_c"}


def test_an_edit_of_a_shared_module_rebuilds_the_fmus_that_import_it(tree):
    changed = touched(tree, "stewart/kinematics.py")
    carrying = {c for c in COMPONENTS if tree / "stewart/kinematics.py" in pythonfmu.source_files(c, tree)}
    carrying |= {t for t in native.TWINS if tree / "stewart/kinematics.py" in native.python_sources(t, tree)}
    assert changed == carrying
    assert {"actuators", "actuators_c"} <= changed and not changed & {"payload", "probe", "srms", "sensor"}


def test_deciding_whether_fmus_are_current_imports_no_physics():
    import subprocess
    import sys
    code = ("import sys; from ves_cosim.builders import pythonfmu, native; "
            "[pythonfmu.source_hash(c) for c in ('controller', 'actuators')]; native.native_source_hash('actuators_c'); "
            "print(sorted(m for m in sys.modules if m.startswith(('scipy', 'components.actuators', "
            "'components.controller', 'components.stewart'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_an_fmus_archive_holds_no_module_of_another_component(tmp_path):
    for component in sorted(COMPONENTS):
        path = builders.build(component, "2.0", tmp_path)
        with zipfile.ZipFile(path) as z:
            tag = z.read("resources/slavemodule.txt").decode().strip()
            lib = f"resources/{tag}_lib/"
            carried = {n[len(lib):] for n in z.namelist() if n.startswith(lib)}
            own = {"controller"} if component == "admittance" else {component}
            # modules only: a shared reader may carry another subsystem's data file (the
            # controller's gravity compensation reads the sensor's sensor.toml)
            packages = {n.split("/")[0] for n in carried if "/" in n and n.endswith(".py")}
            assert not packages & (SUBSYSTEMS - own), (component, sorted(packages & (SUBSYSTEMS - own)))
            text = b"".join(z.read(lib + n) for n in carried if n.endswith(".py"))
            if component != "probe":
                assert b"hang_at_step" not in text and b"crash_at_step" not in text
            assert {p.relative_to(COMPONENTS_DIR).as_posix() for p in pythonfmu.source_files(component)} == carried


def test_the_fmus_that_read_modal_data_carry_the_built_in_configurations(tree):
    """The srms plant and the controller's admittance read the same modal data files
    (components/modal/configurations/, a data folder of an imported module): both FMUs
    carry every one, and an edit of one rebuilds the FMUs carrying it and no other."""
    from components.modal.structure import CONFIGURATIONS, MODES_DIR
    files = {MODES_DIR / f"{name}.toml" for name in CONFIGURATIONS}
    assert sorted(p.name for p in MODES_DIR.glob("*.toml")) == sorted(p.name for p in files)
    for component in ("controller", "srms"):
        assert files <= set(pythonfmu.source_files(component)), component
    changed = touched(tree, "modal/configurations/unberth.toml")
    carrying = {c for c in COMPONENTS if tree / "modal/configurations/unberth.toml" in pythonfmu.source_files(c, tree)}
    assert changed == carrying
    assert {"controller", "srms"} <= changed and not changed & {"actuators", "robot", "sensor", "payload", "probe"}
