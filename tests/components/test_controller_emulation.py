"""The VES's emulation of a modal structure at the robot's flange (controller/emulation.py):
the modes moved from the flange to {P} keep the generalised force and the motion of the
flange, and the plates' compensation is their inertial wrench."""
from __future__ import annotations

import numpy as np
import pytest

from components import frames
from components.controller import emulation
from components.rigid_body import spatial_inertia
from components.srms.generate import MODES_DIR
from components.srms.modal_data import load_modal_data
from components.stewart.mounting import load_mounting

MOUNTING = load_mounting()
R_FLANGE = MOUNTING.flange_origin_P


def test_modes_at_P_keep_the_generalised_force_of_the_wrench_at_the_flange():
    data = load_modal_data(MODES_DIR / "unberth.toml").truncated(5)
    phi_P = emulation.modes_at_P(data.phi, R_FLANGE)
    W_F = np.array([12.0, -3.0, 40.0, 2.0, -5.0, 1.5])     # at the flange, about its origin
    W_P = frames.shift_wrench(W_F, R_FLANGE)                # the same wrench about the {P} origin
    assert np.allclose(phi_P.T @ W_P, data.phi.T @ W_F, rtol=1e-12, atol=0)


def test_modes_at_P_move_the_flange_as_the_rigid_platform_does():
    data = load_modal_data(MODES_DIR / "capture.toml").truncated(3)
    eta = np.array([0.02, -0.01, 0.015])
    u_F, theta = (data.phi @ eta)[:3], (data.phi @ eta)[3:]
    x_P = emulation.modes_at_P(data.phi, R_FLANGE) @ eta
    # the flange moved with the platform's small motion: u_F = u_P + theta x r
    assert np.allclose(x_P[3:], theta, rtol=0, atol=1e-15)
    assert np.allclose(x_P[:3] + np.cross(theta, R_FLANGE), u_F, rtol=1e-12, atol=1e-15)


def test_plates_compensation_is_their_inertial_wrench_about_P():
    mass, com, inertia = emulation.plates_rigid_body(MOUNTING)
    assert mass == pytest.approx(MOUNTING.top_plate.mass_kg + MOUNTING.adapter_plate.mass_kg)
    twist_dot = np.array([0.3, -0.1, 0.5, 0.02, 0.04, -0.01])
    W = emulation.plates_compensation((mass, com, inertia), np.array([0, 0, 1.0, 0, 0, 0]), np.zeros(6), twist_dot)
    assert np.allclose(W, spatial_inertia(mass, com, inertia) @ twist_dot, rtol=1e-12)
    assert W[2] == pytest.approx(mass * 0.5 + mass * (0.02 * com[1] - 0.04 * com[0]), rel=1e-12)
