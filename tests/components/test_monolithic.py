"""The monolithic robot-on-base reference against an independent linear solution."""
from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from components.controller.admittance import physical_model
from components.robot import core
from components.robot.monolithic import simulate
from components.stewart.geometry import load_geometry
from components.stewart.mounting import load_mounting

HOME = load_geometry().home_pose


def test_plates_on_a_mass_spring_damper_follow_the_linear_coupled_solution():
    # no robot, gravity off: the base carries only the two plates, a rigid body of mass m
    # at height h above the {P} origin. For small motions its reaction is -M_s xdd with
    # the spatial inertia M_s about the {P} origin, so (M + M_s) xdd + C xd + K x = 0,
    # solved exactly with expm. The difference is the neglected velocity-product and
    # large-angle terms: second order in the 1 mm / 1 mrad amplitude, about 1e-3 relative.
    M = np.diag([500.0, 500, 500, 250, 250, 250]); C = np.diag([500.0, 500, 500, 250, 250, 250])
    K = np.diag([1500.0, 2500, 4000, 1500, 1000, 2000])
    params = core.make_params("none", gravity=False)
    mt = load_mounting()
    bodies = [mt.top_plate, mt.adapter_plate]
    m = sum(b.mass_kg for b in bodies)
    Ms = np.zeros((6, 6))
    for b in bodies:
        c = np.asarray(b.centre_P)
        cx = np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])
        Ms += np.block([[b.mass_kg * np.eye(3), -b.mass_kg * cx],
                        [b.mass_kg * cx, b.inertia_P - b.mass_kg * cx @ cx]])
    assert m > 20
    x0 = np.array([1e-3, -1e-3, 1e-3, 1e-3, -1e-3, 1e-3])
    res = simulate(params, physical_model(M, C, K).modes, HOME, 2.0, sample_times=np.linspace(0, 2, 21),
                   x0=x0)
    Mt = M + Ms
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-np.linalg.solve(Mt, K), -np.linalg.solve(Mt, C)]])
    for t, x in zip(res.time, res.x):
        exact = (expm(A * t) @ np.r_[x0, np.zeros(6)])[:6]
        np.testing.assert_allclose(x, exact, rtol=0, atol=2e-3 * np.max(np.abs(x0)))
    # and the coupling is really there: the plates' height couples x with beta
    free = (expm(np.block([[np.zeros((6, 6)), np.eye(6)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
                 * 2.0) @ np.r_[x0, np.zeros(6)])[:6]
    assert np.max(np.abs(free - res.x[-1])) > 1e-2 * np.max(np.abs(x0))
