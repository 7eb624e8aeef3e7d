"""Small-signal Jacobians of the VES cores at an operating point, from the cores' own functions.

The static maps of the loop (kinematics, the robot's wrench on the sensor, the
controller's wrench processing and compensations) are linearised by differencing the very
functions the cores call, so the linear model cannot drift from them:

* :func:`stewart_jacobians`: leg lengths against the pose (inverse kinematics, report
  C.11-C.12) and the inverse Jacobian of the twist (report eq 2.29 with omega in {I});
* :func:`robot_wrench_jacobians`: the wrench the robot and the plates exert on the sensor
  (in {S}) against the platform's pose, twist and twist derivative
  (:func:`..robot.core.outputs_at`: Newton-Euler on the moving base, the plates, gravity
  at the *actual* orientation);
* :func:`controller_wrench_jacobians`: the dynamic wrench the controller feeds its
  admittance against the sensor-frame wrench it measures and the commanded pose it
  rotates with (report C.1 and appendix B: the static wrench is rotated with the
  *commanded* orientation, so the difference of the two orientations leaks the weight
  into the dynamic wrench);
* :func:`compensation_jacobian`: the plates' and the robot's inertial wrench the
  controller adds back under the estimated felt acceleration
  (:mod:`..controller.emulation`);
* :func:`pose_rates_to_twist`, :func:`pose_accel_to_twist_dot`: E(pose) of the command's
  twist and twist derivative.

Central differences: the maps are polynomial or trigonometric of the deviation with
derivatives of the order of the wrenches (10^3-10^4 N per rad), so a step of 1e-6 leaves
truncation (h^2 f''') and rounding (eps f / h) errors below 1e-8 relative; the parts
that are linear (inertial terms in the twist derivative) are differenced with a unit step.
"""
from __future__ import annotations

import numpy as np

from .. import frames
from ..controller import force as fm
from ..controller.emulation import plates_compensation, plates_rigid_body, robot_compensation, robot_rigid_body
from ..controller.gravity import static_wrench
from ..robot.core import outputs_at
from ..stewart.kinematics import inverse_jacobian, inverse_kinematics

__all__ = ["jacobian", "stewart_jacobians", "robot_wrench_jacobians", "controller_wrench_jacobians",
           "compensation_jacobian", "pose_rates_to_twist", "pose_accel_to_twist_dot"]

ANGLE_STEP = 1e-6     # rad, m: see the module doc


def jacobian(f, x0, step: float = ANGLE_STEP) -> np.ndarray:
    """Central-difference Jacobian of f: R^n -> R^m at x0, (m, n)."""
    x0 = np.asarray(x0, dtype=float)
    cols = []
    for i in range(x0.size):
        dx = np.zeros_like(x0)
        dx[i] = step
        cols.append((np.asarray(f(x0 + dx), float) - np.asarray(f(x0 - dx), float)) / (2.0 * step))
    return np.column_stack(cols)


def stewart_jacobians(geometry, pose) -> tuple[np.ndarray, np.ndarray]:
    """(J_pose, J_twist), both (6, 6): dL/dpose of inverse kinematics (pose coordinates x,
    y, z, alpha, beta, gamma) and the inverse Jacobian Ldot = J_twist (v, omega)."""
    J_pose = jacobian(lambda p: inverse_kinematics(geometry, p), pose)
    return J_pose, np.asarray(inverse_jacobian(geometry, pose), dtype=float)


def robot_wrench_jacobians(robot_params, t: float, pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(G_pose, G_twist, G_twist_dot), each (6, 6): the robot core's ``wrench_sensor`` (on the
    sensor, about the {S} origin, in {S}) against the platform pose, twist and twist
    derivative at (pose, 0, 0), with the robot's joints where its trajectory has them at t."""
    pose = np.asarray(pose, dtype=float)
    zero = np.zeros(6)

    def wrench(p, tw, twd):
        return outputs_at(robot_params, t, p, tw, twd).wrench_sensor

    G_pose = jacobian(lambda p: wrench(p, zero, zero), pose)
    G_twist = jacobian(lambda tw: wrench(pose, tw, zero), zero, 1e-3)   # quadratic: exact
    G_twist_dot = jacobian(lambda twd: wrench(pose, zero, twd), zero, 1.0)  # linear: exact
    return G_pose, G_twist, G_twist_dot


def controller_wrench_jacobians(force_params, gravity_params, q, pose, wrench_S) -> tuple[np.ndarray, np.ndarray]:
    """(T, L_g), both (6, 6): the controller's dynamic wrench (measured - static, about the
    {P} origin in {I}; :mod:`..controller.force`, :mod:`..controller.gravity`) against the
    wrench measured in {S} (T) and against the commanded pose it rotates with (L_g), at the
    sensor-frame wrench ``wrench_S`` the sensor reads at the operating point.

    The measured wrench is rotated to {I} with the commanded orientation (the software has
    no forward kinematics), so a measured weight W_P0 gives R_cmd W_P0 - static(R_cmd): L_g
    is its derivative, nonzero whenever there is weight (the gravity-compensation leak)."""
    pose = np.asarray(pose, dtype=float)
    W0 = np.asarray(wrench_S, dtype=float)

    def dynamic(W_S, p):
        return fm.wrench_P_to_I(fm.wrench_S_to_P(force_params, W_S), p) - static_wrench(gravity_params, q, p)

    T = jacobian(lambda W: dynamic(W, pose), W0, 1.0)                 # linear in W_S: exact
    L_g = jacobian(lambda p: dynamic(W0, p), pose)
    return T, L_g


def compensation_jacobian(controller_params, q, pose) -> np.ndarray:
    """d(wrench added back)/d(estimated felt acceleration), (6, 6): the plates'
    (``compensate_plates``) and the robot's (``compensate_robot``) inertia under the commanded
    pose's orientation (:mod:`..controller.emulation`); zeros without compensation. Their
    velocity products are quadratic and vanish at rest."""
    p = controller_params
    K = np.zeros((6, 6))
    pose = np.asarray(pose, dtype=float)
    zero = np.zeros(6)
    if p.compensate_plates:
        plates = plates_rigid_body(p.gravity.mounting)
        K = K + jacobian(lambda a: plates_compensation(plates, pose, zero, a), zero, 1.0)
    if p.compensate_robot:
        body = robot_rigid_body(p.gravity.robot, q, p.gravity.mounting.flange_origin_P)
        K = K + jacobian(lambda a: robot_compensation(body, pose, a), zero, 1.0)
    return K


def pose_rates_to_twist(pose) -> np.ndarray:
    """(6, 6): the twist of pose rates (:func:`..frames.twist_from_pose_rates`, linear in them)."""
    pose = np.asarray(pose, dtype=float)
    return jacobian(lambda r: frames.twist_from_pose_rates(pose, r), np.zeros(6), 1.0)


def pose_accel_to_twist_dot(pose) -> np.ndarray:
    """E(pose) (6, 6): the twist derivative of pose accelerations at rest
    (:func:`..frames.twist_dot_from_pose_accels`, linear in them)."""
    pose = np.asarray(pose, dtype=float)
    return jacobian(lambda a: frames.twist_dot_from_pose_accels(pose, np.zeros(6), a), np.zeros(6), 1.0)
