"""Rotations and X-Y-Z fixed-axis angle kinematics shared by every component.

Conventions (docs/CONVENTIONS.md, DESIGN section 6): a pose is
(x, y, z, alpha, beta, gamma) of {P} in {I}; the rotation {P}->{I} is

    R = Rz(gamma) @ Ry(beta) @ Rx(alpha)                      (report eq (2.19))

i.e. X-Y-Z fixed-axis angles (roll alpha about x, pitch beta about y, yaw gamma
about z, all about the fixed axes of {I}). A twist is (v, omega) with omega the
angular velocity vector expressed in {I}; it is *not* the vector of angle rates.

Departures from the printed report
----------------------------------
* Report eq (2.19): element (2,2) is printed as
  ``sin g sin b sin a - cos g cos a``; the product of the elementary rotations
  gives ``sin g sin b sin a + cos g cos a`` (with the printed sign R is not
  orthonormal). :func:`rotation_xyz` builds R from the product.
* Report eq (2.27b) maps omega expressed in {P} (a 3-2-1 Euler relation) to angle
  rates. Our omega is expressed in {I}, so the relation is derived afresh in
  :func:`euler_rate_matrix`: with R = Rz Ry Rx,

      omega = gamma_dot e_z + beta_dot Rz e_y + alpha_dot Rz Ry e_x = E @ theta_dot,

      E = [[cos g cos b, -sin g, 0],
           [sin g cos b,  cos g, 0],
           [-sin b,           0, 1]],     det E = cos b.

  Report eq (2.33) is likewise replaced by omega_dot = E theta_ddot + Edot theta_dot.

Wrenches
--------
A wrench is (F, M): force (N) then moment (N m), as a (6,) array, both expressed in one
set of axes, the moment taken about one point. Two operations move it between frames
(e.g. {S} and {P}, report C "Force Measurement"), and every component uses these two:

* :func:`shift_wrench`, change of moment point: the same forces about another point,
  ``M_B = M_A + r_BA x F`` with r_BA the vector from the new point B to the old point A;
* :func:`rotate_wrench`, change of axes: ``(R F, R M)`` for the rotation R from the old
  axes to the new ones (the moment point stays).

A change of frame is a rotation and a shift, in either order as long as r is expressed in
the axes the wrench has at that moment. :func:`shift_wrench_tuple` and
:func:`rotate_wrench_tuple` are the same operations on tuples of floats, for the 2900 Hz
loops where numpy's per-call cost on 3-vectors dominates (:mod:`.vec3`).

All other functions take and return numpy arrays; angles in rad.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "rotation_x",
    "rotation_y",
    "rotation_z",
    "rotation_xyz",
    "rotation_xyz_rows",
    "angles_from_rotation",
    "skew",
    "euler_rate_matrix",
    "euler_rate_matrix_dot",
    "omega_from_angle_rates",
    "angle_rates_from_omega",
    "omega_dot_from_angle_accels",
    "angle_accels_from_omega_dot",
    "twist_from_pose_rates",
    "twist_dot_from_pose_accels",
    "twist_list",
    "twist_dot_list",
    "twist_and_twist_dot_lists",
    "pose_rates_from_twist",
    "pose_accels_from_twist_dot",
    "shift_wrench",
    "rotate_wrench",
    "shift_wrench_tuple",
    "rotate_wrench_tuple",
]

# |cos(beta)| below this makes E singular (gimbal lock at beta = +-90 deg); far
# outside the +-30 deg workspace, so reaching it means a caller bug.
_GIMBAL_EPS = 1e-9


def rotation_x(a: float) -> np.ndarray:
    """Elementary rotation about x by ``a`` rad, (3,3)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(b: float) -> np.ndarray:
    """Elementary rotation about y by ``b`` rad, (3,3)."""
    c, s = math.cos(b), math.sin(b)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(g: float) -> np.ndarray:
    """Elementary rotation about z by ``g`` rad, (3,3)."""
    c, s = math.cos(g), math.sin(g)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_xyz(angles) -> np.ndarray:
    """Rotation {P}->{I} from X-Y-Z fixed-axis angles (report eq (2.19), corrected).

    Parameters
    ----------
    angles : array_like, (3,)
        (alpha, beta, gamma) in rad.

    Returns
    -------
    R : ndarray, (3,3)
        ``Rz(gamma) @ Ry(beta) @ Rx(alpha)``; maps {P} components to {I}.
        Element (2,2) (1-based) is ``sg sb sa + cg ca``; the report prints a minus.
    """
    return np.array(rotation_xyz_rows(angles))


def rotation_xyz_rows(angles) -> list:
    """:func:`rotation_xyz` as 3 rows of 3 floats (for the tuple forms of the wrench
    operations, :func:`rotate_wrench_tuple`, without an array in between)."""
    a, b, g = float(angles[0]), float(angles[1]), float(angles[2])
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    cg, sg = math.cos(g), math.sin(g)
    return [
        [cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa],
        [sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa],
        [-sb, cb * sa, cb * ca],
    ]


