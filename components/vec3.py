"""3-vector algebra on tuples of plain floats, for the 2900 Hz loops.

On 3-vectors numpy's per-call overhead (dispatch and allocation of every small array)
costs far more than the arithmetic, so code on 3-vectors works on tuples of floats with
these helpers. The hardware-rate recursions (Newton-Euler of :mod:`.robot.dynamics`, the
robot on the platform of :mod:`.robot.core`) write these operations out in place, in the
same order: there even a Python function call per operation costs more than its
arithmetic. Matrices are tuples of three row tuples. Every function takes any indexable
of floats and returns tuples.
"""
from __future__ import annotations

__all__ = ["ZERO", "cross", "mat_vec", "mat_t_vec", "point_acceleration", "as_tuple", "as_tuple33"]

#: The zero 3-vector.
ZERO = (0.0, 0.0, 0.0)


def as_tuple(v) -> tuple:
    """(3,) array-like -> tuple of three floats."""
    return (float(v[0]), float(v[1]), float(v[2]))


def as_tuple33(m) -> tuple:
    """(3, 3) array-like -> tuple of three row tuples of floats."""
    return (as_tuple(m[0]), as_tuple(m[1]), as_tuple(m[2]))


def cross(a, b) -> tuple:
    """a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def mat_vec(R, v) -> tuple:
    """R @ v."""
    r0, r1, r2 = R
    return (r0[0] * v[0] + r0[1] * v[1] + r0[2] * v[2],
            r1[0] * v[0] + r1[1] * v[1] + r1[2] * v[2],
            r2[0] * v[0] + r2[1] * v[1] + r2[2] * v[2])


def mat_t_vec(R, v) -> tuple:
    """R.T @ v."""
    r0, r1, r2 = R
    return (r0[0] * v[0] + r1[0] * v[1] + r2[0] * v[2],
            r0[1] * v[0] + r1[1] * v[1] + r2[1] * v[2],
            r0[2] * v[0] + r1[2] * v[1] + r2[2] * v[2])


def point_acceleration(dw, w, p, a) -> tuple:
    """Acceleration of the point p of a rigid body: dw x p + w x (w x p) + a.

    Parameters
    ----------
    dw : (3,) angular acceleration, rad/s^2
    w : (3,) angular velocity, rad/s
    p : (3,) the point from the body's reference point, m
    a : (3,) acceleration of the reference point, m/s^2

    All in the same axes; the result is in them too, m/s^2.
    """
    wp = cross(w, p)
    t1 = cross(dw, p)
    t2 = cross(w, wp)
    return (t1[0] + t2[0] + a[0], t1[1] + t2[1] + a[1], t1[2] + t2[2] + a[2])
