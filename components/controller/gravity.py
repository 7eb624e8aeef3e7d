"""Gravity compensation of the VES control software (report appendix B; appendix C).

The static wrench the payload exerts on the sensor, from the robot's joint angles and
mass data (the robot's own data file, DESIGN 9) plus the sensor top plate and the
robot adapter plate (mounting file), at the current platform orientation:

    F = sum_i m_i g,     M = sum_i r_i x (m_i g)                      (report B.4)

over the plates and the robot links, r_i the centre of mass of body i from the {P}
origin. The sum is evaluated in {P} with the gravity vector rotated into {P}
(g_P = R^T g_I, report appendix C "the gravity vector is rotated from the inertial
frame to the base frame"; the robot base frame is parallel to {P}) and the result is
rotated to {I}: the same frame as :mod:`.force` (**about the {P} origin, components
in {I}**), so the dynamic wrench is measured - static.

The report's B.7 writes the same moments out term by term with the homogeneous link
transforms (its R(., 3) is the direction of gravity in the base frame, T the link
transforms, x_i, y_i, z_i the centre of mass in link frame i). This module takes the
robot's mass and centre of mass from the robot model itself
(:func:`~..manipulator.model.mass_properties`, the same numbers the robot FMU outputs) and
each body's weight from :func:`~..manipulator.dynamics.gravity_wrench` (B.4), the formula the
robot's own static wrench uses; it uses no Newton-Euler, so the compensation is
independent of the robot FMU's dynamics. Report B.5 (the rotation) carries the sign typo
of eq (2.19) in element (2,2); :func:`~..frames.rotation_xyz` is used.

Gravity off (an orbit scenario): g = 0 makes the static wrench zero, i.e. switches
compensation off, and the same scenario value must switch the robot's gravity off
(DESIGN 9: one source).
"""

from __future__ import annotations

import math

from dataclasses import dataclass, field

import numpy as np

from .. import frames
from ..arrays import read_only
from ..environment import GRAVITY_M_S2
from ..manipulator.dynamics import gravity_wrench
from ..manipulator.model import mass_properties_floats
from ..stewart.mounting import load_mounting

__all__ = ["STANDARD_GRAVITY_M_S2", "DEFAULT_MOUNTING", "GravityParams", "static_wrench", "static_wrench_tuple",
           "static_wrench_floats"]

#: Standard gravity (CGPM 1901), m/s^2. Assumption: the report prints no value.
STANDARD_GRAVITY_M_S2 = GRAVITY_M_S2  # components/environment.py: one source with the robot

#: The built-in mounting file, read once at import: an FMU's extracted resources may
#: be gone when a later instance of the same module builds its parameters.
DEFAULT_MOUNTING = load_mounting()


@dataclass(frozen=True)
class GravityParams:
    """Parameters of the gravity compensation (SI units).

    Attributes
    ----------
    robot : RobotModel or None
        From :func:`~..manipulator.model.load_robot` (the robot's data file: link
        transforms, link masses and centres of mass, a payload merged into the last
        link); None: no robot on the sensor (plates only).
    mounting : Mounting
        Plates (mass, centre in {P}) and the robot flange origin in {P}.
    gravity_I : ndarray, (3,)
        Gravity vector in {I}, m/s^2; zeros switch compensation off.
    include_plates : bool
        Add the sensor top plate and the adapter plate (report C: "the computed
        static effects due to the robot are added to the masses of the plates").
    """

    # the robot's own data file (DESIGN 9); None = no robot mounted
    robot: object | None = None
    # components/stewart/mounting.toml: the one source of plate and flange numbers
    mounting: object = DEFAULT_MOUNTING
    # assumption: standard gravity along -z of {I} ({I} is z up, DESIGN 6)
    gravity_I: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2]))
    # report appendix C Gravity Compensation: the plates are compensated too
    include_plates: bool = True
    #: what static_wrench_floats reads every control step, as floats (derived, not given):
    #: gravity_I, the plates' (mass, centre in {P}) when included, the flange origin in {P}
    _gravity_floats: list = field(default=None, init=False, repr=False, compare=False)
    _plate_floats: tuple = field(default=(), init=False, repr=False, compare=False)
    _flange_floats: list = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        g = np.array(self.gravity_I, dtype=float).reshape(-1)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"gravity_I must be 3 finite numbers, m/s^2, got {g.tolist()}")
        object.__setattr__(self, "gravity_I", read_only(g))
        object.__setattr__(self, "_gravity_floats", g.tolist())
        if self.include_plates:
            object.__setattr__(self, "_plate_floats", tuple(
                (body.mass_kg, body.centre_P.tolist())
                for body in (self.mounting.top_plate, self.mounting.adapter_plate)))
        object.__setattr__(self, "_flange_floats", self.mounting.flange_origin_P.tolist())
        if self.robot is not None and not all(hasattr(self.robot, a) for a in ("n", "bodies", "joints")):
            raise TypeError("GravityParams.robot must be a RobotModel (robot.model.load_robot) or None")

    @property
    def enabled(self) -> bool:
        """False when gravity is off (the static wrench is then zero)."""
        return any(self.gravity_I.tolist())   # on floats: asked every control step

    @property
    def n_joints(self) -> int:
        """Joint angles the robot expects (0 without a robot)."""
        return 0 if self.robot is None else int(self.robot.n)


