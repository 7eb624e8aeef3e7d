"""A payload at the tool flange (``payload.mass``, ``payload.distance``): the robot carrying it
against a point mass written out by hand, its weight and its reaction on the flange."""
from __future__ import annotations

import numpy as np
import pytest

from components.manipulator.dynamics import newton_euler, static_wrench
from components.manipulator.model import link_transforms, load_robot, mass_properties, payload_at, with_payload

G = np.array([0.0, 0.0, -9.81])


def _point_in_F(model, q, distance):
    """The payload's position in {F}: on the last joint's axis, ``distance`` from frame n."""
    return (link_transforms(model, q)[-1] @ np.array([0.0, 0.0, distance, 1.0]))[:3]


def _parallel_axis(mass, r):
    return mass * (r @ r * np.eye(3) - np.outer(r, r))


@pytest.mark.parametrize("name, mass, distance", [("puma560", 2.5, 0.1), ("doss", 20.0, 0.3)])
def test_mass_properties_add_a_point_mass_on_the_last_axis(name, mass, distance):
    robot = load_robot(name)
    loaded = payload_at(robot, mass, distance)
    rng = np.random.default_rng(3)
    for _ in range(4):
        q = rng.uniform(-1.0, 1.0, robot.n)
        m0, c0, i0 = mass_properties(robot, q)
        m1, c1, i1 = mass_properties(loaded, q)
        p = _point_in_F(robot, q, distance)
        com = (m0 * c0 + mass * p) / (m0 + mass)
        assert m1 == pytest.approx(m0 + mass, rel=1e-14)
        np.testing.assert_allclose(c1, com, atol=1e-13)
        expected = i0 + _parallel_axis(m0, c0 - com) + _parallel_axis(mass, p - com)
        np.testing.assert_allclose(i1, expected, atol=1e-12)


def test_the_payload_adds_its_weight_and_its_reaction_to_the_flange_wrench():
    """Newton-Euler of the loaded robot minus the bare one: the point mass's m (g - a_p) with
    a_p its acceleration along the motion (second differences of its position)."""
    robot = load_robot("puma560")
    mass, distance = 2.5, 0.15
    loaded = payload_at(robot, mass, distance)
    q0, qd, qdd = np.full(robot.n, 0.3), np.linspace(-0.5, 0.5, robot.n), np.linspace(0.8, -0.4, robot.n)

    def q_at(t):
        return q0 + qd * t + 0.5 * qdd * t * t

    h = 1e-4
    a_p = (_point_in_F(robot, q_at(h), distance) - 2 * _point_in_F(robot, q0, distance)
           + _point_in_F(robot, q_at(-h), distance)) / h ** 2
    force = mass * (G - a_p)
    expected = np.r_[force, np.cross(_point_in_F(robot, q0, distance), force)]
    _, bare = newton_euler(robot, q0, qd, qdd, gravity=G)
    _, carried = newton_euler(loaded, q0, qd, qdd, gravity=G)
    np.testing.assert_allclose(carried - bare, expected, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(static_wrench(loaded, q0, G) - static_wrench(robot, q0, G),
                               np.r_[mass * G, np.cross(_point_in_F(robot, q0, distance), mass * G)], atol=1e-12)


def test_a_payload_joins_the_files_own_and_zero_leaves_the_model():
    robot = load_robot("puma560")
    assert payload_at(robot, 0.0) is robot
    once = with_payload(with_payload(robot, 1.0, (0.0, 0.0, 0.1)), 1.5, (0.0, 0.0, 0.1))
    both = with_payload(robot, 2.5, (0.0, 0.0, 0.1))
    q = np.full(robot.n, 0.2)
    for a, b in zip(mass_properties(once, q), mass_properties(both, q)):
        np.testing.assert_allclose(a, b, atol=1e-13)


@pytest.mark.parametrize("mass, distance, message", [
    (-1.0, 0.1, "payload.mass must be finite and >= 0 kg"),
    (float("nan"), 0.1, "payload.mass must be finite"),
    (1.0, float("inf"), "payload.distance must be finite"),
])
def test_bad_payloads_are_refused_by_name(mass, distance, message):
    with pytest.raises(ValueError, match=message):
        payload_at(load_robot("puma560"), mass, distance)
