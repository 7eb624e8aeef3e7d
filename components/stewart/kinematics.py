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

Performance: these run at 2900 Hz inside the actuator FMU, where numpy's cost per
call, not the arithmetic, sets the price: no Python loops over legs, a handful of
(6,3)/(6,6) arrays per call, the legs of a pose in one matrix product and the row-wise
cross products in one einsum. A time loop carries a :class:`PoseSolution` (the pose, its
legs and the LU factors of its inverse Jacobian) from tick to tick
(:func:`solve_forward`): Newton's first step reuses the factors, so a tick factorizes one
6x6 matrix, which then also serves the twist and its derivative
(:func:`twist_from_leg_rates`, :func:`twist_dot_from_leg_accels`).
The safety quantities (:func:`joint_angles`, :func:`adjacent_leg_distances`,
:func:`safety_quantities`, every control step in the controller) are the exception: after
the legs' matrix product they work on plain floats, leg by leg, because their many
short operations (branches, clamps, atan2) cost less as Python arithmetic on six legs
than as numpy calls on (6,) arrays.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from scipy.linalg import lapack

from ..frames import euler_rate_matrix, rotation_xyz, rotation_xyz_rows

__all__ = [
    "PlatformGeometry",
    "KinematicsError",
    "leg_vectors",
    "inverse_kinematics",
    "forward_kinematics",
    "PoseSolution",
    "pose_solution",
    "solve_forward",
    "twist_from_leg_rates",
    "twist_dot_from_leg_accels",
    "newton_raphson_jacobian",
    "inverse_jacobian",
    "inverse_velocity",
    "forward_velocity",
    "inverse_acceleration",
    "forward_acceleration",
    "joint_angles",
    "adjacent_leg_distances",
    "segment_distances",
    "safety_quantities",
    "safety_quantities_lists",
    "safety_quantities_of_floats",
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


#: Levi-Civita symbol: einsum with it is the row-wise cross product in one call, with the
#: values of the component formula a_1 b_2 - a_2 b_1, ... (products of +-1 and sums with
#: zeros are exact), at a fraction of the cost of six column products.
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0
_EPS.setflags(write=False)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n,3) arrays (a (3,) broadcasts)."""
    if a.ndim == 1:
        return np.einsum("ijk,j,nk->ni", _EPS, a, b)
    return np.einsum("ijk,nj,nk->ni", _EPS, a, b)


def _legs(geom: PlatformGeometry, pose):
    """R (3,3), r_i = R P_i (6,3) and l_i (6,3) for a pose."""
    R = rotation_xyz(pose[3:6])
    # ndarray.dot: @'s BLAS product (the same bits) at half its cost per call on a (6,3)
    # by (3,3) product (the controller's every step)
    r = geom.platform_joints.dot(R.T)
    l = r + (np.asarray(pose[0:3], dtype=float) - geom.base_joints)
    return R, r, l


def _leg_rows(geom: PlatformGeometry, p: list) -> tuple[list, list]:
    """:func:`_legs`' R as 3 rows of 3 floats and l_i as 6 rows of 3 floats (the float forms)
    for the pose given as 6 floats."""
    rows = rotation_xyz_rows(p[3:6])
    r = geom.platform_joints.dot(np.array(rows).T)      # as _legs (rotation_xyz is these rows)
    # r_i + (p - B_i) on floats: _legs' two array operations, the same roundings, where
    # numpy's broadcast of p over the (6, 3) joints costs more than the 36 float operations
    px, py, pz = p[0], p[1], p[2]
    return rows, [[rx + (px - bx), ry + (py - by), rz + (pz - bz)]
                  for (rx, ry, rz), (bx, by, bz) in zip(r.tolist(), _base_rows(geom))]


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

#: Largest contraction step_k / step_{k-1} for which Newton-Raphson keeps the Jacobian
#: factorization of an earlier iterate (a chord step). The error left after a chord step is
#: about that ratio times the step, so a pose accepted with step <= tol is within 1e-3 tol
#: (1e-15 m or rad at the default tol: round-off) of the exact Newton iterate; a slower
#: contraction (a guess far from the solution) refactorizes at the current iterate, which
#: makes the next step an exact Newton step.
_CHORD_CONTRACTION = 1e-3


class _Platform:
    """Per-geometry constants of the forward-kinematics loop: P1 = [P_i, 1] (6, 4) and
    B (6, 3), so that the legs of a pose are one matrix product (:func:`_legs_at`)."""

    __slots__ = ("P1", "B")

    def __init__(self, geom: PlatformGeometry):
        P = np.asarray(geom.platform_joints, dtype=float)
        self.P1 = np.ascontiguousarray(np.hstack([P, np.ones((6, 1))]))
        self.B = np.array(geom.base_joints, dtype=float)
        self.P1.setflags(write=False)
        self.B.setflags(write=False)


def _legs_at(plat: _Platform, X):
    """r_i = R P_i (6,3), l_i (6,3) and (cos beta, sin beta, cos gamma, sin gamma) at a pose.

    One product [P_i, 1] @ [[R^T, R^T], [0, p]] gives r_i and r_i + p; l_i = r_i + p - B_i.
    """
    x, y, z, a, b, g = X
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    cg, sg = math.cos(g), math.sin(g)
    # R = Rz(g) Ry(b) Rx(a) (frames.rotation_xyz); M holds R^T twice and p
    r00, r01, r02 = cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa
    r10, r11, r12 = sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa
    r20, r21, r22 = -sb, cb * sa, cb * ca
    M = np.array((r00, r10, r20, r00, r10, r20,
                  r01, r11, r21, r01, r11, r21,
                  r02, r12, r22, r02, r12, r22,
                  0.0, 0.0, 0.0, x, y, z)).reshape(4, 6)
    Y = plat.P1 @ M
    return Y[:, :3], Y[:, 3:] - plat.B, (cb, sb, cg, sg)


class PoseSolution:
    """A platform pose with its legs and the LU factors of its inverse Jacobian.

    What forward velocity and acceleration need at the pose, and the Jacobian the next
    Newton-Raphson (:func:`solve_forward` from this pose) starts with, so a time loop
    that carries the solution from tick to tick factorizes one 6x6 matrix per tick.
    Build with :func:`pose_solution` or :func:`solve_forward`; its arrays are not to be
    modified.

    Attributes
    ----------
    pose : ndarray, (6,)
        x, y, z [m], alpha, beta, gamma [rad].
    r : ndarray, (6,3)
        r_i = R P_i, m.
    l : ndarray, (6,3)
        Leg vectors l_i = p + R P_i - B_i, m.
    length_sq, length : ndarray, (6,)
        |l_i|^2 [m^2] and |l_i| [m].
    M : ndarray, (6,6)
        Rows (l_i, r_i x l_i) = |l_i| times the rows of the inverse Jacobian (``J``).
    lu, piv : ndarray or None
        LAPACK getrf factors of ``M``; None when it is singular.
    euler : tuple of 4 floats
        (cos beta, sin beta, cos gamma, sin gamma), the entries of E(Theta)
        (:func:`..frames.euler_rate_matrix`).
    """

    __slots__ = ("pose", "r", "l", "length_sq", "length", "M", "lu", "piv", "euler", "platform")

    def __init__(self, pose, r, l, length_sq, length, M, lu, piv, euler, platform):
        self.pose = pose
        self.r = r
        self.l = l
        self.length_sq = length_sq
        self.length = length
        self.M = M
        self.lu = lu
        self.piv = piv
        self.euler = euler
        self.platform = platform

    @property
    def J(self) -> np.ndarray:
        """Inverse Jacobian (6,6), rows (u_i, r_i x u_i) (:func:`inverse_jacobian`)."""
        return self.M / self.length[:, None]


def _solution(plat: _Platform, pose: np.ndarray, r: np.ndarray, l: np.ndarray, s2: np.ndarray,
              euler: tuple) -> PoseSolution:
    # The rows of J^-1 scaled by |l_i|: (l_i, r_i x l_i). Scaling rows changes no solution
    # of the systems solved with it and saves the divisions; Fortran order lets getrf
    # factorize it in place of a copy.
    M = np.empty((6, 6), order="F")
    M[:, :3] = l
    np.einsum("ijk,nj,nk->ni", _EPS, r, l, out=M[:, 3:])
    lu, piv, info = lapack.dgetrf(M)
    if info != 0:
        lu = piv = None
    return PoseSolution(pose, r, l, s2, np.sqrt(s2), M, lu, piv, euler, plat)


def pose_solution(geom: PlatformGeometry, pose) -> PoseSolution:
    """The legs and the factorized inverse Jacobian at a pose.

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,), m and rad

    Returns
    -------
    PoseSolution
    """
    pose = np.array(pose, dtype=float)
    if pose.shape != (6,):
        raise ValueError(f"pose must have shape (6,), got {pose.shape}")
    plat = _Platform(geom)
    r, l, euler = _legs_at(plat, pose.tolist())
    return _solution(plat, pose, r, l, (l * l).sum(1), euler)


def _check_lengths(lengths) -> np.ndarray:
    L = np.asarray(lengths, dtype=float)
    if L.shape == (6,):
        Ls = L.tolist()
        # min > 0 refuses non-positive lengths; a finite sum refuses inf and nan
        if min(Ls) > 0.0 and math.isfinite(sum(Ls)):
            return L
    raise KinematicsError(f"forward kinematics needs 6 finite positive leg lengths, got {L!r}")


def solve_forward(geom: PlatformGeometry, lengths, start: PoseSolution, tol: float = 1e-12,
                  max_iter: int = 50) -> PoseSolution:
    """Pose from leg lengths by Newton-Raphson from a solved pose (report eqs (2.22)-(2.23)).

    The engine of :func:`forward_kinematics`. Newton's Jacobian is the inverse Jacobian in
    disguise, J_NR = 2 diag(|l_i|) J^-1 diag(I, E(Theta)) = 2 M diag(I, E), so a step
    solves with the LU factors of M that ``start`` (a solution at the guess) carries: no
    Jacobian to build or factorize for the first, exact Newton step. Later steps keep
    those factors (chord steps) while the steps contract by at least
    ``_CHORD_CONTRACTION`` per iteration, and refactorize at the current iterate
    otherwise; a pose is accepted when its step is <= ``tol`` and either exact or
    contracted that fast, so it is the Newton pose to round-off. In a 2900 Hz loop from
    the previous tick's solution the platform moves less than a micrometre per tick and
    two steps (one exact, one chord) converge.

    Parameters
    ----------
    geom : PlatformGeometry
        The geometry ``start`` was solved for.
    lengths : array_like, (6,)
        Leg lengths, m.
    start : PoseSolution
        The guess and its factors (:func:`pose_solution`, or the previous solve).
    tol : float
        Converged when the largest Newton step component is <= tol (m or rad).
    max_iter : int
        Iteration limit.

    Returns
    -------
    PoseSolution
        At the converged pose; ``start`` itself when it already solves the lengths to
        round-off (a step <= ``_ROUNDOFF_STEP``), so forward kinematics is idempotent.

    Raises
    ------
    KinematicsError
        As :func:`forward_kinematics`.
    """
    L = _check_lengths(lengths)
    L2 = L * L
    plat = start.platform
    here = ref = start            # the solution at the current iterate; the one whose factors are used
    X = start.pose.tolist()
    r, l, s2, euler = start.r, start.l, start.length_sq, start.euler
    fresh = True                  # ref is at X: the step is an exact Newton step
    prev = math.inf
    step = float("nan")
    f = s2 - L2
    for _ in range(max_iter):
        if ref.lu is None or ref.euler[0] == 0.0:
            res = float(np.max(np.abs(f)))
            raise KinematicsError(
                f"forward kinematics: J_NR singular at pose {ref.pose.tolist()}; "
                f"residual max|f_i| = {res:.3e} m^2",
                res,
            )
        # 2 M (dp, E dTheta) = f, then E dTheta -> dTheta in closed form
        # (E = [[cg cb, -sg, 0], [sg cb, cg, 0], [-sb, 0, 1]], det E = cos beta).
        y0, y1, y2, y3, y4, y5 = lapack.dgetrs(ref.lu, ref.piv, f)[0].tolist()
        cb, sb, cg, sg = ref.euler
        y0 *= 0.5
        y1 *= 0.5
        y2 *= 0.5
        d3 = 0.5 * (cg * y3 + sg * y4) / cb
        d4 = 0.5 * (cg * y4 - sg * y3)
        d5 = 0.5 * y5 + sb * d3
        step = max(abs(y0), abs(y1), abs(y2), abs(d3), abs(d4), abs(d5))
        if not math.isfinite(y0 + y1 + y2 + d3 + d4 + d5):
            step = float("nan")
            break
        if step <= _ROUNDOFF_STEP:
            # already a solution to round-off: unchanged, so FK is idempotent
            return here if here is not None else _solution(plat, np.array(X), r, l, s2, euler)
        X = [X[0] - y0, X[1] - y1, X[2] - y2, X[3] - d3, X[4] - d4, X[5] - d5]
        r, l, euler = _legs_at(plat, X)
        s2 = (l * l).sum(1)
        if step <= tol and (fresh or step <= _CHORD_CONTRACTION * prev):
            return _solution(plat, np.array(X), r, l, s2, euler)
        if step > _CHORD_CONTRACTION * prev:
            here = ref = _solution(plat, np.array(X), r, l, s2, euler)
            fresh = True
        else:
            here = None
            fresh = False
        prev = step
        f = s2 - L2
    res = float(np.max(np.abs(f)))
    raise KinematicsError(
        f"forward kinematics did not converge in {max_iter} iterations: "
        f"residual max|f_i| = {res:.3e} m^2, last step {step:.3e}",
        res,
    )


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
        previous pose (2-3 iterations instead of 5-7), or carry the
        :class:`PoseSolution` and call :func:`solve_forward`, which also keeps the
        factorized Jacobian.
    tol : float
        Converged when the largest Newton step component is <= tol (m or rad), taken
        with a fresh Jacobian or after a contraction by 1e-3 (:func:`solve_forward`),
        so the pose error is then far below tol.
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
    L = _check_lengths(lengths)
    start = pose_solution(geom, geom.home_pose if guess is None else guess)
    return solve_forward(geom, L, start, tol, max_iter).pose.copy()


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
    return np.ascontiguousarray(pose_solution(geom, pose).J)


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


def _solve(sol: PoseSolution, b: np.ndarray, what: str) -> np.ndarray:
    """x with J^-1 x = b, solved as M x = |l| b (M = diag(|l|) J^-1)."""
    if sol.lu is None:
        raise KinematicsError(f"{what}: inverse Jacobian singular")
    return lapack.dgetrs(sol.lu, sol.piv, sol.length * b)[0]


def twist_from_leg_rates(sol: PoseSolution, lengths_dot) -> np.ndarray:
    """Twist from leg rates at a solved pose (report eq (2.24)): J^-1 twist = Ldot.

    Parameters
    ----------
    sol : PoseSolution
    lengths_dot : array_like, (6,), m/s

    Returns
    -------
    twist : ndarray, (6,), (v [m/s], omega [rad/s]) in {I}.
    """
    return _solve(sol, np.asarray(lengths_dot, dtype=float), "forward velocity")


def _velocity_products(sol: PoseSolution, twist, lengths_dot=None):
    """Ldot (6,) and |ldot_i|^2 + l_i.(w x (w x r_i)) (6,) of the acceleration relation.

    J^-1 twist_dot = Lddot + c, c_i = (Ldot_i^2 - |ldot_i|^2 - l_i.(w x (w x r_i))) / L_i;
    Ldot = J^-1 twist, or ``lengths_dot`` when the twist was solved from them.
    """
    twist = np.asarray(twist, dtype=float)
    r, l = sol.r, sol.l
    _, _, _, wx, wy, wz = twist.tolist()
    # w x r_i = skew(w) r_i and w x (w x r_i) = (w w^T - |w|^2 I) r_i, as rows: one product
    # r @ [skew(w)^T, w w^T - |w|^2 I]
    w2 = wx * wx + wy * wy + wz * wz
    W = np.array((0.0, wz, -wy, wx * wx - w2, wx * wy, wx * wz,
                  -wz, 0.0, wx, wy * wx, wy * wy - w2, wy * wz,
                  wy, -wx, 0.0, wz * wx, wz * wy, wz * wz - w2)).reshape(3, 6)
    Y = r @ W
    ldot = Y[:, :3] + twist[0:3]
    if lengths_dot is None:
        # Ldot_i = u_i . ldot_i = (l_i . v + (r_i x l_i) . w) / L_i: M's rows are (l_i, r_i x l_i)
        Ld = (sol.M @ twist) / sol.length
    else:
        Ld = np.asarray(lengths_dot, dtype=float)
    return Ld, (ldot * ldot + l * Y[:, 3:]).sum(1)


def _accel_c(sol: PoseSolution, twist) -> np.ndarray:
    """The velocity-product term c (6,) of J^-1 twist_dot = Lddot + c, m/s^2."""
    Ld, S = _velocity_products(sol, twist)
    return (Ld * Ld - S) / sol.length


def twist_dot_from_leg_accels(sol: PoseSolution, twist, lengths_ddot, lengths_dot=None) -> np.ndarray:
    """Twist derivative from leg accelerations at a solved pose (report eqs (2.32)-(2.34)).

    Parameters
    ----------
    sol : PoseSolution
    twist : array_like, (6,)
        (v, omega) in {I} (e.g. from :func:`twist_from_leg_rates`).
    lengths_ddot : array_like, (6,), m/s^2
    lengths_dot : array_like, (6,), m/s, optional
        The leg rates ``twist`` was solved from (:func:`twist_from_leg_rates`): then
        J^-1 twist is known and not recomputed (they agree to the solve's round-off).

    Returns
    -------
    twist_dot : ndarray, (6,), (a [m/s^2], omega_dot [rad/s^2]) in {I}.
    """
    if sol.lu is None:
        raise KinematicsError("forward acceleration: inverse Jacobian singular")
    Ld, S = _velocity_products(sol, twist, lengths_dot)
    # M twist_dot = |l| (Lddot + c) = |l| Lddot + Ldot^2 - S   (M = diag(|l|) J^-1)
    rhs = sol.length * np.asarray(lengths_ddot, dtype=float) + (Ld * Ld - S)
    return lapack.dgetrs(sol.lu, sol.piv, rhs)[0]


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
    return twist_from_leg_rates(pose_solution(geom, pose), lengths_dot)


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
    sol = pose_solution(geom, pose)
    return sol.J @ np.asarray(twist_dot, dtype=float) - _accel_c(sol, twist)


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
    return twist_dot_from_leg_accels(pose_solution(geom, pose), twist, lengths_ddot)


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
    legs = l.tolist()
    uj, sj = _joint_angles_of(R[:, 2].tolist(), legs, _lengths_of(legs))
    return np.array(uj), np.array(sj)


def _joint_angles_of(normal: list, legs: list, L: list) -> tuple[list, list]:
    """:func:`joint_angles` (as lists) from a pose's platform normal R e_z (3 floats), its legs
    l_i and lengths L_i (floats).

    On plain floats, leg by leg: six legs' worth of arithmetic costs less in Python
    than the dozens of numpy calls it takes on (6,) arrays (the controller runs this
    every step). atan2(|u x n|, u . n) with u = l / L is taken as atan2(|l x n|, l . n):
    the common factor 1/L cancels in atan2 (one rounding fewer). A leg of zero or
    undefined length has no direction: its angles are NaN.
    """
    nx, ny, nz = normal
    uj, sj = [], []
    for (lx, ly, lz), Li in zip(legs, L):
        if not Li > 0.0:
            uj.append(math.nan)
            sj.append(math.nan)
            continue
        # atan2(|u x n|, u . n) is accurate near 0 where arccos is not.
        uj.append(math.atan2(math.hypot(lx, ly), lz))           # n = e_z of {I}
        cx, cy, cz = ly * nz - lz * ny, lz * nx - lx * nz, lx * ny - ly * nx   # l x n
        sj.append(math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), lx * nx + ly * ny + lz * nz))
    return uj, sj


def _lengths_of(legs: list) -> list:
    """|l_i| of legs given as 3 floats each: np.sqrt(np.sum(l * l, axis=1))'s values (a sum
    of three is ((x + y) + z) there too, and both square roots are correctly rounded)."""
    return list(map(math.sqrt, _squared_lengths(legs)))


def _squared_lengths(legs: list) -> list:
    """|l_i|^2 of legs given as 3 floats each, x x + y y + z z."""
    return [x * x + y * y + z * z for x, y, z in legs]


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
    return np.array(_adjacent_distances_of(_base_rows(geom), l.tolist()))


def _adjacent_distances_of(B: list, d: list, squared: list | None = None) -> list:
    """:func:`adjacent_leg_distances` (as a list) from the base joints B_i and legs l_i (3 floats each).

    :func:`segment_distances` for segment i = B_i -> B_i + l_i against segment i+1, on
    plain floats pair by pair: for six pairs that costs less than segment_distances' numpy
    calls on (6,) arrays (the controller runs it every step). Per pair, segment_distances'
    formulas and branches (Ericson, sec. 5.1.9), written out in one loop (a call and a clip
    call per pair cost as much as the arithmetic); both segments must have non-zero length
    (ZeroDivisionError otherwise). ``squared``: the legs' |l_i|^2 (:func:`_squared_lengths`,
    the values the pair's a and e are), when the caller has them.
    """
    if squared is None:
        squared = _squared_lengths(d)
    out = []
    for i in range(6):
        j = i + 1 if i < 5 else 0
        p1x, p1y, p1z = B[i]
        p2x, p2y, p2z = B[j]
        ux, uy, uz = d[i]
        vx, vy, vz = d[j]
        rx, ry, rz = p1x - p2x, p1y - p2y, p1z - p2z
        a, e = squared[i], squared[j]       # ux ux + uy uy + uz uz, vx vx + ...
        f = vx * rx + vy * ry + vz * rz
        c = ux * rx + uy * ry + uz * rz
        b = ux * vx + uy * vy + uz * vz
        denom = a * e - b * b
        # Parallel segments (denom ~ 0): any s works; take s = 0 and let t clamp.
        if denom <= 1e-14 * a * e:
            s = 0.0
        else:                               # clamped to [0, 1]; NaN stays NaN (as np.clip)
            s = (b * f - c * e) / denom
            s = 0.0 if s < 0.0 else 1.0 if s > 1.0 else s
        t = (b * s + f) / e
        # t outside [0, 1]: clamp it and take the s closest to that end
        if t < 0.0:
            s, t = -c / a, 0.0
            s = 0.0 if s < 0.0 else 1.0 if s > 1.0 else s
        elif t > 1.0:
            s, t = (b - c) / a, 1.0
            s = 0.0 if s < 0.0 else 1.0 if s > 1.0 else s
        dx = (p1x + ux * s) - (p2x + vx * t)
        dy = (p1y + uy * s) - (p2y + vy * t)
        dz = (p1z + uz * s) - (p2z + vz * t)
        out.append(math.sqrt(dx * dx + dy * dy + dz * dz))
    return out


def _base_rows(geom: PlatformGeometry) -> list:
    """B_i as 6 rows of 3 floats: the geometry's own (StewartGeometry.base_joint_rows), or made
    from its array for any other platform geometry."""
    rows = getattr(geom, "base_joint_rows", None)
    return geom.base_joints.tolist() if rows is None else rows


def safety_quantities(geom: PlatformGeometry, pose) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Leg lengths, joint angles and adjacent-leg distances of one pose, its legs computed once.

    The values of :func:`inverse_kinematics`, :func:`joint_angles` and
    :func:`adjacent_leg_distances` (what the controller's safety checks look at,
    every control period), at the cost of one leg computation instead of three.

    Parameters
    ----------
    geom : PlatformGeometry
    pose : array_like, (6,)

    Returns
    -------
    lengths, universal, spherical, adjacent : ndarray, (6,)
        m, rad, rad, m.
    """
    return tuple(np.array(v) for v in safety_quantities_lists(geom, pose))


def safety_quantities_lists(geom: PlatformGeometry, pose) -> tuple[list, list, list, list]:
    """:func:`safety_quantities` as four lists of 6 floats (the controller checks them on
    floats before it builds its arrays)."""
    return safety_quantities_of_floats(geom, np.asarray(pose, dtype=float).reshape(6).tolist())


def safety_quantities_of_floats(geom: PlatformGeometry, pose: list) -> tuple[list, list, list, list]:
    """:func:`safety_quantities_lists` of a pose given as a list of 6 floats (the controller
    has its command's floats)."""
    R, legs = _leg_rows(geom, pose)       # the rest on floats, see _joint_angles_of
    squared = _squared_lengths(legs)
    L = list(map(math.sqrt, squared))   # _lengths_of
    uj, sj = _joint_angles_of([R[0][2], R[1][2], R[2][2]], legs, L)
    dist = _adjacent_distances_of(_base_rows(geom), legs, squared)
    return L, uj, sj, dist