def angles_from_rotation(R) -> np.ndarray:
    """X-Y-Z fixed-axis angles of a rotation matrix (inverse of :func:`rotation_xyz`).

    Parameters
    ----------
    R : array_like, (3,3)
        Rotation {P}->{I}.

    Returns
    -------
    angles : ndarray, (3,)
        (alpha, beta, gamma) in rad with beta in [-pi/2, pi/2]; alpha, gamma in
        (-pi, pi]. Unique for |beta| < 90 deg.
    """
    R = np.asarray(R, dtype=float)
    beta = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    alpha = math.atan2(R[2, 1], R[2, 2])
    gamma = math.atan2(R[1, 0], R[0, 0])
    return np.array([alpha, beta, gamma])


def skew(v) -> np.ndarray:
    """Cross-product matrix (report eq (3.10)): ``skew(v) @ w == cross(v, w)``.

    Parameters
    ----------
    v : array_like, (3,)

    Returns
    -------
    ndarray, (3,3)
    """
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def euler_rate_matrix(angles) -> np.ndarray:
    """E with omega (in {I}) = E @ (alpha_dot, beta_dot, gamma_dot).

    Derived for R = Rz(g) Ry(b) Rx(a) and omega in {I} (replaces report
    eq (2.27b), which is for omega in {P}): the columns are the {I} directions of
    the three rotation axes, Rz Ry e_x, Rz e_y and e_z.

    Parameters
    ----------
    angles : array_like, (3,)
        (alpha, beta, gamma) in rad (alpha does not enter).

    Returns
    -------
    E : ndarray, (3,3), rad/s per rad/s; det E = cos(beta).
    """
    b, g = float(angles[1]), float(angles[2])
    cb, sb = math.cos(b), math.sin(b)
    cg, sg = math.cos(g), math.sin(g)
    return np.array([[cg * cb, -sg, 0.0], [sg * cb, cg, 0.0], [-sb, 0.0, 1.0]])


def euler_rate_matrix_dot(angles, rates) -> np.ndarray:
    """Time derivative of :func:`euler_rate_matrix` along ``rates``.

    Parameters
    ----------
    angles : array_like, (3,)
        (alpha, beta, gamma), rad.
    rates : array_like, (3,)
        (alpha_dot, beta_dot, gamma_dot), rad/s.

    Returns
    -------
    Edot : ndarray, (3,3), 1/s.
    """
    b, g = float(angles[1]), float(angles[2])
    bd, gd = float(rates[1]), float(rates[2])
    cb, sb = math.cos(b), math.sin(b)
    cg, sg = math.cos(g), math.sin(g)
    return np.array(
        [
            [-sg * cb * gd - cg * sb * bd, -cg * gd, 0.0],
            [cg * cb * gd - sg * sb * bd, -sg * gd, 0.0],
            [-cb * bd, 0.0, 0.0],
        ]
    )


def _check_gimbal(cb: float) -> None:
    if abs(cb) < _GIMBAL_EPS:
        raise ValueError(
            "X-Y-Z angle rates are undefined at beta = +-90 deg (cos(beta) = %.3e)" % cb
        )


def _solve_e(angles, w) -> np.ndarray:
    # Closed-form E^-1 @ w; cheaper and clearer than a general solve.
    b, g = float(angles[1]), float(angles[2])
    cb, sb = math.cos(b), math.sin(b)
    cg, sg = math.cos(g), math.sin(g)
    _check_gimbal(cb)
    wx, wy, wz = float(w[0]), float(w[1]), float(w[2])
    ad = (cg * wx + sg * wy) / cb
    bd = -sg * wx + cg * wy
    gd = wz + sb * ad
    return np.array([ad, bd, gd])


def omega_from_angle_rates(angles, rates) -> np.ndarray:
    """Angular velocity in {I} from X-Y-Z angle rates.

    Parameters
    ----------
    angles : array_like, (3,), rad
    rates : array_like, (3,), rad/s

    Returns
    -------
    omega : ndarray, (3,), rad/s, in {I}.
    """
    return euler_rate_matrix(angles) @ np.asarray(rates, dtype=float)


def angle_rates_from_omega(angles, omega) -> np.ndarray:
    """X-Y-Z angle rates from the angular velocity in {I} (E^-1 @ omega).

    Parameters
    ----------
    angles : array_like, (3,), rad
    omega : array_like, (3,), rad/s, in {I}

    Returns
    -------
    rates : ndarray, (3,), rad/s.

    Raises
    ------
    ValueError
        At gimbal lock (|cos beta| < 1e-9).
    """
    return _solve_e(angles, omega)


