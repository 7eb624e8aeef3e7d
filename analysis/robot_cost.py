"""Per-call cost of the robot core (it runs inside an FMU at up to 2900 Hz).

Usage::

    python analysis/robot_cost.py [--calls 5000]

Times :func:`components.manipulator.dynamics.newton_euler`, :func:`~components.manipulator.model.mass_properties`,
:func:`~components.manipulator.dynamics.static_wrench`, :func:`~components.manipulator.trajectory.evaluate`
and a whole :func:`components.robot.core.step` for each built-in robot on a moving,
tilted platform, and prints microseconds per call and the CPU seconds one
simulated second costs at 2900 Hz.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from components.manipulator import dynamics, model, trajectory
from components.robot import core

RATE_HZ = 2900  # DESIGN 2: the base tick of the VES co-simulation


def _time(fn, calls: int) -> float:
    fn()
    t = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t) / calls * 1e6


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5000)
    args = ap.parse_args(argv)
    pose = np.array([0.05, -0.1, 1.05, 0.2, -0.1, 0.3])
    tw = np.array([0.1, 0.2, -0.1, 0.3, -0.2, 0.1])
    twd = np.array([1.0, -0.5, 2.0, 0.5, 0.8, -0.3])
    for name in model.BUILTIN_ROBOTS:
        params = core.make_params(name, [trajectory.quintic(0.0, 0.5, 0.0, 5.0)]
                                  + [trajectory.hold(0.1)] * (model.load_robot(name).n - 1))
        m = params.model
        q, qd, qdd = trajectory.evaluate(params.trajectory, 2.0)
        state = core.RobotState(2.0)
        rows = {
            "newton_euler": lambda: dynamics.newton_euler(m, q, qd, qdd, tw[3:], twd[3:], twd[:3]),
            "mass_properties": lambda: model.mass_properties(m, q),
            "static_wrench": lambda: dynamics.static_wrench(m, q),
            "trajectory.evaluate": lambda: trajectory.evaluate(params.trajectory, 2.0),
            "core.step": lambda: core.step(params, state, core.RobotInputs(2.0, pose, tw, twd), 1 / RATE_HZ),
        }
        print(f"{name} (n = {m.n})")
        for label, fn in rows.items():
            us = _time(fn, args.calls)
            extra = f"   {us * 1e-6 * RATE_HZ:.2f} s CPU per simulated s at {RATE_HZ} Hz" \
                if label == "core.step" else ""
            print(f"  {label:22s} {us:8.1f} us{extra}")


if __name__ == "__main__":
    main()
