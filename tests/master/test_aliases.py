"""Renamed variables: a former name stays an FMI alias (same value reference) for one
release; a scenario using it loads with a warning naming the file and key, the default
record skips it, and comparisons map results written under it."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description

import master
from conftest import fmu_problems
from master.compare import Results, compare, load_tolerances
from ves_cosim.builders import ensure_built
from ves_cosim.renames import former_names

TWO_PROBES = """
[simulation]
stop = 0.05
[instances.a]
component = "probe"
step = 0.01
{fmi}
[instances.b]
component = "probe"
step = 0.01
[[connections]]
from = "a.y"
to = "b.u"
{record}
"""


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_a_former_name_is_an_alias_of_the_same_value_reference(fmi):
    path = ensure_built("probe", fmi)
    assert fmu_problems(path) == []
    md = read_model_description(str(path))
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["step_count"].valueReference == by_name["steps"].valueReference
    assert by_name["step_count"].description.startswith("Deprecated")
    assert master.fmi.FmuFile(path).deprecated == {"step_count": "steps"}


@pytest.mark.parametrize("fmi", ['', 'fmi = "3.0"'])
def test_a_scenario_using_a_former_name_warns_and_records_the_same_values(fmi, write_scenario):
    text = TWO_PROBES.format(fmi=fmi, record='[record]\nvariables = ["a.step_count", "a.steps"]')
    sc = master.load(write_scenario(text))
    (w,) = sc.warnings
    assert w.key == "record.variables[0]"
    assert "'a.step_count' is a deprecated name of 'a.steps'" in w.message
    r = master.simulate(sc)
    assert list(r["a.step_count"]) == list(r["a.steps"]) == [0, 1, 2, 3, 4, 5]


def test_the_default_record_skips_former_names(write_scenario):
    sc = master.load(write_scenario(TWO_PROBES.format(fmi="", record="")))
    names = {str(r) for r in sc.record}
    assert "a.steps" in names and "a.step_count" not in names and not sc.warnings


def test_results_under_a_former_name_compare_with_results_under_the_new():
    assert former_names()["step_count"] == ["steps"]
    t = np.arange(3.0)
    old = Results(t, {"a.step_count": np.array([0.0, 1.0, 2.0])}, {})
    new = Results(t, {"a.steps": np.array([0.0, 1.0, 2.0])}, {})
    tol = load_tolerances(None)
    (d,) = compare(new, old, tol, former_names())
    assert d.passed and not d.missing
    (d,) = compare(new, old, tol)           # without the table the column is missing
    assert d.missing and not d.passed
    changed = Results(t, {"a.steps": np.array([0.0, 1.0, 3.0])}, {})
    (d,) = compare(changed, old, tol, former_names())
    assert not d.passed and d.max_abs == 1.0
