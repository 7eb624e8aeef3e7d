"""The ``fidelity`` metric: how closely a VES run reproduces its reference, the direct
simulation of the same point, by the report 4.3 comparison's own figures
(:func:`ves_cosim.srms_comparison.figures`).

The metric names the VES run's commanded platform pose (one 6-vector variable, e.g.
``controller.command.pose``: the end effector is the robot's flange computed from it, as the
comparison takes it), ``reference_variables`` the direct run's end-effector pose (default
``srms.ee.pose``), and ``still``: the variables whose holding still marks the end of the
motion (e.g. ``robot.q``), after which the residual vibration is fitted. Both runs are
taken from their start, on the VES run's time grid (the reference interpolated linearly),
peaks over the whole run.

Columns: ``<name>`` (the worst peak ratio VES / direct over the coordinates that count,
translations and rotations), ``<name>.correlation`` (the lowest), ``<name>.frequency_error``
and ``<name>.damping_error`` (the residual's dominant mode, VES / direct - 1) and
``<name>.faithful`` (the goal met: :func:`ves_cosim.srms_comparison.meets_goal`), and the
translations' own peak ratio and correlation (``<name>.translation``,
``<name>.translation_correlation``: the end effector's displacement, which study 1's 2 cm
judges, apart from its rotation).
"""
from __future__ import annotations

import numpy as np

#: the reference's variable unless ``reference_variables`` says otherwise
DEFAULT_REFERENCE = ["srms.ee.pose"]
COLUMNS = ("correlation", "frequency_error", "damping_error", "faithful", "translation", "translation_correlation")
#: a still variable moves when it changes by more than this between records
STILL_TOLERANCE = 1e-12


def columns(name: str) -> list[str]:
    return [name] + [f"{name}.{c}" for c in COLUMNS]


def motion_end(time: np.ndarray, series: list[np.ndarray]) -> float:
    """The first time after which none of ``series`` changes any more."""
    moving = np.zeros(len(time) - 1, bool)
    for y in series:
        moving |= np.abs(np.diff(y)) > STILL_TOLERANCE * max(1.0, float(np.max(np.abs(y))))
    if not np.any(moving):
        return float(time[0])
    return float(time[np.flatnonzero(moving)[-1] + 1])


def compute(name: str, run, reference, pose: list[str], reference_pose: list[str], still: list[str]) -> dict:
    """The columns from the VES run's and the reference's :class:`.metrics.Signals` and the
    expanded names of the pose (6), the reference's pose (6) and the still variables."""
    from ..srms_comparison import figures_against, flange_motion, goal_errors, meets_goal
    if reference is None:
        raise ValueError("the reference run has no results")
    if len(pose) != 6 or len(reference_pose) != 6:
        raise ValueError(f"a fidelity metric compares 6-vector poses, got {len(pose)} against {len(reference_pose)}")
    t = run.time
    if t[-1] > reference.time[-1] + 1e-9:
        raise ValueError(f"the reference ends at {reference.time[-1]:g} s, before the run ({t[-1]:g} s)")
    ves = flange_motion(np.column_stack([run[n] for n in pose]))
    direct = np.column_stack([np.interp(t, reference.time, reference[n]) for n in reference_pose])
    direct = direct - direct[0]
    end = motion_end(t, [run[n] for n in still])
    row = figures_against(t, ves, direct, motion_end_s=end, peak_window_s=float(t[-1]))
    e = goal_errors(row)
    return {name: float(e["peak_ratio"]), f"{name}.correlation": float(e["correlation"]),
            f"{name}.frequency_error": float(e["frequency_error"]), f"{name}.damping_error": float(e["damping_error"]),
            f"{name}.faithful": meets_goal(row), f"{name}.translation": float(row.peak_ratio[0]),
            f"{name}.translation_correlation": float(row.correlation[0])}
