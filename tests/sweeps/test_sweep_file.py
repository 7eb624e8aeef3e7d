"""Sweep files that cannot run are refused before any run, every problem at once, each naming
the sweep file and its key (exit 2); the points a valid file declares."""
from __future__ import annotations

import pytest

from foreign.build import build    # tests/foreign (tests/ is on sys.path: pytest puts the conftest folder there)
from master.errors import ScenarioError
from sweep_support import probe_scenario, sweep, write_sweep
from ves_cosim.sweep import read_sweep

METRIC = """
[[metrics]]
name = "y_peak"
kind = "peak"
variable = "a.y"
"""


def _refused(tmp_path, text: str, capsys) -> str:
    path = write_sweep(tmp_path, text)
    out = tmp_path / "out"
    assert sweep(path, out, "--workers", "1", "-q") == 2
    assert not (out / "runs").exists(), "a refused sweep ran something"
    return capsys.readouterr().err


def test_an_unknown_parameter_is_refused_naming_the_sweep_key(tmp_path, capsys):
    probe_scenario(tmp_path)
    err = _refused(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "a.no_such_gain"
        values = [1.0, 2.0, 3.0]
        """ + METRIC, capsys)
    assert "sweep.toml: grid[0].key: " in err and "no variable 'no_such_gain'" in err
    assert err.count("no_such_gain'") == 1, err        # one problem, not one per value


def test_an_empty_grid_and_a_value_of_the_wrong_type_are_refused_together(tmp_path, capsys):
    probe_scenario(tmp_path)
    err = _refused(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "a.offset"
        values = []
        [[grid]]
        key = "a.gain"
        values = [1.0, "two"]
        """ + METRIC, capsys)
    assert "sweep.toml: grid[0].values: empty" in err
    # the second value is checked too (the first point alone has gain 1.0)
    assert "sweep.toml: grid[1].values: 'gain' is Real; give a number, not 'two'" not in err
    assert "sweep.toml: grid[1].values[1]" in err and "not 'two'" in err


def test_a_value_outside_the_fmus_declared_range_is_refused(tmp_path, capsys):
    fmu = build(tmp_path, "2.0", edit=lambda t: t.replace('"fixed"><Real start="2"/>',
                                                         '"fixed"><Real start="2" min="0" max="10"/>'))
    (tmp_path / "foreign.toml").write_text(f"""
[simulation]
stop = 0.1
[instances.f]
fmu = "{fmu.name}"
step = 0.01
[record]
variables = ["f.y"]
""")
    err = _refused(tmp_path, """
        [sweep]
        scenario = "foreign.toml"
        [[grid]]
        key = "f.gain"
        values = [1.0, 5.0, 12.0]
        [[metrics]]
        name = "y"
        kind = "final"
        variable = "f.y"
        """, capsys)
    assert "sweep.toml: grid[0].values[2]" in err and "outside the declared range [0, 10]" in err
    assert "values[1]" not in err


def test_structural_problems_are_listed_at_once(tmp_path, capsys):
    probe_scenario(tmp_path)
    err = _refused(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        colour = "red"
        [overrides]
        "nosuch.gain" = 1.0
        [[grid]]
        key = "a.offset"
        range = [0.0, 1.0, -0.5]
        [random]
        samples = 0
        seed = 1
        [random.parameters]
        "a.gain" = { triangular = [0, 1] }
        [[metrics]]
        name = "y"
        kind = "median"
        variable = "a.y"
        [[plots]]
        file = "../p.png"
        x = "a.gain2"
        y = "y"
        """, capsys)
    for expected in ("sweep.toml: sweep.colour: unknown key", "sweep.toml: overrides.\"nosuch.gain\": cannot override",
                     "sweep.toml: grid[0].range: needs start <= stop and a step > 0",
                     "sweep.toml: random.samples: must be an integer", "sweep.toml: random.parameters.\"a.gain\"",
                     "sweep.toml: metrics[0].kind: must be one of", "sweep.toml: plots[0].file",
                     "sweep.toml: plots[0].x: 'a.gain2' is not a parameter"):
        assert expected in err, (expected, err)


def test_a_metric_of_a_variable_not_recorded_is_refused(tmp_path, capsys):
    probe_scenario(tmp_path)
    err = _refused(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "a.offset"
        values = [0.0]
        [[metrics]]
        name = "steps"
        kind = "final"
        variable = "a.steps"
        """, capsys)
    assert "sweep.toml: metrics[0].variable: 'a.steps' is not recorded by the scenario" in err


