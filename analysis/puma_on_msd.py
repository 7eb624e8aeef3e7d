"""The PUMA 560 on the VES emulating table 4.1's base, against a monolithic reference.

    python analysis/puma_on_msd.py [--variants]

Runs scenarios/puma_on_msd.toml (co-simulation: actuators, robot, sensor, controller) and
integrates the same robot rigidly on the same base as one ODE (components/robot/
monolithic.py: no sampling, no sensor, no actuators), then prints, per coordinate, the
peak of the reference motion and the largest difference of the co-simulated commanded
pose (the admittance model's state) and of the simulated platform pose from it. With
``--variants`` it also runs the scenario with the sensor noise off, and with the noise and
gravity off (robot and compensation), to separate the causes of the difference.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
COORDS = ["x", "y", "z", "alpha", "beta", "gamma"]


def reference(t_end: float = 8.0, rtol: float = 1e-10, include_plates: bool = True):
    from components.controller.admittance import load_admittance_model
    from components.manipulator import trajectory
    from components.robot import core
    from components.manipulator.model import load_robot
    from components.robot.monolithic import simulate
    from components.stewart.geometry import load_geometry
    model = load_robot("puma560")
    motions = [trajectory.quintic(0.0, np.radians(30.0), 0.0, 5.0)] + [trajectory.hold(0.0)] * 5
    params = core.RobotParams(model=model, trajectory=trajectory.make_trajectory(model, motions),
                              **({} if include_plates else {"top_plate_mass_kg": 0.0, "adapter_plate_mass_kg": 0.0}))
    base = load_admittance_model(ROOT / "components" / "controller" / "table_4_1.toml")
    return simulate(params, base.modes, load_geometry().home_pose, t_end, rtol=rtol)


def compare(results, ref) -> list[tuple[str, float, float, float]]:
    """(coordinate, reference peak, max |commanded - reference|, max |simulated - reference|)."""
    from components.stewart.geometry import load_geometry
    home = load_geometry().home_pose
    n = min(len(results), len(ref.time))
    rows = []
    for i, name in enumerate(COORDS):
        r = ref.x[:n, i]
        cmd = results[f"controller.command.pose[{i + 1}]"][:n] - home[i]
        sim = results[f"actuators.platform.pose[{i + 1}]"][:n] - home[i]
        rows.append((name, float(np.max(np.abs(r))), float(np.max(np.abs(cmd - r))), float(np.max(np.abs(sim - r)))))
    return rows


NOISE_OFF = {"sensor.noise.enabled": False}
GRAVITY_OFF = {"robot.gravity": False, "controller.gravity": False}


def variant(overrides: dict) -> "np.ndarray":
    import master
    from analysis import variant as scenario_variant
    return master.simulate(scenario_variant("puma_on_msd", overrides))


def main() -> int:
    ref = reference()
    cases = [("as the scenario", {})]
    if "--variants" in sys.argv:
        cases += [("sensor noise off", NOISE_OFF), ("noise and gravity off", NOISE_OFF | GRAVITY_OFF)]
    for label, overrides in cases:
        results = variant(overrides)
        print(f"{label}:")
        print(f"  {'coord':6s} {'ref peak':>10s} {'|cmd - ref|':>12s} {'ratio':>7s} {'|sim - ref|':>12s} {'ratio':>7s}")
        for name, peak, dc, ds in compare(results, ref):
            unit, k = ("mm", 1e3) if name in ("x", "y", "z") else ("mdeg", np.degrees(1e3))
            print(f"  {name:6s} {peak * k:7.3f} {unit:4s}{dc * k:8.3f} {unit:4s}{dc / peak:6.1%} "
                  f"{ds * k:8.3f} {unit:4s}{ds / peak:6.1%}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