def omega_dot_from_angle_accels(angles, rates, accels) -> np.ndarray:
    """Angular acceleration in {I}: omega_dot = E @ accels + Edot @ rates.

    Replaces report eq (2.33) (which is for omega in {P}).

    Parameters
    ----------
    angles : array_like, (3,), rad
    rates : array_like, (3,), rad/s
    accels : array_like, (3,), rad/s^2

    Returns
    -------
    omega_dot : ndarray, (3,), rad/s^2, in {I}.
    """
    rates = np.asarray(rates, dtype=float)
    return euler_rate_matrix(angles) @ np.asarray(accels, dtype=float) + (
        euler_rate_matrix_dot(angles, rates) @ rates
    )


def angle_accels_from_omega_dot(angles, rates, omega_dot) -> np.ndarray:
    """X-Y-Z angle accelerations: E^-1 @ (omega_dot - Edot @ rates).

    Parameters
    ----------
    angles : array_like, (3,), rad
    rates : array_like, (3,), rad/s (angle rates, not omega)
    omega_dot : array_like, (3,), rad/s^2, in {I}

    Returns
    -------
    accels : ndarray, (3,), rad/s^2.
    """
    rates = np.asarray(rates, dtype=float)
    rhs = np.asarray(omega_dot, dtype=float) - euler_rate_matrix_dot(angles, rates) @ rates
    return _solve_e(angles, rhs)


def twist_from_pose_rates(pose, pose_rates) -> np.ndarray:
    """Twist (v, omega in {I}) from pose rates (xdot, ydot, zdot, alpha_dot, ...).

    Parameters
    ----------
    pose : array_like, (6,), m and rad
    pose_rates : array_like, (6,), m/s and rad/s

    Returns
    -------
    twist : ndarray, (6,), m/s then rad/s.
    """
    return np.array(twist_list(pose, np.asarray(pose_rates, dtype=float).tolist()))


def twist_dot_from_pose_accels(pose, pose_rates, pose_accels) -> np.ndarray:
    """Twist derivative (a, omega_dot in {I}) from pose rates and accelerations.

    Parameters
    ----------
    pose : array_like, (6,), m and rad
    pose_rates : array_like, (6,), m/s and rad/s
    pose_accels : array_like, (6,), m/s^2 and rad/s^2

    Returns
    -------
    twist_dot : ndarray, (6,), m/s^2 then rad/s^2.
    """
    return np.array(twist_dot_list(pose, np.asarray(pose_rates, dtype=float).tolist(),
                                   np.asarray(pose_accels, dtype=float).tolist()))


def twist_list(pose, rates: list) -> list:
    """:func:`twist_from_pose_rates` on plain floats: ``rates`` a list of 6 floats (pose
    indexable), the twist as a list (the controller's trajectory works on floats, every
    control step, where numpy's cost per call on 3-vectors is many times the arithmetic)."""
    return rates[:3] + _omega_floats(pose, rates[3:6])


def twist_dot_list(pose, rates: list, accels: list) -> list:
    """:func:`twist_dot_from_pose_accels` on plain floats (lists of 6 floats), as
    :func:`twist_list`."""
    return _twist_dot_of(_e_trig(pose), rates, accels)


def twist_and_twist_dot_lists(pose, rates: list, accels: list) -> tuple[list, list]:
    """(:func:`twist_list`, :func:`twist_dot_list`) of one pose, its trigonometry computed
    once (the controller's admittance command, every control step); the same expressions
    on the same floats."""
    trig = _e_trig(pose)
    return rates[:3] + _omega_of(trig, rates[3:6]), _twist_dot_of(trig, rates, accels)


def _twist_dot_of(trig, rates: list, accels: list) -> list:
    """The twist derivative from the pose's :func:`_e_trig`: omega_dot = E @ accels +
    Edot @ rates (euler_rate_matrix, euler_rate_matrix_dot) written out on floats."""
    ad, bd, gd = rates[3:6]
    cb, sb, cg, sg = trig
    e0, e1, e2 = _omega_of(trig, accels[3:6])
    return accels[:3] + [e0 + ((-sg * cb * gd - cg * sb * bd) * ad + (-cg * gd) * bd),     # E accels
                         e1 + ((cg * cb * gd - sg * sb * bd) * ad + (-sg * gd) * bd),      # + Edot rates
                         e2 + (-cb * bd) * ad]


def _e_trig(pose) -> tuple[float, float, float, float]:
    """cos beta, sin beta, cos gamma, sin gamma of a pose (x, y, z, alpha, beta, gamma)."""
    b, g = float(pose[4]), float(pose[5])
    return math.cos(b), math.sin(b), math.cos(g), math.sin(g)


def _omega_floats(pose, rates) -> list:
    """E @ rates (:func:`euler_rate_matrix` at the pose's angles) on floats.

    The products and sums of the matrix product written out: the twist functions run
    every control step, where numpy's cost per call on 3-vectors is many times the
    arithmetic.
    """
    return _omega_of(_e_trig(pose), rates)