def static_wrench(params: GravityParams, q, pose) -> np.ndarray:
    """Static wrench of plates and robot on the sensor (report B.4), about the {P}
    origin, in {I}.

    Parameters
    ----------
    params : GravityParams
    q : array_like (n,) or None
        Robot joint angles, rad (ignored without a robot).
    pose : array_like, (6,)
        Platform pose; the angles give the orientation, m and rad.

    Returns
    -------
    W : ndarray, (6,)
        N then N m; zeros when gravity is off.
    """
    return np.array(static_wrench_tuple(params, q, frames.rotation_xyz_rows(np.asarray(pose, dtype=float)[3:6])))


def static_wrench_tuple(params: GravityParams, q, R) -> tuple:
    """:func:`static_wrench` on plain floats, given the pose's rotation as 3 rows of 3 floats
    (:func:`..frames.rotation_xyz_rows`; the controller rotates the measured wrench with the
    same rows, computed once per step). Returns a tuple of 6 floats."""
    return static_wrench_floats(params, q, R)[0]


def static_wrench_floats(params: GravityParams, q, R, cache=None) -> tuple[tuple, object]:
    """:func:`static_wrench_tuple` reusing an earlier call's work: the robot's mass
    properties come from :func:`~..robot.model.mass_properties_floats` with ``cache`` (the
    cache that call returned for the previous joint angles, or None), which recomputes only
    the composite bodies beyond the last joint that moved, with the same operations, so the
    wrench does not depend on the cache. Returns (the tuple of 6 floats, the new cache)."""
    gx, gy, gz = params._gravity_floats
    if not (gx or gy or gz):                # params.enabled
        return (0.0,) * 6, cache
    # on plain floats (every control step; numpy's cost per call on 3- and 6-vectors
    # is many times the arithmetic): g_P = R^T g, W = 0 + plates + robot, R W
    r0, r1, r2 = R
    g_P = [r0[0] * gx + r1[0] * gy + r2[0] * gz, r0[1] * gx + r1[1] * gy + r2[1] * gz,
           r0[2] * gx + r1[2] * gy + r2[2] * gz]
    W = (0.0,) * 6                          # about the {P} origin, {P} axes
    for mass, centre in params._plate_floats:    # the plates, when included
        W = _add6(W, gravity_wrench(mass, centre, g_P))
    if params.robot is not None:
        n = params.n_joints
        if q.__class__ is np.ndarray and q.shape == (n,):
            qs = q.tolist()
        else:
            qa = None if q is None else np.asarray(q, dtype=float).reshape(-1)
            qs = None if qa is None or qa.shape != (n,) else qa.tolist()
        if qs is None or not all(map(math.isfinite, qs)):
            shown = qs if qs is not None else (None if q is None else np.asarray(q, dtype=float).reshape(-1).tolist())
            raise ValueError(f"gravity compensation needs the robot's {n} joint angles, got {shown}")
        mass, com, _, cache = mass_properties_floats(params.robot, qs, cache)
        # the flange frame is parallel to {P} at mounting.flange_origin_P
        fx, fy, fz = params._flange_floats
        W = _add6(W, gravity_wrench(mass, [com[0] + fx, com[1] + fy, com[2] + fz], g_P))
    return frames.rotate_wrench_tuple(R, W), cache


def _add6(a, b) -> tuple:
    """a + b entry by entry, written out (a map over six entries costs twice as much)."""
    a0, a1, a2, a3, a4, a5 = a
    b0, b1, b2, b3, b4, b5 = b
    return (a0 + b0, a1 + b1, a2 + b2, a3 + b3, a4 + b4, a5 + b5)
