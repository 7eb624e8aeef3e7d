"""Monolithic reference: a robot rigidly on a modal base, one ODE, no sampling.

What the VES emulates, without the VES: the base moves in the six platform coordinates x
(displacements from home; report C.2) as the modes of a :class:`~..modal.model.ModalModel`
(x = Phi eta; an admittance model's ``modes``, e.g. report table 4.1's
mass-spring-damper), and is driven by the dynamic wrench ``W`` the moving robot (and, by
default, the plates the VES sensor also carries) exerts on it: forces and moments about
the {P} origin in {I}, gravity's static part removed, exactly the quantity the VES
controller computes from its sensor (components/controller/force.py, gravity.py). No
sensor, no sampling, no filters, no actuators: the coupled equations are integrated with
scipy.integrate.solve_ivp at tight tolerances.

``W`` depends on the base acceleration (the robot's inertia), affinely, because
Newton-Euler is linear in accelerations at a given state: ``W = W0 + J xdd`` with ``W0``
the wrench at zero base acceleration and column i of ``J`` the change for a unit
acceleration of coordinate i. The modes then obey (I - Phi^T J Phi) eta'' = Phi^T W0 -
D eta' - K eta (:func:`~..modal.model.accelerations`): with J = -M_r the augmented modal
mass of report eqs 3.11-3.12, the same mathematics as the SRMS modal plant.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .. import frames
from ..modal.model import ModalModel, accelerations
from .core import RobotParams, outputs_at


@dataclass(frozen=True)
class MonolithicResult:
    time: np.ndarray       #: (n,) s
    x: np.ndarray          #: (n, 6) base displacement from home, m and rad
    xd: np.ndarray         #: (n, 6)
    wrench: np.ndarray     #: (n, 6) dynamic wrench on the base, about the {P} origin, in {I}
    nfev: int


def _wrench_on_base(params: RobotParams, t: float, home, x, xd, xdd) -> np.ndarray:
    pose = home + x
    twist = frames.twist_from_pose_rates(pose, xd)
    twist_dot = frames.twist_dot_from_pose_accels(pose, xd, xdd)
    out = outputs_at(params, t, pose, twist, twist_dot)
    W_S = out.wrench_sensor - out.wrench_static
    # {S} about its origin -> {P} about its origin -> {I} components (report C, C.1)
    m = params.mounting
    W_P = frames.shift_wrench(frames.rotate_wrench(m.R_PS, W_S), m.sensor_origin_P)
    return frames.rotate_wrench(frames.rotation_xyz(pose[3:6]), W_P)


def simulate(params: RobotParams, base: ModalModel, home, t_end: float,
             sample_times=None, rtol: float = 1e-10, atol: float = 1e-13,
             x0=None, xd0=None) -> MonolithicResult:
    """Integrate robot and base together from rest (or x0, xd0) to ``t_end``.

    Parameters
    ----------
    params : RobotParams
        The robot, its trajectory and the plates.
    base : ModalModel
        The base's modes (an admittance model's ``modes``).
    home : array_like, (6,)
        Platform pose at x = 0, m and rad.
    t_end : float
        s.
    sample_times : array_like, optional
        Output times, s; default every 10 ms.
    rtol, atol : float
        solve_ivp tolerances (DOP853) on the modal state.
    x0, xd0 : array_like (6,), optional
        Initial displacement and rate; they must lie in the span of the mode shapes.

    Returns
    -------
    MonolithicResult
    """
    if not isinstance(base, ModalModel):
        raise TypeError("the monolithic reference needs the base's modes (a ModalModel; "
                        "an admittance model's .modes)")
    Phi = np.asarray(base.Phi)
    n = base.n_modes
    pinv = np.linalg.pinv(Phi)
    home = np.asarray(home, dtype=float)
    eye = np.eye(6)

    def modal(x6):
        eta = pinv @ x6
        if not np.allclose(Phi @ eta, x6, rtol=1e-9, atol=1e-15):
            raise ValueError(f"initial state {x6.tolist()} is not spanned by the base's mode shapes")
        return eta

    def eta_ddot(t, eta, eta_d):
        x, xd = Phi @ eta, Phi @ eta_d
        W0 = _wrench_on_base(params, t, home, x, xd, np.zeros(6))
        J = np.column_stack([_wrench_on_base(params, t, home, x, xd, eye[i]) - W0 for i in range(6)])
        return accelerations(base, eta, eta_d, W0, J)

    def rhs(t, y):
        eta, eta_d = y[:n], y[n:]
        return np.concatenate([eta_d, eta_ddot(t, eta, eta_d)])

    y0 = np.concatenate([np.zeros(n) if x0 is None else modal(np.asarray(x0, float)),
                         np.zeros(n) if xd0 is None else modal(np.asarray(xd0, float))])
    times = np.arange(0.0, t_end + 1e-12, 0.01) if sample_times is None else np.asarray(sample_times)
    sol = solve_ivp(rhs, (0.0, float(t_end)), y0, method="DOP853", t_eval=times, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"monolithic integration failed: {sol.message}")
    eta, eta_d = sol.y[:n].T, sol.y[n:].T
    x, xd = eta @ Phi.T, eta_d @ Phi.T
    wrench = np.array([_wrench_on_base(params, t, home, xi, xdi, Phi @ eta_ddot(t, ei, edi))
                       for t, xi, xdi, ei, edi in zip(sol.t, x, xd, eta, eta_d)])
    return MonolithicResult(sol.t, x, xd, wrench, sol.nfev)
