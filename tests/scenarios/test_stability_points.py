"""The points of the stability plane a sweep will call: the scenario of a point and its
predicted growth rate for both loops."""
from __future__ import annotations

import math

import numpy as np
import pytest

import master
from components.controller.admittance import load_admittance_model
from components.stability import acceleration_feedback as af
from ves_cosim.stability_points import FZ_CAPACITY_N, base_model_text, full_loop_point, idealised_point, rigid_mass_scenario


def test_the_idealised_point_is_appendix_E():
    rc = af.crossing_mass_ratio(25.0, 0.3)
    assert idealised_point(0.98 * rc, 25.0, 0.3) < 0.0 < idealised_point(1.02 * rc, 25.0, 0.3)


def test_the_point_scenario_has_the_base_and_the_mass_asked_for(tmp_path):
    path = rigid_mass_scenario(1.2, 20.0, 0.15, base_mass=300.0, folder=tmp_path)
    scenario = master.load(path)
    ctrl, robot = scenario.instances["controller"].parameters, scenario.instances["robot"].parameters
    model = load_admittance_model(ctrl["admittance.file"])
    M, C, K = (np.diag(m) for m in (model.M, model.C, model.K))
    np.testing.assert_allclose(np.sqrt(K / M) / (2 * math.pi), 100.0 / 20.0, rtol=1e-12)   # F = f / 20
    np.testing.assert_allclose(C / (2 * np.sqrt(K * M)), 0.15, rtol=1e-12)
    assert M[0] == 300.0 and M[3] == 150.0
    assert robot["top_plate.mass"] + robot["adapter_plate.mass"] == pytest.approx(1.2 * 300.0)
    assert ctrl["mounting.file"] == robot["mounting.file"]       # the controller compensates these plates


def test_a_point_at_numpy_numbers_is_the_point_at_python_floats(tmp_path):
    # numpy 2 writes np.float64(...) in a list's repr, which is no TOML
    f, zeta = np.geomspace(25.0, 400.0, 5)[1], np.float64(0.1)
    assert base_model_text(f, zeta, np.float64(150.0), 100.0) == base_model_text(float(f), 0.1, 150.0, 100.0)
    path = rigid_mass_scenario(1.0, f, zeta, base_mass=150.0, folder=tmp_path)
    model = load_admittance_model(master.load(path).instances["controller"].parameters["admittance.file"])
    np.testing.assert_allclose(np.sqrt(np.diag(model.K) / np.diag(model.M)) / (2 * math.pi), 100.0 / f, rtol=1e-12)


def test_a_weight_beyond_the_sensor_capacity_is_refused():
    with pytest.raises(ValueError, match="Fz capacity"):
        rigid_mass_scenario(1.0, gravity=True, base_mass=1.01 * FZ_CAPACITY_N / 9.81)


@pytest.mark.parametrize("mass_ratio,status", [(0.5, "stable"), (2.5, "unstable")])
def test_the_full_loop_point_predicts_either_side_of_the_boundary(mass_ratio, status):
    p = full_loop_point(mass_ratio)
    assert p.status == status
    assert (p.verdict.growth_per_s > 0.0) is (status == "unstable")