def test_a_stability_metric_takes_no_variable_and_norm_is_a_boolean(tmp_path, capsys):
    probe_scenario(tmp_path)
    err = _refused(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "a.offset"
        values = [0.0]
        [[metrics]]
        name = "verdict"
        kind = "stability"
        variable = "a.y"
        [[metrics]]
        name = "reach"
        kind = "peak"
        variables = ["a.y"]
        norm = "yes"
        [[metrics]]
        name = "last"
        kind = "final"
        variable = "a.y"
        norm = true
        """, capsys)
    for expected in ("metrics[0]: a stability metric reads no recorded variable", "metrics[1].norm: must be true or false",
                     "metrics[2].norm: unknown key"):
        assert expected in err, (expected, err)


def test_a_missing_base_scenario_and_no_points(tmp_path):
    path = write_sweep(tmp_path, """
        [sweep]
        scenario = "missing.toml"
        """)
    with pytest.raises(ScenarioError) as e:
        read_sweep(path)
    text = str(e.value)
    assert "sweep.toml: sweep.scenario: no scenario file" in text and "declares no points" in text


def test_points_are_the_product_of_cases_grid_and_samples_in_order(tmp_path):
    probe_scenario(tmp_path)
    path = write_sweep(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[cases]]
        name = "short"
        "simulation.stop" = 0.5
        [[cases]]
        name = "long"
        "simulation.stop" = 2
        [[grid]]
        name = "ratio"
        linspace = [1.0, 2.0, 3]
        set = { "a.gain" = { scale = 2.0, offset = -1.0 } }
        [random]
        samples = 2
        seed = 7
        [random.parameters]
        "a.offset" = { uniform = [0.0, 1.0] }
        """)
    sw = read_sweep(path)
    points = sw.points()
    assert len(points) == 2 * 3 * 2
    assert [p.columns["case"] for p in points[:7]] == ["short"] * 6 + ["long"]
    assert [p.columns["ratio"] for p in points[:6]] == [1.0, 1.0, 1.5, 1.5, 2.0, 2.0]
    assert [p.overrides["a.gain"] for p in points[:6:2]] == [1.0, 2.0, 3.0]
    # seeded: numpy's PCG64 with seed 7, the same draws on every machine
    import numpy as np
    draws = np.random.default_rng(7).uniform(0.0, 1.0, 2)
    assert [p.overrides["a.offset"] for p in points[:2]] == [float(draws[0]), float(draws[1])]
    assert sw.spec_of(points[7]).data["simulation"]["stop"] == 2
    assert sw.spec_of(points[7]).parameters("a")["gain"] == 1.0


def test_a_reference_takes_a_points_override_under_its_own_name(tmp_path):
    """[reference] rename: the run's a.offset is the reference's b.offset (a VES point's
    controller.modal.configuration is its direct simulation's srms.modal.configuration)."""
    from ves_cosim.sweep import read_sweep
    probe_scenario(tmp_path)
    path = write_sweep(tmp_path, """
        [sweep]
        scenario = "probe.toml"
        [[grid]]
        key = "a.offset"
        values = [0.5, 2.0]
        [reference]
        scenario = "probe.toml"
        pass = ["a.offset"]
        rename = { "a.offset" = "b.offset" }
        """)
    sweep = read_sweep(path)
    for point in sweep.points():
        params = {name: inst.get("parameters", {}) for name, inst in sweep.reference_of(point).to_dict()["instances"].items()}
        assert params["a"]["offset"] == params["b"]["offset"] == point.columns["a.offset"]
