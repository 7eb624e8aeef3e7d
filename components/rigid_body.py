"""A rigid body's inertial wrench about a reference point: its spatial inertia and its
velocity products (report ch. 3, eq (3.2)-(3.3); appendix E, eq (E.3)).

A body of mass m, centre of mass c (from the reference point, in the reference axes) and
inertia I_c about its centre, moving with the reference point's acceleration a and the
angular rate w and acceleration w', exerts on what carries it

    W = -M [a; w'] - b(w),
    M = [[m 1, -m [c x]], [m [c x], I_c - m [c x][c x]]]     (spatial inertia about the point)
    b = [m w x (w x c);  m c x (w x (w x c)) + w x I_c w]

(forces, then moments about the reference point). Shared by the SRMS plant (the robot on
the end effector) and the VES controller's compensation of the plates above the sensor.
"""
from __future__ import annotations

import numpy as np

from .vec3 import as_tuple, as_tuple33, cross, mat_vec


def cross_matrix(v) -> np.ndarray:
    """[v x], report eq (3.10): ``cross_matrix(v) @ w == np.cross(v, w)``."""
    x, y, z = (float(a) for a in v)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def inertia_tensor(inertia6) -> np.ndarray:
    """(Ixx, Iyy, Izz, Ixy, Ixz, Iyz) -> the symmetric 3 x 3 tensor (tensor elements)."""
    ixx, iyy, izz, ixy, ixz, iyz = (float(a) for a in inertia6)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def spatial_inertia(mass: float, com, inertia) -> np.ndarray:
    """M, the 6 x 6 spatial inertia about the reference point of a rigid body of ``mass``
    [kg], centre of mass ``com`` [m] and ``inertia`` about it [kg m^2]: a 3 x 3 tensor or
    the six elements (Ixx, Iyy, Izz, Ixy, Ixz, Iyz)."""
    m = float(mass)
    C = cross_matrix(com)
    inertia = np.asarray(inertia, dtype=float)
    M = np.empty((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * C
    M[3:, :3] = m * C
    M[3:, 3:] = (inertia_tensor(inertia) if inertia.shape == (6,) else inertia) - m * C @ C
    return M


def velocity_wrench(mass: float, com, inertia3, w, gyroscopic: bool = True) -> tuple:
    """b(w): the velocity products of the body's inertial wrench (forces, then moments
    about the reference point), six floats (tuple arithmetic: numpy's per-call overhead
    dominates on 3-vectors)."""
    w = as_tuple(w)
    c = as_tuple(com)
    m = float(mass)
    wwc = cross(w, cross(w, c))
    force = (m * wwc[0], m * wwc[1], m * wwc[2])
    moment = cross(c, force)
    if gyroscopic:
        g = cross(w, mat_vec(as_tuple33(inertia3), w))
        moment = (moment[0] + g[0], moment[1] + g[1], moment[2] + g[2])
    return force + moment


def combined(bodies) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about it (3 x 3) of rigid bodies given as
    (mass, com, inertia3) about one reference point and axes."""
    bodies = list(bodies)
    mass = sum(float(m) for m, _, _ in bodies)
    if mass == 0.0:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    com = sum(float(m) * np.asarray(c, float) for m, c, _ in bodies) / mass
    inertia = np.zeros((3, 3))
    for m, c, I in bodies:
        r = np.asarray(c, float) - com
        inertia += np.asarray(I, float) + float(m) * (r @ r * np.eye(3) - np.outer(r, r))
    return mass, com, inertia
