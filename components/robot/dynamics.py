"""Robot dynamics on a moving base: iterative Newton-Euler and the static wrench.

Newton-Euler (report appendix A, which reprints Craig, *Introduction to Robotics*,
section 6.5, "iterative Newton-Euler dynamic formulation"): outward from the base, the angular velocity and
acceleration and the linear acceleration of every link frame and centre of mass; the
inertial force and moment of every link at its centre of mass; then inward, the force
f_i and moment n_i that link i-1 exerts on link i (about origin i, in frame i), and
the joint torque tau_i = n_i . z_i.

The base moves (report 2: "the base motion is combined with the motions of the joints
and propagated from the robot's first link to the end link"). The recursion starts at
the mounting-flange frame {F} with its angular velocity omega_F, angular acceleration
omega_dot_F and the linear acceleration a_F of its origin, and gravity enters as an
upward acceleration of the base, vdot_F = a_F - g (Craig 6.5's device of accelerating
the base by minus gravity), so switching gravity off is g = 0. Frame 0 is rigidly fixed to {F}; link 0 (the
pedestal) moves with it and its inertial wrench and weight are part of the robot's
wrench on the flange. A payload is merged into the last link (model.py).

The printed appendix A drops some frame super- and subscripts (its third line reads
``omega_i x (omega_i x P_{i+1})`` without the leading ``i``); the algorithm is Craig's
and is implemented as there.

Wrench conventions: a wrench is (force, moment) (DESIGN 5). ``wrench_base`` is the
wrench the robot exerts on its mounting flange, moment about the flange origin, in
{F}: minus (f, n) that the flange exerts on the robot. A robot at rest with gravity
along -z_F gives wrench_base[2] = -m g: the robot pushes the flange down.

Cost: this runs at up to 2900 Hz inside an FMU. On 3-vectors numpy's per-call overhead
dominates the arithmetic, so the recursion is written in plain Python floats on tuples
(:mod:`..vec3`) with the model's constants precomputed as floats (``RobotModel._ne``);
``benchmarks/`` measures it.

Static wrench (report appendix B, eq (B.4)): :func:`gravity_wrench` is the weight of one
rigid body about a point, the one formula every static wrench of the project is built
from (the robot's own :func:`static_wrench`, the robot-and-plates static wrench of
:mod:`.core`, the controller's gravity compensation).
"""
from __future__ import annotations

import math

import numpy as np

from ..environment import GRAVITY_M_S2
from ..vec3 import ZERO, cross, mat_t_vec, mat_vec, point_acceleration
from .model import RobotModel, mass_properties

__all__ = ["STANDARD_GRAVITY", "newton_euler", "gravity_wrench", "static_wrench"]

#: m/s^2 along -Z of {I} (components/environment.py, DESIGN 5).
STANDARD_GRAVITY = GRAVITY_M_S2

