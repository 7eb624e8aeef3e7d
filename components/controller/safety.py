"""Safety checks of the VES control software (report appendix C, "Safety Checks").

Every control step checks the new command and the measured legs; a tripped check
stops the motion (the controller core latches and holds, see :mod:`.core`).

Codes (:class:`SafetyCode`, the ``safety.code`` output; numbering fixed, add new
codes at the end):

==  ===============  ==========================================================
 0  OK               nothing tripped
 1  VELOCITY         successive commanded leg lengths differ by more than
                     ``leg_speed_limit_m_s * h``
 2  POSITION_ERROR   command active during the step minus the measured leg
                     length exceeds ``position_error_limit_m``
 3  COLLIDE          the axes of two adjacent legs come closer than the leg
                     diameter (geometry file)
 4  MOTION_LIMITS    a commanded pose coordinate leaves home +- 0.305 m /
                     +- 30 deg (geometry file)
 5  ACTUATOR_LIMITS  a commanded leg leaves [leg_min + margin, leg_max - margin]
 6  JOINT_LIMITS     a universal or spherical joint angle exceeds its maximum
                     (geometry file)
 7  FLOW_LIMITS      piston area x measured leg speed (successive measured
                     lengths) exceeds the valve's rated flow
 8  PANIC            the panic button / floor mat input is set
 9  KINEMATICS       the commanded pose or its inverse kinematics is not finite
                     or failed
==  ===============  ==========================================================

Check order (:data:`CHECK_ORDER`; ``SafetyResult.code`` is the first tripped, and
``SafetyResult.tripped`` lists every tripped code in this order): PANIC,
KINEMATICS, MOTION_LIMITS, ACTUATOR_LIMITS, JOINT_LIMITS, COLLIDE, VELOCITY,
POSITION_ERROR, FLOW_LIMITS. Reason: the operator's stop first; then whether the
command could be evaluated at all; then the command's geometry from cause to
consequence (a pose outside the workspace usually also drives legs or joints to
their limits, and the pose is the root cause to report); then how fast the command
changes; last the measured legs, which report a loss of control rather than a bad
command.

A check whose inputs are not available (None: no previous command at
initialisation, no previous measurement at the first step, kinematics failed) is
skipped. Comparisons are written as "trip unless demonstrably within the limit",
so a NaN trips the check it reaches instead of passing it.

The limits not held in the geometry file, and where each comes from, are
:mod:`.limits`' (re-exported here). Each check is one function of the command and the
measurements (:data:`CHECKS`); :func:`check` runs those asked for in :data:`CHECK_ORDER`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from ..arrays import shared_read_only
from ..stewart.kinematics import KinematicsError, safety_quantities_of_floats
from .limits import SafetyLimits, derive_limits, saturation_error_counts, saturation_speeds_m_s
from .records import built

__all__ = [
    "SafetyCode",
    "CHECK_ORDER",
    "CHECKS",
    "SafetyLimits",
    "SafetyInputs",
    "SafetyResult",
    "PoseQuantities",
    "pose_quantities",
    "leg_length_floats",
    "check",
    "derive_limits",
    "saturation_error_counts",
    "saturation_speeds_m_s",
]


class SafetyCode(IntEnum):
    """Safety codes; 0 is OK. The numbering is part of the FMU interface."""

    OK = 0
    VELOCITY = 1
    POSITION_ERROR = 2
    COLLIDE = 3
    MOTION_LIMITS = 4
    ACTUATOR_LIMITS = 5
    JOINT_LIMITS = 6
    FLOW_LIMITS = 7
    PANIC = 8
    KINEMATICS = 9


#: Order in which the checks run; the first tripped is the reported code.
CHECK_ORDER: tuple[SafetyCode, ...] = (
    SafetyCode.PANIC,
    SafetyCode.KINEMATICS,
    SafetyCode.MOTION_LIMITS,
    SafetyCode.ACTUATOR_LIMITS,
    SafetyCode.JOINT_LIMITS,
    SafetyCode.COLLIDE,
    SafetyCode.VELOCITY,
    SafetyCode.POSITION_ERROR,
    SafetyCode.FLOW_LIMITS,
)

@dataclass(frozen=True)
class PoseQuantities:
    """Kinematic quantities of one commanded pose that the checks look at.

    Attributes
    ----------
    pose : ndarray, (6,)
    ok : bool
        Pose and every quantity finite.
    leg_lengths_m : ndarray (6,) or None
        |L_i| (report C.12); None when the kinematics failed.
    universal_rad, spherical_rad : ndarray (6,) or None
        Joint angles (geometry's definition).
    adjacent_distances_m : ndarray (6,) or None
        Distances between adjacent leg axes, legs (1,2), (2,3), ..., (6,1).
    error : str
        Why the kinematics failed ("" when ok).
    """

    pose: np.ndarray
    ok: bool
    leg_lengths_m: np.ndarray | None
    universal_rad: np.ndarray | None
    spherical_rad: np.ndarray | None
    adjacent_distances_m: np.ndarray | None
    error: str = ""
    #: (arrays, lists): the lists of floats :func:`pose_quantities` computed the pose, leg
    #: lengths, joint angles and distances as (in :data:`_QUANTITIES`' order), and the
    #: read-only arrays made of them so far (None: not made yet). The checks compare the
    #: floats (every control step); an array field is made from its list on first access
    #: (``__getattr__``), so a step whose checks pass makes only the arrays it hands on. A
    #: list stands for its field while the field is still that array (not after a
    #: ``replace``); None: every field is an array, which the checks read
    floats: tuple | None = field(default=None, compare=False, repr=False)

    def __getattr__(self, name: str):
        # reached only for a field pose_quantities left to be made (fields have no class
        # defaults but error and floats); anything else is no attribute
        k = _QUANTITY_INDEX.get(name)
        kept = self.__dict__.get("floats")
        if k is None or kept is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        arrays, lists = kept
        a = arrays[k]
        if a is None:
            a = arrays[k] = _frozen(lists[k])
        self.__dict__[name] = a
        return a


#: PoseQuantities' fields of the lists PoseQuantities.floats keeps, in their order
_QUANTITIES = ("pose", "leg_lengths_m", "universal_rad", "spherical_rad", "adjacent_distances_m")
_QUANTITY_INDEX = {name: k for k, name in enumerate(_QUANTITIES)}
_UNMADE = object()
#: the fields pose_quantities leaves to be made on first read
_MADE_ON_READ = frozenset(_QUANTITIES[1:])


def _frozen(values: list) -> np.ndarray:
    a = np.array(values)
    a.setflags(write=False)
    return a


def pose_quantities(geom, pose) -> PoseQuantities:
    """Inverse kinematics, joint angles and leg distances of a commanded pose.

    Never raises for a bad pose: a non-finite pose, a :class:`KinematicsError` or a
    non-finite result gives ``ok = False`` (the KINEMATICS check).

    Parameters
    ----------
    geom : StewartGeometry
    pose : array_like, (6,), m and rad

    Returns
    -------
    PoseQuantities
    """
    # a read-only (6,) float array of its own is kept as it is (the command a mode made), any
    # other pose copied
    pose = shared_read_only(pose) if pose.__class__ is np.ndarray and pose.shape == (6,) else \
        np.array(pose, dtype=float).reshape(6)
    pose_floats = pose.tolist()
    if not all(map(math.isfinite, pose_floats)):
        return PoseQuantities(pose, False, None, None, None, None, f"pose not finite: {pose_floats}")
    try:
        # the inverse kinematics, joint angles and leg distances from one leg computation.
        # No np.errstate around it (a context manager every control step): for a finite
        # pose its numpy part, p + R P_i - B_i with the geometry's finite joints, can neither
        # overflow nor be invalid, and the rest is on Python floats, which numpy's error
        # state does not reach (a zero division raises, caught below)
        lengths, uj, sj, dist = safety_quantities_of_floats(geom, pose_floats)
    except (KinematicsError, FloatingPointError, ArithmeticError) as exc:
        return PoseQuantities(pose, False, None, None, None, None, f"kinematics failed: {exc}")
    if not all(map(math.isfinite, lengths + uj + sj + dist)):
        return PoseQuantities(pose, False, None, None, None, None, "kinematics not finite")
    # the array fields are left to __getattr__: made (read-only, of their own, so the
    # controller hands them on without a copy) when first read
    return built(PoseQuantities, {
        "pose": pose, "ok": True, "error": "",
        "floats": ([pose, None, None, None, None], (pose_floats, lengths, uj, sj, dist))})


@dataclass(frozen=True)
class SafetyInputs:
    """What one step's checks look at (see :mod:`.core` for the timing).

    Attributes
    ----------
    command : PoseQuantities
        The new command, valid from t_{n+1}.
    previous_leg_lengths_m : array_like (6,) or None
        |L_i| of the command active during the step (computed at the previous
        step); None skips VELOCITY.
    active_command_lengths_m : array_like (6,) or None
        Lengths the legs are commanded to during the step (the counts sent,
        converted back, report C.13); None skips POSITION_ERROR.
    measured_lengths_m : array_like (6,) or None
        Legs measured at t_n; None skips POSITION_ERROR and FLOW_LIMITS.
    previous_measured_lengths_m : array_like (6,) or None
        Legs measured at t_{n-1}; None skips FLOW_LIMITS.
    panic : bool
        Panic button or floor mat (report C).

    The lengths are arrays or, as the controller keeps them, tuples of floats (a tuple is
    taken to hold floats: the checks compare its entries as they are).
    """

    command: PoseQuantities
    previous_leg_lengths_m: np.ndarray | tuple | None = None
    active_command_lengths_m: np.ndarray | tuple | None = None
    measured_lengths_m: np.ndarray | tuple | None = None
    previous_measured_lengths_m: np.ndarray | tuple | None = None
    panic: bool = False


@dataclass(frozen=True)
class SafetyResult:
    """Outcome of one step's checks.

    Attributes
    ----------
    code : SafetyCode
        First tripped code in :data:`CHECK_ORDER`, OK if none.
    tripped : tuple of SafetyCode
        Every tripped code, in :data:`CHECK_ORDER`.
    details : tuple of str
        One message per tripped code (same order), naming legs and values.
    """

    code: SafetyCode
    tripped: tuple[SafetyCode, ...] = ()
    details: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.code == SafetyCode.OK


def _beyond(values, limit: float) -> np.ndarray:
    # True where |value| is not demonstrably <= limit (NaN trips).
    return ~(np.abs(np.asarray(values, dtype=float)) <= limit)


def _within(values: list, limit: float) -> bool:
    """Every |value| <= limit (NaN fails), values a list of floats: ``not _beyond(values,
    limit).any()`` on floats.

    The checks run every control step and nearly always pass; they work on lists of floats
    (numpy's cost per call on (6,) arrays is many times the arithmetic) and build the masks
    (numpy) for the message only when this fails.
    """
    # limit >= |v| through map: C loops, no Python frame per value; NaN compares False
    return all(map(float(limit).__ge__, map(abs, values)))


def _differences(a, b) -> list:
    """a - b entry by entry, as floats (the values of numpy's a - b)."""
    return list(map(float.__sub__, _floats(a), _floats(b)))


def _floats(values):
    """values as a sequence of floats: a tuple as it is (the controller keeps its leg lengths as
    tuples of floats, :func:`leg_length_floats`), anything else through a float array."""
    if values.__class__ is tuple:
        return values
    return np.asarray(values, dtype=float).tolist()


#: The outcome of a step that trips nothing (immutable; built once, not per step).
_NOTHING_TRIPPED = SafetyResult(code=SafetyCode.OK)


def _legs(mask) -> str:
    return ", ".join(str(i + 1) for i in np.flatnonzero(mask))


# -- the checks: each (limits, geom, inputs, period_s) -> message, or None when it passes or
# -- its inputs are not there (module doc)

def _panic(limits, geom, inputs, period_s):
    return "panic button / floor mat" if bool(inputs.panic) else None


def _kinematics(limits, geom, inputs, period_s):
    cmd = inputs.command
    return None if cmd.ok else (cmd.error or "kinematics failed")


#: PoseQuantities.floats' order
_POSE, _LENGTHS, _UNIVERSAL, _SPHERICAL, _DISTANCES = range(5)


def leg_length_floats(cmd: PoseQuantities) -> tuple:
    """The leg lengths of a command whose kinematics succeeded, as a tuple of 6 floats (what
    the controller keeps of them; the values of ``cmd.leg_lengths_m``)."""
    return tuple(_command_floats(cmd, _LENGTHS))


def _command_floats(cmd: PoseQuantities, k: int) -> list:
    """The command's quantity number ``k`` (of PoseQuantities.floats) as a list of floats:
    the one it was made from while the field is still that list's (made or not yet made)."""
    kept = cmd.floats
    if kept is not None:
        a = cmd.__dict__.get(_QUANTITIES[k], _UNMADE)
        if a is _UNMADE or a is kept[0][k]:
            return kept[1][k]
    return _floats(getattr(cmd, _QUANTITIES[k]))


def _command_lists(cmd: PoseQuantities) -> tuple:
    """The command's five quantities (PoseQuantities.floats' order) as lists of floats, at
    once: the kept lists themselves while no array field has been made or replaced."""
    kept = cmd.floats
    if kept is not None and cmd.__dict__.keys().isdisjoint(_MADE_ON_READ):
        return kept[1]
    return tuple(_command_floats(cmd, k) for k in range(len(_QUANTITIES)))


def _motion_limits(limits, geom, inputs, period_s):
    cmd = inputs.command
    devf = list(map(float.__sub__, _command_floats(cmd, _POSE), _floats(geom.home_pose)))
    lim_m = geom.workspace_translation_m + limits.motion_tolerance_m
    lim_rad = geom.workspace_rotation_rad + limits.motion_tolerance_rad
    if _within(devf[:3], lim_m) and _within(devf[3:], lim_rad):
        return None
    dev = cmd.pose - geom.home_pose
    bad = ~(np.abs(dev) <= np.array([lim_m] * 3 + [lim_rad] * 3))
    names = np.array(["x", "y", "z", "alpha", "beta", "gamma"])[bad]
    return (f"pose coordinate(s) {', '.join(names)} beyond home +- "
            f"{geom.workspace_translation_m} m / {math.degrees(geom.workspace_rotation_rad):g} deg: "
            f"deviation {dev[bad].tolist()}")


def _actuator_limits(limits, geom, inputs, period_s):
    if not inputs.command.ok:
        return None
    lo, hi = limits.actuator_range_m(geom)
    Lf = _command_floats(inputs.command, _LENGTHS)
    if all(map(float(lo).__le__, Lf)) and all(map(float(hi).__ge__, Lf)):   # as _within
        return None
    L = inputs.command.leg_lengths_m
    bad = ~((L >= lo) & (L <= hi))
    return f"leg(s) {_legs(bad)} commanded to {L[bad].tolist()} m, outside [{lo}, {hi}] m"


def _joint_limits(limits, geom, inputs, period_s):
    cmd = inputs.command
    if not cmd.ok:
        return None
    uj = _command_floats(cmd, _UNIVERSAL)
    sj = _command_floats(cmd, _SPHERICAL)
    if _within(uj, geom.universal_joint_max_rad) and _within(sj, geom.spherical_joint_max_rad):
        return None
    bu = _beyond(cmd.universal_rad, geom.universal_joint_max_rad)
    bs = _beyond(cmd.spherical_rad, geom.spherical_joint_max_rad)
    return (f"universal joint(s) [{_legs(bu)}] beyond "
            f"{math.degrees(geom.universal_joint_max_rad):g} deg, spherical joint(s) "
            f"[{_legs(bs)}] beyond {math.degrees(geom.spherical_joint_max_rad):g} deg")


def _collide(limits, geom, inputs, period_s):
    if not inputs.command.ok:
        return None
    if all(map(float(geom.leg_diameter_m).__le__, _command_floats(inputs.command, _DISTANCES))):   # as _within
        return None
    d = inputs.command.adjacent_distances_m
    bad = ~(d >= geom.leg_diameter_m)
    pairs = ", ".join(f"{i + 1}-{(i + 1) % 6 + 1}" for i in np.flatnonzero(bad))
    return f"adjacent legs {pairs} at {d[bad].tolist()} m, closer than the leg diameter {geom.leg_diameter_m} m"


def _velocity(limits, geom, inputs, period_s):
    if not inputs.command.ok or inputs.previous_leg_lengths_m is None:
        return None
    Lf = _command_floats(inputs.command, _LENGTHS)
    if _within(list(map(float.__sub__, Lf, _floats(inputs.previous_leg_lengths_m))),
               limits.leg_speed_limit_m_s * period_s):
        return None
    L = inputs.command.leg_lengths_m
    step = L - np.asarray(inputs.previous_leg_lengths_m, dtype=float)
    bad = _beyond(step, limits.leg_speed_limit_m_s * period_s)
    return (f"leg(s) {_legs(bad)} commanded at {(step[bad] / period_s).tolist()} m/s, "
            f"limit {limits.leg_speed_limit_m_s} m/s")


def _position_error(limits, geom, inputs, period_s):
    meas = inputs.measured_lengths_m
    if meas is None or inputs.active_command_lengths_m is None:
        return None
    lim = limits.position_error_limit_m
    if _within(_differences(inputs.active_command_lengths_m, meas), lim):
        return None
    err = np.asarray(inputs.active_command_lengths_m, dtype=float) - np.asarray(meas, dtype=float)
    bad = _beyond(err, lim)
    return f"leg(s) {_legs(bad)} position error {err[bad].tolist()} m, limit {lim} m"


def _flow_limits(limits, geom, inputs, period_s):
    meas, previous = inputs.measured_lengths_m, inputs.previous_measured_lengths_m
    if meas is None or previous is None:
        return None
    area = limits.piston_area_m2
    # area * ((meas - previous) / h) per leg, the array expression below on floats
    if _within([area * (dm / period_s) for dm in _differences(meas, previous)], limits.rated_flow_m3_s):
        return None
    speed = (np.asarray(meas, dtype=float) - np.asarray(previous, dtype=float)) / period_s
    flow = limits.piston_area_m2 * speed
    bad = _beyond(flow, limits.rated_flow_m3_s)
    return f"leg(s) {_legs(bad)} flow {flow[bad].tolist()} m^3/s, rated {limits.rated_flow_m3_s} m^3/s"


#: The check of each code (every code but OK).
CHECKS = {
    SafetyCode.PANIC: _panic,
    SafetyCode.KINEMATICS: _kinematics,
    SafetyCode.MOTION_LIMITS: _motion_limits,
    SafetyCode.ACTUATOR_LIMITS: _actuator_limits,
    SafetyCode.JOINT_LIMITS: _joint_limits,
    SafetyCode.COLLIDE: _collide,
    SafetyCode.VELOCITY: _velocity,
    SafetyCode.POSITION_ERROR: _position_error,
    SafetyCode.FLOW_LIMITS: _flow_limits,
}

#: (code, check) in :data:`CHECK_ORDER`: every step runs them all
_ALL_CHECKS = tuple((c, CHECKS[c]) for c in CHECK_ORDER)


def _passes(limits, geom, inputs, period_s) -> bool:
    """True when no check trips: every check's own comparisons on the same floats (so a NaN
    fails here as there), in one function. The checks run every control step and nearly
    always pass, where nine calls with their lists, or chains of map over six legs, cost
    several times the comparisons written out leg by leg; False does not say which tripped
    (:func:`check` then runs the checks one by one)."""
    cmd = inputs.command
    if inputs.panic or not cmd.ok:                          # PANIC, KINEMATICS
        return False
    (x, y, z, a, b, g), (L0, L1, L2, L3, L4, L5), uj, sj, dist = _command_lists(cmd)
    hx, hy, hz, ha, hb, hg = _floats(geom.home_pose)        # MOTION_LIMITS
    lim = float(geom.workspace_translation_m + limits.motion_tolerance_m)
    if not (abs(x - hx) <= lim and abs(y - hy) <= lim and abs(z - hz) <= lim):
        return False
    lim = float(geom.workspace_rotation_rad + limits.motion_tolerance_rad)
    if not (abs(a - ha) <= lim and abs(b - hb) <= lim and abs(g - hg) <= lim):
        return False
    lo, hi = limits.actuator_range_m(geom)                 # ACTUATOR_LIMITS
    if not (lo <= L0 <= hi and lo <= L1 <= hi and lo <= L2 <= hi and lo <= L3 <= hi and lo <= L4 <= hi
            and lo <= L5 <= hi):
        return False
    if not (_all_within(uj, geom.universal_joint_max_rad)                              # JOINT_LIMITS
            and _all_within(sj, geom.spherical_joint_max_rad)):
        return False
    d = geom.leg_diameter_m                                 # COLLIDE
    d0, d1, d2, d3, d4, d5 = dist
    if not (d0 >= d and d1 >= d and d2 >= d and d3 >= d and d4 >= d and d5 >= d):
        return False
    previous = inputs.previous_leg_lengths_m                # VELOCITY
    if previous is not None:
        p0, p1, p2, p3, p4, p5 = _floats(previous)
        if not _all_within((L0 - p0, L1 - p1, L2 - p2, L3 - p3, L4 - p4, L5 - p5),
                           limits.leg_speed_limit_m_s * period_s):
            return False
    meas = inputs.measured_lengths_m
    if meas is None:                                        # POSITION_ERROR and FLOW_LIMITS skipped
        return True
    m0, m1, m2, m3, m4, m5 = _floats(meas)
    active = inputs.active_command_lengths_m                # POSITION_ERROR
    if active is not None:
        c0, c1, c2, c3, c4, c5 = _floats(active)
        if not _all_within((c0 - m0, c1 - m1, c2 - m2, c3 - m3, c4 - m4, c5 - m5),
                           limits.position_error_limit_m):
            return False
    previous = inputs.previous_measured_lengths_m           # FLOW_LIMITS
    if previous is None:
        return True
    p0, p1, p2, p3, p4, p5 = _floats(previous)
    h, area = period_s, limits.piston_area_m2              # area * ((meas - previous) / h), as _flow_limits
    return _all_within((area * ((m0 - p0) / h), area * ((m1 - p1) / h), area * ((m2 - p2) / h),
                        area * ((m3 - p3) / h), area * ((m4 - p4) / h), area * ((m5 - p5) / h)),
                       limits.rated_flow_m3_s)


def _all_within(values, limit) -> bool:
    """:func:`_within` of 6 values, written out."""
    v0, v1, v2, v3, v4, v5 = values
    return (abs(v0) <= limit and abs(v1) <= limit and abs(v2) <= limit and abs(v3) <= limit
            and abs(v4) <= limit and abs(v5) <= limit)


def check(
    limits: SafetyLimits,
    geom,
    inputs: SafetyInputs,
    period_s: float,
    only: tuple[SafetyCode, ...] | None = None,
) -> SafetyResult:
    """Run the safety checks (report appendix C) in :data:`CHECK_ORDER`.

    Parameters
    ----------
    limits : SafetyLimits
    geom : StewartGeometry
        Workspace, end stops, joint limits, leg diameter and transducer scale.
    inputs : SafetyInputs
    period_s : float
        Control period h, s (VELOCITY and FLOW_LIMITS compare per-step changes).
    only : tuple of SafetyCode, optional
        Run only these checks (e.g. the geometric ones at initialisation).

    Returns
    -------
    SafetyResult
    """
    if only is None and _passes(limits, geom, inputs, period_s):
        return _NOTHING_TRIPPED
    run = _ALL_CHECKS if only is None else [(c, CHECKS[c]) for c in CHECK_ORDER if c in frozenset(only)]
    found = [(c, msg) for c, check_of in run if (msg := check_of(limits, geom, inputs, period_s)) is not None]
    if not found:
        return _NOTHING_TRIPPED
    return SafetyResult(code=found[0][0], tripped=tuple(c for c, _ in found), details=tuple(m for _, m in found))
