"""The stability prediction of the VES scenarios against their runs' residual vibration.

    python analysis/stability_table.py [--skip-runs] [--notes]

For ``puma_on_msd`` and the eight SRMS VES scenarios, as committed and with the
controller's ``compensate.robot`` on (the SRMS cases; table 4.1 is physical data, which the
option refuses): the verdict of ``ves-cosim stability`` (ves_cosim/stability.py: the
least stable mode's growth rate and frequency with the switching valve, each gain held
alone beside it, the margin) and
the growth rate of the run's residual vibration after the robot's motion ends at 5 s,
-zeta 2 pi f from the frequency and the damping ratio of the flange's largest coordinate
(ves_cosim/srms_comparison.py's ``dominant``: the spectrum's peak and the Hilbert
envelope's slope). The committed cases are read from their goldens; the compensated ones
are run (``--skip-runs`` leaves them out); ``puma_on_msd`` is run 20 s long, since its 8 s
leave 3 s of residual, under one period of the base's slowest mode.

``--notes`` runs the checks the README's notes on the table cite: deploy_puma560 with the
sensor's noise off (and quantization off too), and the unberth DOSS loop as committed, held
at its start pose and released along its first mode (5 mm), whose envelope decay per 3 s
window is printed.
"""
from __future__ import annotations

import argparse
import math
import sys
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MOTION_END_S = 5.0


def _observed(time, poses) -> tuple[float, float]:
    """(growth rate 1/s, frequency Hz) of the residual vibration of the flange's largest coordinate."""
    from ves_cosim.srms_comparison import dominant, flange_motion
    motion = flange_motion(poses)
    j = int(np.argmax(np.abs(motion[:, :3] - motion[0, :3]).max(axis=0)))
    f, zeta = dominant(time, motion[:, j], MOTION_END_S)
    return -zeta * 2 * math.pi * f, f


def _poses(columns) -> np.ndarray:
    return np.column_stack([columns[f"controller.command.pose[{i}]"] for i in range(1, 7)])


def _golden(path: Path):
    from master.compare import read_results
    from ves_cosim.regression import golden_path
    results = read_results(golden_path(path))
    return np.asarray(results.time), _poses(results.columns)


def _run(scenario):
    import master
    r = master.simulate(scenario)
    return np.asarray(r["time"]), _poses({n: r[n] for n in r.dtype.names})


def _scenario(path: Path, overrides=(), stop: float | None = None):
    from master.resolver import default_resolver
    from master.scenario import scenario_from_data
    text = path.read_text(encoding="utf-8")
    data = tomllib.loads(text)
    for instance, parameter, value in overrides:
        data["instances"][instance].setdefault("parameters", {})[parameter] = value
    if stop is not None:
        data["simulation"]["stop"] = stop
    note = "".join(f"\n# {i}.{p} = {v!r}" for i, p, v in overrides) + (f"\n# stop = {stop}" if stop else "")
    return scenario_from_data(data, path, text + note, default_resolver())


def rows(skip_runs: bool = False) -> list[dict]:
    from ves_cosim.srms_comparison import cases
    from ves_cosim.stability import predict
    out = []
    names = ["puma_on_msd"] + [f"srms_{c}_ves" for c in cases()]
    for name in names:
        path = ROOT / "scenarios" / f"{name}.toml"
        for robot in (False, True):
            if robot and name == "puma_on_msd":
                continue
            overrides = [("controller", "compensate.robot", True)] if robot else []
            long = 20.0 if name == "puma_on_msd" else None
            scenario = _scenario(path, overrides, long)
            p = predict(scenario)
            row = {"case": name, "robot": robot, "prediction": p, "observed": None}
            if robot and skip_runs:
                out.append(row)
                continue
            t, poses = _run(scenario) if (robot or long) else _golden(path)
            row["observed"] = _observed(t, poses)
            out.append(row)
            print(f"{name} compensate.robot={robot}: {p.status}, observed {row['observed']}", file=sys.stderr)
    return out


def table(rows_: list[dict]) -> str:
    lines = ["| case | compensate.robot | verdict | least stable mode (switching valve) | valve gains held: extend, "
             "retract | margin: payload scale, critical mass ratio (now) | observed residual growth | agree |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows_:
        p = r["prediction"]
        w = p.verdict
        held = {d.direction: d for d in p.directions if d is not w}
        obs = r["observed"]
        agree = "" if obs is None else ("yes" if (obs[0] > 0) == (p.status == "unstable") else "no")
        scale = "> 10^4" if math.isinf(p.critical_scale) else f"{p.critical_scale:.3g}"
        ratio = (f"{p.critical_mass_ratio:.3g} ({p.mass_ratio:.3g})" if p.critical_mass_ratio is not None
                 else "none fed back" if not p.fed_back else f"- ({p.mass_ratio:.3g})")
        lines.append(
            f"| {r['case'].removeprefix('srms_').removesuffix('_ves')} | {'on' if r['robot'] else 'off'} | "
            f"{p.status} | {w.growth_per_s:+.3f} 1/s at {w.frequency_hz:.3g} Hz | "
            + ", ".join(f"{held[d].growth_per_s:+.3f}" for d in ("extend", "retract")) + f" 1/s | {scale}, {ratio} | "
            + ("not run |" if obs is None else f"{obs[0]:+.3f} 1/s at {obs[1]:.2g} Hz |") + f" {agree} |")
    return "\n".join(lines)


def notes() -> None:
    from components.stability.envelope import envelope
    from ves_cosim.stability import loop_parameters
    import master
    deploy = ROOT / "scenarios" / "srms_deploy_puma560_ves.toml"
    for label, sensor, legs in (("sensor noise off", {"noise.enabled": False}, {}),
                                ("noise and quantization off", {"noise.enabled": False, "quantize": False},
                                 {"quantize.transducer": False, "quantize.da": False, "quantize.command": False})):
        overrides = [("sensor", k, v) for k, v in sensor.items()] + [("actuators", k, v) for k, v in legs.items()]
        if legs:
            overrides.append(("controller", "round_commands", False))
        g, f = _observed(*_run(_scenario(deploy, overrides)))
        print(f"deploy_puma560, {label}: residual growth {g:+.3f} 1/s at {f:.2g} Hz")
    unberth = ROOT / "scenarios" / "srms_unberth_doss_ves.toml"
    params, _ = loop_parameters(master.load(unberth))
    phi = params.controller.admittance.Phi[:, 0]
    x0 = phi * (0.005 / np.max(np.abs(phi[:3])))
    scenario = _scenario(unberth, [("controller", f"initial.offset[{i + 1}]", float(v)) for i, v in enumerate(x0)]
                         + [("robot", "joint.motion", "hold")], 15.0)
    t, poses = _run(scenario)
    mids, env = envelope(t, poses[:, 2], 3.0)
    rates = np.diff(np.log(env)) / 3.0
    print("unberth_doss released along its first mode: z envelope per 3 s "
          + ", ".join(f"{e * 1e3:.2f}" for e in env) + " mm; decay rates "
          + ", ".join(f"{r:+.2f}" for r in rates) + " 1/s")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--skip-runs", action="store_true", help="leave out the compensated runs")
    parser.add_argument("--notes", action="store_true", help="run the checks of the README's notes instead")
    args = parser.parse_args()
    if args.notes:
        notes()
        return 0
    print(table(rows(args.skip_runs)))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
