"""Inverse and forward kinematics of the 6-6 Stewart platform (report 2.5, appendix C).

All functions are pure functions of a platform geometry (:class:`PlatformGeometry`:
what they read of a :class:`~.geometry.StewartGeometry`) and one pose at a time. This
module does not import :mod:`.geometry`: the geometry file's loader checks its home pose
with these functions, so the dependency runs one way, geometry -> kinematics.

Poses are (x, y, z, alpha, beta, gamma) of {P} in {I} with
R = Rz(gamma) Ry(beta) Rx(alpha) (report eq (2.19), see :mod:`..frames`); twists
are (v, omega) with omega in {I}; twist derivatives are (a, omega_dot) in {I}.

Equations
---------
Leg vector (report eqs (2.18), (2.20), C.11), r_i = R P_i::

    l_i = p + R P_i - B_i,        L_i = |l_i|                 (report C.12, eq 2.21)

Forward position (report eqs (2.22)-(2.23)): Newton-Raphson on
f_i(X) = |l_i|^2 - L_i^2 in Euler coordinates X = (p, alpha, beta, gamma). The
printed eq (2.22) has (B_ix^2 + B_iy^2)^2 and (P_ix^2 + P_iy^2)^2 where expanding
|l_i|^2 gives |B_i|^2 + |P_i|^2 (and eq (2.21) prints L_i^2 = ||l_i||_2 for
L_i^2 = ||l_i||^2); we work with |l_i|^2 directly and differentiate it::

    df_i/dp     = 2 l_i
    df_i/dTheta = 2 (r_i x l_i)^T E(Theta)

(since dR = skew(E dTheta) R with E from :func:`..frames.euler_rate_matrix`).

Velocity (report eqs (2.24)-(2.29)): Ldot_i = u_i . (v + omega x r_i), so the
inverse Jacobian row is (u_i, r_i x u_i), u_i = l_i / L_i. This is the report's
eq (2.29) with omega in {I}: the report maps omega in {P} through eq (2.27b)'s
[A]; with omega in {I} the row follows directly and needs no [A].

Acceleration (report eqs (2.30)-(2.34), redone in vector form): differentiating
l_i . l_i = L_i^2 twice, with ldot_i = v + omega x r_i and
lddot_i = a + omega_dot x r_i + omega x (omega x r_i)::

    u_i . a + (r_i x u_i) . omega_dot
        = Lddot_i + (Ldot_i^2 - |ldot_i|^2 - l_i . (omega x (omega x r_i))) / L_i

Every second-order term is kept. The printed eq (2.30) keeps only the diagonal
of the Hessian (d^2F/dX_j^2 Xdot_j^2), which drops the cross terms between axes
and gives wrong accelerations for combined motions (DESIGN section 6); eq (2.33)
is for omega in {P}. Neither is used.

Safety quantities (report C, Safety Checks): joint angles (leg axis against the
base normal at the universal joints and against the platform normal at the
spherical joints) and the minimum distance between the axes of adjacent legs.

Performance: these run at 2900 Hz inside the actuator FMU; each call builds a
handful of (6,3)/(6,6) arrays and no Python loops over legs.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from ..frames import euler_rate_matrix, rotation_xyz

__all__ = [
    "PlatformGeometry",
    "KinematicsError",
    "leg_vectors",
    "inverse_kinematics",
    "forward_kinematics",
    "newton_raphson_jacobian",
    "inverse_jacobian",
    "inverse_velocity",
    "forward_velocity",
    "inverse_acceleration",
    "forward_acceleration",
    "joint_angles",
    "adjacent_leg_distances",
    "segment_distances",
]


class PlatformGeometry(Protocol):
    """What the kinematics reads of a platform geometry (a ``StewartGeometry`` has it).

    Attributes
    ----------
    base_joints : ndarray, (6, 3)
        B_i, universal-joint centres in {I}, m.
    platform_joints : ndarray, (6, 3)
        P_i, spherical-joint centres in {P}, m.
    home_pose : ndarray, (6,)
        The default starting pose of :func:`forward_kinematics`, m and rad.
    """

    base_joints: np.ndarray
    platform_joints: np.ndarray
    home_pose: np.ndarray


class KinematicsError(ValueError):
    """Forward kinematics failed (no convergence, singular Jacobian, bad input).

    Attributes
    ----------
    residual : float
        max_i |f_i| = max_i ||l_i|^2 - L_i^2| at the last iterate, m^2
        (nan when not applicable).
    """

    def __init__(self, message: str, residual: float = float("nan")):
        super().__init__(message)
        self.residual = residual


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # Row-wise cross product of (n,3) arrays; faster than np.cross for small n.
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _legs(geom: PlatformGeometry, pose):
    """R (3,3), r_i = R P_i (6,3) and l_i (6,3) for a pose."""
    R = rotation_xyz(pose[3:6])
    r = geom.platform_joints @ R.T
    l = r + (np.asarray(pose[0:3], dtype=float) - geom.base_joints)
    return R, r, l


def leg_vectors(geom: PlatformGeometry, pose) -> np.ndarray:
    """Leg vectors l_i = p + R P_i - B_i in {I} (report eqs (2.18), (2.20), C.11).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)
        x, y, z [m], alpha, beta, gamma [rad].

    Returns
    -------
    ndarray, (6,3), m; row i points from base joint i to platform joint i.
    """
    return _legs(geom, pose)[2]


def inverse_kinematics(geom: PlatformGeometry, pose) -> np.ndarray:
    """Leg lengths for a pose (report C.11-C.12).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,), m and rad

    Returns
    -------
    lengths : ndarray, (6,), m (joint centre to joint centre).
    """
    l = _legs(geom, pose)[2]
    return np.sqrt(np.sum(l * l, axis=1))


def newton_raphson_jacobian(geom: PlatformGeometry, pose) -> np.ndarray:
    """J_NR = df/dX of f_i = |l_i|^2 - L_i^2 in Euler coordinates (report eq (2.23)).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)

    Returns
    -------
    ndarray, (6,6); row i = 2 (l_i, (r_i x l_i)^T E), units m and m^2/rad.
    """
    _, r, l = _legs(geom, pose)
    J = np.empty((6, 6))
    J[:, :3] = 2.0 * l
    J[:, 3:] = 2.0 * (_cross(r, l) @ euler_rate_matrix(pose[3:6]))
    return J


#: A Newton step below this is round-off (double precision resolves ~2e-16 m on a 1 m pose,
#: and J_NR^-1 amplifies the residual's rounding by its condition number); taking it would
#: only move a converged pose by noise, so a pose at rest would jitter in its last bits.
_ROUNDOFF_STEP = 1e-14


def forward_kinematics(
    geom: PlatformGeometry, lengths, guess=None, tol: float = 1e-12, max_iter: int = 50
) -> np.ndarray:
    """Pose from leg lengths by Newton-Raphson (report eqs (2.22)-(2.23)).

    Parameters
    ----------
    geom : PlatformGeometry
    lengths : array_like, (6,)
        Leg lengths, m.
    guess : array_like, (6,), optional
        Starting pose; ``geom.home_pose`` if None. In a time loop pass the
        previous pose (2-3 iterations instead of 5-7).
    tol : float
        Converged when the largest Newton step component is <= tol (m or rad).
        Newton converges quadratically, so the pose error is then far below tol.
        A guess that already solves the constraints to round-off is returned
        unchanged, so ``forward_kinematics(geom, L, guess=forward_kinematics(geom, L))``
        is exactly its guess.
    max_iter : int
        Iteration limit.

    Returns
    -------
    pose : ndarray, (6,), m and rad.

    Raises
    ------
    KinematicsError
        Lengths not finite/positive, J_NR singular, or no convergence within
        ``max_iter``; the message and ``.residual`` give max |f_i| in m^2.
    """
    L = np.asarray(lengths, dtype=float)
    if L.shape != (6,) or not np.all(np.isfinite(L)) or np.any(L <= 0.0):
        raise KinematicsError(f"forward kinematics needs 6 finite positive leg lengths, got {L!r}")
    L2 = L * L
    X = np.array(geom.home_pose if guess is None else guess, dtype=float)
    J = np.empty((6, 6))
    res = float("nan")
    step = float("nan")
    for _ in range(max_iter):
        R, r, l = _legs(geom, X)
        f = np.sum(l * l, axis=1) - L2
        res = float(np.max(np.abs(f)))
        J[:, :3] = 2.0 * l
        J[:, 3:] = 2.0 * (_cross(r, l) @ euler_rate_matrix(X[3:6]))
        try:
            dX = np.linalg.solve(J, f)
        except np.linalg.LinAlgError:
            raise KinematicsError(
                f"forward kinematics: J_NR singular at pose {X.tolist()}; "
                f"residual max|f_i| = {res:.3e} m^2",
                res,
            ) from None
        step = float(np.max(np.abs(dX)))
        if not math.isfinite(step):
            break
        if step <= _ROUNDOFF_STEP:
            return X  # already a solution to round-off: unchanged, so FK is idempotent
        X -= dX
        if step <= tol:
            return X
    raise KinematicsError(
        f"forward kinematics did not converge in {max_iter} iterations: "
        f"residual max|f_i| = {res:.3e} m^2, last step {step:.3e}",
        res,
    )


def inverse_jacobian(geom: PlatformGeometry, pose) -> np.ndarray:
    """Map from twist (v, omega in {I}) to leg rates (report eq (2.29), omega in {I}).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)

    Returns
    -------
    ndarray, (6,6); row i = (u_i, r_i x u_i), u_i unit leg vector, r_i = R P_i;
    columns 0-2 dimensionless, 3-5 m/rad.
    """
    _, r, l = _legs(geom, pose)
    u = l / np.sqrt(np.sum(l * l, axis=1))[:, None]
    J = np.empty((6, 6))
    J[:, :3] = u
    J[:, 3:] = _cross(r, u)
    return J


def inverse_velocity(geom: PlatformGeometry, pose, twist) -> np.ndarray:
    """Leg rates Ldot = J^-1 twist (inverse of report eq (2.24)).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)
    twist : array_like, (6,)
        (v [m/s], omega [rad/s]) in {I}.

    Returns
    -------
    ndarray, (6,), m/s.
    """
    return inverse_jacobian(geom, pose) @ np.asarray(twist, dtype=float)


def _solve(A: np.ndarray, b: np.ndarray, what: str) -> np.ndarray:
    try:
        return np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        raise KinematicsError(f"{what}: inverse Jacobian singular") from None


def forward_velocity(geom: PlatformGeometry, pose, lengths_dot) -> np.ndarray:
    """Twist from leg rates (report eq (2.24)), solving J^-1 twist = Ldot.

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)
        Current pose (e.g. from :func:`forward_kinematics`).
    lengths_dot : array_like, (6,), m/s

    Returns
    -------
    twist : ndarray, (6,), (v [m/s], omega [rad/s]) in {I}.
    """
    return _solve(
        inverse_jacobian(geom, pose), np.asarray(lengths_dot, dtype=float), "forward velocity"
    )


def _accel_terms(geom: PlatformGeometry, pose, twist):
    """Inverse Jacobian and the velocity-product term c of the acceleration relation.

    J^-1 twist_dot = Lddot + c, c_i = (Ldot_i^2 - |ldot_i|^2 - l_i.(w x (w x r_i))) / L_i.
    """
    twist = np.asarray(twist, dtype=float)
    _, r, l = _legs(geom, pose)
    L = np.sqrt(np.sum(l * l, axis=1))
    u = l / L[:, None]
    v = twist[0:3]
    w = np.broadcast_to(twist[3:6], (6, 3))
    wr = _cross(w, r)
    ldot = v + wr
    Ld = np.sum(u * ldot, axis=1)
    wwr = _cross(w, wr)
    c = (Ld * Ld - np.sum(ldot * ldot, axis=1) - np.sum(l * wwr, axis=1)) / L
    J = np.empty((6, 6))
    J[:, :3] = u
    J[:, 3:] = _cross(r, u)
    return J, c


def inverse_acceleration(geom: PlatformGeometry, pose, twist, twist_dot) -> np.ndarray:
    """Leg accelerations (report eq (2.31), redone in vector form with every term).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)
    twist : array_like, (6,)
        (v, omega) in {I}, m/s and rad/s.
    twist_dot : array_like, (6,)
        (a, omega_dot) in {I}, m/s^2 and rad/s^2.

    Returns
    -------
    ndarray, (6,), m/s^2.
    """
    J, c = _accel_terms(geom, pose, twist)
    return J @ np.asarray(twist_dot, dtype=float) - c


def forward_acceleration(geom: PlatformGeometry, pose, twist, lengths_ddot) -> np.ndarray:
    """Twist derivative from leg accelerations (report eqs (2.32)-(2.34), vector form).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)
    twist : array_like, (6,)
        (v, omega) in {I} (e.g. from :func:`forward_velocity`).
    lengths_ddot : array_like, (6,), m/s^2

    Returns
    -------
    twist_dot : ndarray, (6,), (a [m/s^2], omega_dot [rad/s^2]) in {I}.
    """
    J, c = _accel_terms(geom, pose, twist)
    return _solve(J, np.asarray(lengths_ddot, dtype=float) + c, "forward acceleration")


def joint_angles(geom: PlatformGeometry, pose) -> tuple[np.ndarray, np.ndarray]:
    """Angles of the legs at their joints (report C, Joint Limits).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)

    Returns
    -------
    universal : ndarray, (6,), rad
        Angle between leg axis u_i and the base normal e_z of {I}.
    spherical : ndarray, (6,), rad
        Angle between leg axis u_i and the platform normal R e_z.
    """
    R, _, l = _legs(geom, pose)
    L = np.sqrt(np.sum(l * l, axis=1))
    # atan2(|u x n|, u . n) is accurate near 0 where arccos is not.
    cu = l[:, 2] / L
    su = np.hypot(l[:, 0], l[:, 1]) / L
    n = R[:, 2]
    cs = (l @ n) / L
    ln = _cross(l, np.broadcast_to(n, (6, 3)))
    ss = np.sqrt(np.sum(ln * ln, axis=1)) / L
    return np.arctan2(su, cu), np.arctan2(ss, cs)


def segment_distances(p1, q1, p2, q2) -> np.ndarray:
    """Minimum distances between segments p1-q1 and p2-q2, row by row.

    Closest points of two segments (Ericson, Real-Time Collision Detection,
    sec. 5.1.9), vectorised; both segments must have non-zero length.

    Parameters
    ----------
    p1, q1, p2, q2 : ndarray, (n,3)

    Returns
    -------
    ndarray, (n,)
    """
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = np.sum(d1 * d1, axis=1)
    e = np.sum(d2 * d2, axis=1)
    f = np.sum(d2 * r, axis=1)
    c = np.sum(d1 * r, axis=1)
    b = np.sum(d1 * d2, axis=1)
    denom = a * e - b * b
    # Parallel segments (denom ~ 0): any s works; take s = 0 and let t clamp.
    parallel = denom <= 1e-14 * a * e
    s = np.where(parallel, 0.0, np.clip((b * f - c * e) / np.where(parallel, 1.0, denom), 0.0, 1.0))
    t = (b * s + f) / e
    lo = t < 0.0
    hi = t > 1.0
    s = np.where(lo, np.clip(-c / a, 0.0, 1.0), np.where(hi, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    diff = p1 + d1 * s[:, None] - (p2 + d2 * t[:, None])
    return np.sqrt(np.sum(diff * diff, axis=1))


def adjacent_leg_distances(geom: PlatformGeometry, pose) -> np.ndarray:
    """Minimum distance between the axes of adjacent legs (report C, Collide).

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)

    Returns
    -------
    ndarray, (6,), m; entry i (0-based) is between leg i+1 and leg i+2 (cyclic,
    so entry 5 is legs 6 and 1); each leg is the segment from B_i to p + R P_i.
    """
    _, _, l = _legs(geom, pose)
    start = geom.base_joints
    end = start + l
    nxt = np.roll(np.arange(6), -1)
    return segment_distances(start, end, start[nxt], end[nxt])
