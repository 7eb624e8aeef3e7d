"""The rigid payload's reaction on an accelerating base (report E.3), against Newton-Euler
for one rigid body written out by hand."""
from __future__ import annotations

import numpy as np
import pytest

from components.payload.core import PayloadParams, inertia_matrix, payload_wrench


def test_point_mass_on_the_reference_point_is_minus_m_a():
    p = PayloadParams(12.0)
    w = payload_wrench(p, [1.0, -2.0, 3.0, 0.5, 0.1, -0.2])
    np.testing.assert_allclose(w, [-12.0, 24.0, -36.0, 0, 0, 0], atol=1e-14)


def test_offset_body_matches_newton_euler_of_one_body():
    rng = np.random.default_rng(1)
    c = rng.normal(size=3) * 0.3
    I = inertia_matrix(0.4, 0.5, 0.6, 0.01, -0.02, 0.03)
    p = PayloadParams(7.5, c, I)
    for _ in range(5):
        a, alpha = rng.normal(size=3), rng.normal(size=3)
        a_com = a + np.cross(alpha, c)              # no velocity terms (linearised)
        force_on_base = -7.5 * a_com
        moment_on_base = np.cross(c, force_on_base) - I @ alpha
        np.testing.assert_allclose(payload_wrench(p, np.r_[a, alpha]),
                                   np.r_[force_on_base, moment_on_base], rtol=1e-13, atol=1e-13)
    assert np.allclose(p.spatial_inertia, p.spatial_inertia.T)


def test_bad_payloads_are_refused():
    with pytest.raises(ValueError, match="mass"):
        PayloadParams(-1.0)
    with pytest.raises(ValueError, match="symmetric"):
        PayloadParams(1.0, inertia_kg_m2=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]])


def test_core_outputs_zero_before_the_first_step_then_the_sampled_reaction():
    # appendix E's sample and hold: nothing is sampled before t_0, then each step holds the
    # reaction to the acceleration sampled at its start
    from components.payload import core
    p = PayloadParams(12.0)
    a = np.array([1.0, -2.0, 3.0, 0.0, 0.0, 0.0])
    state, out = core.initial_state(p, core.PayloadInputs(a))
    np.testing.assert_array_equal(out.wrench, np.zeros(6))
    state, out = core.step(p, state, core.PayloadInputs(a), 0.01)
    np.testing.assert_array_equal(out.wrench, payload_wrench(p, a))