def _vec3(name: str, v) -> tuple:
    if v is None:
        return ZERO
    a = np.asarray(v, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {a.shape}")
    return (float(a[0]), float(a[1]), float(a[2]))


def _inertial(m, c, I, w, dw, vd):
    """Newton F = m vdot_c and Euler N = I dw + w x I w, at the centre of mass."""
    vc = point_acceleration(dw, w, c, vd)
    Iw = mat_vec(I, w)
    Idw = mat_vec(I, dw)
    g = cross(w, Iw)
    return (m * vc[0], m * vc[1], m * vc[2]), (Idw[0] + g[0], Idw[1] + g[1], Idw[2] + g[2])


def newton_euler(model: RobotModel, q, qd, qdd, omega_base=None, omega_dot_base=None,
                 accel_base=None, gravity=(0.0, 0.0, -STANDARD_GRAVITY)):
    """Joint torques and the wrench on the mounting flange (report appendix A).

    Parameters
    ----------
    model : RobotModel
    q, qd, qdd : array_like, (n,)
        Joint angles (rad), rates (rad/s), accelerations (rad/s^2).
    omega_base : array_like, (3,), optional
        Angular velocity of the flange frame {F}, expressed in {F}, rad/s. Default 0.
    omega_dot_base : array_like, (3,), optional
        Its angular acceleration, expressed in {F}, rad/s^2. Default 0.
    accel_base : array_like, (3,), optional
        Linear acceleration of the origin of {F} (in the inertial frame), expressed in
        {F}, m/s^2. Default 0. The flange's linear velocity does not enter.
    gravity : array_like, (3,)
        Gravity vector expressed in {F}, m/s^2; default (0, 0, -9.81) (flange level);
        zero vector switches gravity off.

    Returns
    -------
    tau : ndarray, (n,)
        Joint torques that produce the motion, N m.
    wrench_base : ndarray, (6,)
        (force N, moment N m) the robot (links 0..n and payload) exerts on its mounting
        flange, moment about the origin of {F}, expressed in {F}.
    """
    n = model.n
    ca, sa, P, off, masses, coms, inertias, R_F0, p_F0 = model._ne
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    qdd = np.asarray(qdd, dtype=float)
    if q.shape != (n,) or qd.shape != (n,) or qdd.shape != (n,):
        raise ValueError(f"{model.name}: q, qd, qdd must have shape ({n},), got "
                         f"{q.shape}, {qd.shape}, {qdd.shape}")
    wF = _vec3("omega_base", omega_base)
    dwF = _vec3("omega_dot_base", omega_dot_base)
    aF = _vec3("accel_base", accel_base)
    g = _vec3("gravity", gravity)
    ql, qdl, qddl = q.tolist(), qd.tolist(), qdd.tolist()

    # Frame 0, rigidly fixed to {F} at p_F0 with rotation R_F0 (frame 0 -> F).
    vdF = (aF[0] - g[0], aF[1] - g[1], aF[2] - g[2])
    w = mat_t_vec(R_F0, wF)
    dw = mat_t_vec(R_F0, dwF)
    vd = mat_t_vec(R_F0, point_acceleration(dwF, wF, p_F0, vdF))
    F0, N0 = _inertial(masses[0], coms[0], inertias[0], w, dw, vd)

    # Outward iterations, i = 1..n (report appendix A).
    Rs, Fs, Ns = [], [], []
    for k in range(n):
        th = ql[k] + off[k]
        ct, st = math.cos(th), math.sin(th)
        cak, sak = ca[k], sa[k]
        R = ((ct, -st, 0.0), (st * cak, ct * cak, -sak), (st * sak, ct * sak, cak))  # R_{i-1,i}
        vd = mat_t_vec(R, point_acceleration(dw, w, P[k], vd))
        wr = mat_t_vec(R, w)
        dwr = mat_t_vec(R, dw)
        qdk = qdl[k]
        w = (wr[0], wr[1], wr[2] + qdk)
        # R w_{i-1} x (qd z) = (wr_y qd, -wr_x qd, 0)
        dw = (dwr[0] + wr[1] * qdk, dwr[1] - wr[0] * qdk, dwr[2] + qddl[k])
        Fi, Ni = _inertial(masses[k + 1], coms[k + 1], inertias[k + 1], w, dw, vd)
        Rs.append(R)
        Fs.append(Fi)
        Ns.append(Ni)

    # Inward iterations, i = n..1 (report appendix A), then link 0 and the flange.
    tau = [0.0] * n
    f = ZERO
    nm = ZERO
    for k in range(n - 1, -1, -1):
        if k == n - 1:
            Rf, Rn, Pxf = ZERO, ZERO, ZERO
        else:
            R1 = Rs[k + 1]                      # R_{i,i+1}
            Rf = mat_vec(R1, f)
            Rn = mat_vec(R1, nm)
            Pxf = cross(P[k + 1], Rf)
        Fi, Ni = Fs[k], Ns[k]
        cxF = cross(coms[k + 1], Fi)
        nm = (Ni[0] + Rn[0] + cxF[0] + Pxf[0], Ni[1] + Rn[1] + cxF[1] + Pxf[1],
              Ni[2] + Rn[2] + cxF[2] + Pxf[2])
        f = (Rf[0] + Fi[0], Rf[1] + Fi[1], Rf[2] + Fi[2])
        tau[k] = nm[2]
    R1 = Rs[0]
    Rf, Rn = mat_vec(R1, f), mat_vec(R1, nm)
    Pxf = cross(P[0], Rf)
    cxF = cross(coms[0], F0)
    n0 = (N0[0] + Rn[0] + cxF[0] + Pxf[0], N0[1] + Rn[1] + cxF[1] + Pxf[1],
          N0[2] + Rn[2] + cxF[2] + Pxf[2])
    f0 = (Rf[0] + F0[0], Rf[1] + F0[1], Rf[2] + F0[2])
    fF = mat_vec(R_F0, f0)
    nF = mat_vec(R_F0, n0)
    pxf = cross(p_F0, fF)
    # The flange exerts (fF, nF + p x fF) on the robot; the robot exerts the opposite.
    wrench = np.array([-fF[0], -fF[1], -fF[2],
                       -(nF[0] + pxf[0]), -(nF[1] + pxf[1]), -(nF[2] + pxf[2])])
    return np.array(tau), wrench


def gravity_wrench(mass: float, com, gravity) -> tuple:
    """Weight of a rigid body as a wrench about a point (report appendix B, eq (B.4)).

    F = m g, M = c x (m g): the wrench the resting body exerts on what holds it.

    Parameters
    ----------
    mass : float
        kg.
    com : sequence of 3 floats
        Centre of mass from the moment point, m.
    gravity : sequence of 3 floats
        Gravity vector, m/s^2, in the axes of ``com``; zeros for no gravity.

    Returns
    -------
    tuple of 6 floats
        (F, M), N and N m, about the moment point, in the axes of ``com``. Plain floats
        (:mod:`..vec3`): the robot core calls this at 2900 Hz.
    """
    f = (mass * gravity[0], mass * gravity[1], mass * gravity[2])
    return f + cross(com, f)


def static_wrench(model: RobotModel, q, gravity=(0.0, 0.0, -STANDARD_GRAVITY)) -> np.ndarray:
    """Closed-form gravity wrench of the robot at rest (report appendix B, eq (B.4)).

    F = m g, M = c x m g for the whole robot (links 0..n and the payload), c its centre of
    mass in {F} from the link transforms (:func:`.model.mass_properties`, report eqs
    (B.1)-(B.3); eq (B.7) is the same sum written out with the transform elements).

    Parameters
    ----------
    model : RobotModel
    q : array_like, (n,)
        Joint angles, rad.
    gravity : array_like, (3,)
        Gravity vector in {F}, m/s^2; zero for no gravity.

    Returns
    -------
    wrench : ndarray, (6,)
        (force N, moment N m) the resting robot exerts on its flange, about the origin of
        {F}, in {F}; equals :func:`newton_euler`'s ``wrench_base`` at qd = qdd = 0 with
        the base at rest.
    """
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,):
        raise ValueError(f"gravity must have shape (3,), got {g.shape}")
    mass, com, _ = mass_properties(model, q)
    return np.array(gravity_wrench(mass, com, g.tolist()))