def _omega_of(trig, rates) -> list:
    """:func:`_omega_floats` from the pose's :func:`_e_trig`."""
    ad, bd, gd = rates
    cb, sb, cg, sg = trig
    return [cg * cb * ad - sg * bd, sg * cb * ad + cg * bd, gd - sb * ad]


def pose_rates_from_twist(pose, twist) -> np.ndarray:
    """Pose rates from a twist (inverse of :func:`twist_from_pose_rates`).

    Parameters
    ----------
    pose : array_like, (6,), m and rad
    twist : array_like, (6,), m/s then rad/s (omega in {I})

    Returns
    -------
    pose_rates : ndarray, (6,), m/s and rad/s.
    """
    twist = np.asarray(twist, dtype=float)
    out = np.empty(6)
    out[:3] = twist[:3]
    out[3:] = _solve_e(pose[3:6], twist[3:6])
    return out


def pose_accels_from_twist_dot(pose, pose_rates, twist_dot) -> np.ndarray:
    """Pose accelerations from a twist derivative.

    Parameters
    ----------
    pose : array_like, (6,), m and rad
    pose_rates : array_like, (6,), m/s and rad/s (e.g. from :func:`pose_rates_from_twist`)
    twist_dot : array_like, (6,), m/s^2 then rad/s^2 (omega_dot in {I})

    Returns
    -------
    pose_accels : ndarray, (6,), m/s^2 and rad/s^2.
    """
    twist_dot = np.asarray(twist_dot, dtype=float)
    out = np.empty(6)
    out[:3] = twist_dot[:3]
    out[3:] = angle_accels_from_omega_dot(pose[3:6], pose_rates[3:6], twist_dot[3:6])
    return out


def shift_wrench(W, r) -> np.ndarray:
    """Change of moment point: the same wrench about another point.

    Parameters
    ----------
    W : array_like, (6,)
        (F, M): force, N, then moment about the old point A, N m.
    r : array_like, (3,)
        r_BA, the old point A seen from the new point B (p_A - p_B), m, in the axes of W.

    Returns
    -------
    ndarray, (6,)
        (F, M + r x F): the moment about B, same axes.
    """
    W = np.asarray(W, dtype=float)
    # r x F on floats: the values of np.cross (same products and differences) at a
    # fraction of its cost on 3-vectors
    fx, fy, fz = W[:3].tolist()
    rx, ry, rz = float(r[0]), float(r[1]), float(r[2])
    out = W.copy()
    out[3:] += (ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx)
    return out


def rotate_wrench(R, W) -> np.ndarray:
    """Change of axes: the components of a wrench in another frame (same moment point).

    Parameters
    ----------
    R : array_like, (3, 3)
        Rotation from the wrench's axes to the new axes (e.g. R_PS maps {S} to {P}).
    W : array_like, (6,)
        (F, M), N and N m, in the old axes.

    Returns
    -------
    ndarray, (6,)
        (R F, R M), N and N m, in the new axes.
    """
    W = np.asarray(W, dtype=float)
    R = np.asarray(R, dtype=float)
    return np.concatenate([R @ W[:3], R @ W[3:]])


def shift_wrench_tuple(W, r) -> tuple:
    """:func:`shift_wrench` on plain floats.

    Parameters
    ----------
    W : sequence of 6 floats
        (Fx, Fy, Fz, Mx, My, Mz), N and N m, moment about the old point.
    r : sequence of 3 floats
        Old point from the new point, m, in the axes of W.

    Returns
    -------
    tuple of 6 floats
        The wrench about the new point.
    """
    fx, fy, fz, mx, my, mz = W
    return (fx, fy, fz, mx + (r[1] * fz - r[2] * fy), my + (r[2] * fx - r[0] * fz),
            mz + (r[0] * fy - r[1] * fx))


def rotate_wrench_tuple(R, W) -> tuple:
    """:func:`rotate_wrench` on plain floats.

    Parameters
    ----------
    R : 3 rows of 3 floats
        Rotation from the wrench's axes to the new axes.
    W : sequence of 6 floats
        (F, M), N and N m.

    Returns
    -------
    tuple of 6 floats
        (R F, R M).
    """
    r0, r1, r2 = R
    fx, fy, fz, mx, my, mz = W
    return (r0[0] * fx + r0[1] * fy + r0[2] * fz, r1[0] * fx + r1[1] * fy + r1[2] * fz,
            r2[0] * fx + r2[1] * fy + r2[2] * fz, r0[0] * mx + r0[1] * my + r0[2] * mz,
            r1[0] * mx + r1[1] * my + r1[2] * mz, r2[0] * mx + r2[1] * my + r2[2] * mz)
