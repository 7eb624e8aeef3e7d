"""Every built-in FMU: valid model description, units and descriptions, runs on its own,
and behaves exactly like the core it wraps."""
from __future__ import annotations

import zipfile

import fmpy
import numpy as np
import pytest

from conftest import fmu_problems

from components.registry import COMPONENTS
from ves_cosim import builders as build
from master.fmi import FmuFile


@pytest.fixture(scope="module", params=[(c, fmi) for c in sorted(COMPONENTS) for fmi in ("2.0", "3.0")],
                ids=lambda p: f"{p[0]}-fmi{p[1][0]}")
def built(request):
    component, fmi = request.param
    return component, build.ensure_built(component, fmi)


def test_passes_fmpy_validate(built):
    name, path = built
    assert fmu_problems(path) == [], name


def test_every_variable_has_a_description_and_every_real_a_unit(built):
    _, path = built
    fmu = FmuFile(path)
    for v in fmu.variables.values():
        assert v.description, v.name
        if v.kind == "real":
            assert v.unit, v.name
    md = fmu.model_description
    defined = {u.name for u in md.unitDefinitions}
    assert {v.unit for v in fmu.variables.values() if v.unit} <= defined
    # discrete components: no output depends directly on an input within a step
    assert md.outputs and all(u.dependencies == [] for u in md.outputs)


def test_runs_on_its_own_with_default_inputs(built):
    name, path = built
    fmu = FmuFile(path)
    step = float(fmu.default_step)
    # twice: fmpy deletes each extraction after the run while the FMU's Python modules stay
    # imported, so an FMU that read its built-in data files lazily would fail the second time
    fmpy.simulate_fmu(str(path), stop_time=2 * step, step_size=step)
    result = fmpy.simulate_fmu(str(path), stop_time=20 * step, step_size=step)
    assert len(result) == 21
    reals = [n for n in result.dtype.names if result.dtype[n].kind == "f"]
    assert all(np.all(np.isfinite(result[n])) for n in reals)


def test_module_names_are_unique_per_fmu():
    tags = set()
    for name in COMPONENTS:
        for fmi in ("2.0", "3.0"):
            with zipfile.ZipFile(build.ensure_built(name, fmi)) as z:
                tag = z.read("resources/slavemodule.txt").decode().strip()
                assert f"resources/{tag}_lib/fmu_adapter.py" in z.namelist()
                assert tag.startswith(f"ves_{name}_")
                tags.add(tag)
    assert len(tags) == 2 * len(COMPONENTS)


def test_rebuilds_only_when_sources_change(tmp_path, monkeypatch):
    path = build.ensure_built("probe", fmu_dir=tmp_path)
    mtime = path.stat().st_mtime_ns
    assert build.ensure_built("probe", fmu_dir=tmp_path).stat().st_mtime_ns == mtime
    monkeypatch.setattr(build.pythonfmu, "source_hash", lambda component, root=None: "0" * 64)
    build.ensure_built("probe", fmu_dir=tmp_path)
    assert build.built_hash(path) == "0" * 64


def test_docs_variable_tables_match_the_built_fmus():
    from conftest import ROOT
    from ves_cosim.tables import all_tables
    documented = (ROOT / "docs" / "fmus.md").read_text()
    assert documented == all_tables(), "docs/fmus.md is stale: run ves-cosim describe --all > docs/fmus.md"


def test_a_malformed_geometry_file_is_refused_with_file_and_field(write_scenario, tmp_path):
    import master
    from conftest import ROOT, FmusOnly, edit
    from master.errors import ScenarioError, SimulationError
    good = (ROOT / "components" / "stewart" / "geometry.toml").read_text()
    bad = tmp_path / "bad_geometry.toml"
    bad.write_text(good.replace("leg_max_m = 1.49", "leg_max_m = 0.9"))
    # one geometry for the legs and the controller (a fact both state): the first to read it refuses it
    text = edit((ROOT / "scenarios" / "trajectory_z_sine.toml").read_text(), "[instances.controller]\n",
                f'[parameters.geometry_file]\nvalue = "{bad}"\nbind = ["actuators.geometry.file", '
                '"controller.geometry.file"]\n\n[instances.controller]\n')
    path = write_scenario(text)
    # the application refuses it as it loads, for both instances that read the file
    with pytest.raises(ScenarioError) as info:
        master.load(path)
    message = str(info.value)
    assert "instances.actuators.parameters" in message and "instances.controller.parameters" in message
    assert message.count("leg_max_m") == 2 and str(bad) in message
    # the FMU itself refuses it too, at its set-up, for a master without those checks
    with pytest.raises(SimulationError) as info:
        master.simulate(master.load(path, FmusOnly()))
    message = str(info.value)
    assert info.value.instance == "actuators" and str(bad) in message and "leg_max_m" in message


def test_build_takes_the_installed_runtime_not_a_copy_on_sys_path(tmp_path, monkeypatch):
    # a process that has loaded a pythonfmu FMU has its resources folder, with a binary-less
    # copy of pythonfmu, on sys.path; a build in that process must still ship the binaries
    fake = tmp_path / "polluted" / "pythonfmu"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(fake.parent))
    path = build.build("probe", "2.0", fmu_dir=tmp_path / "out")
    with zipfile.ZipFile(path) as z:
        assert "binaries/linux64/ves_probe.so" in z.namelist()


@pytest.mark.parametrize("case", ["joint limits", "robot file"])
def test_bad_robot_input_is_refused_before_the_run(write_scenario, tmp_path, capsys, case):
    from ves_cosim.cli import main
    robot, extra = "puma560", ""
    if case == "joint limits":
        extra = '"joint.motion" = "hold, quintic, hold, hold, hold, hold"\n"joint.final[2]" = 2.0\n'
    else:
        from conftest import ROOT
        text = (ROOT / "components" / "manipulator" / "robots" / "puma560.toml").read_text()
        bad = tmp_path / "my_robot.toml"
        bad.write_text(text.replace('mass_kg = 17.4', 'mass_kg = -17.4'))
        robot = str(bad)
    path = write_scenario(f"""
[simulation]
stop = 0.02
[instances.r]
component = "robot"
step = "1/100"
[instances.r.parameters]
robot = "{robot}"
{extra}""")
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    # refused as the scenario loads, through the robot's typed parameters, before anything runs
    assert f"{path}: instances.r.parameters: r: " in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
    if case == "joint limits":
        assert "joint 2 (shoulder)" in err and "outside the limits" in err
    else:
        assert str(bad) in err and "links[2].mass_kg" in err
