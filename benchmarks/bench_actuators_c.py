"""Benchmark: the native actuators FMU (fmus/actuators_c.fmu) against the Python one, same
machine, same process, one after the other.

    python benchmarks/bench_actuators_c.py [--repeat 5] [--ticks 2900]

1. Stand-alone: each FMU driven through fmpy's raw fmi2DoStep for ``--ticks`` ticks of
   1/2900 s (one tick per step, as in the scenarios; the native one also with 29 ticks per
   step, which removes the per-call overhead), from rest into a step command on every leg.
   Timed: the stepping loop only (not instantiation or initialization).
2. The report's z-sine scenario (scenarios/trajectory_z_sine.toml, 3 s, 8700 actuator
   steps) through the master, with the Python FMU and with the native one swapped in by
   the one line ``fmu = "..."``. Timed: the master's run (initialization and stepping).

Prints medians of ``--repeat`` runs and the speed ratios. Machines are shared and noisy:
compare the medians of one invocation only.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TICK = 1.0 / 2900.0


def standalone(path: Path, ticks: int, step_ticks: int) -> float:
    """Seconds of wall time for ``ticks`` ticks in steps of ``step_ticks``."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    from master.fmi import FmuFile
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(FmuFile(path).unzip_dir),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    slave.instantiate(loggingOn=False)
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.setReal([vr[f"leg.command[{i}]"] for i in range(1, 7)],
                      [3726.0 + d for d in (900, -700, 500, -300, 150, -80)])
        do_step, comp = slave.fmi2DoStep, slave.component
        h = step_ticks * TICK
        t0 = time.perf_counter()
        for k in range(ticks // step_ticks):
            do_step(comp, k * h, h, 1)
        wall = time.perf_counter() - t0
        slave.terminate()
    finally:
        slave.freeInstance()
    return wall


def scenario_wall(path: Path) -> float:
    import master
    from master.execution import Execution
    outcome = Execution(master.load(path)).run()
    if outcome.error is not None:
        raise RuntimeError(f"{path}: {outcome.error}")
    return outcome.stats.wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--ticks", type=int, default=2900)
    args = ap.parse_args()

    from ves_cosim import builders as build
    from ves_cosim.builders import native
    py = build.ensure_built("actuators")
    c = native.build_native_actuators()
    print(f"machine: {platform.platform()}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, Python {platform.python_version()}")
    print(f"python FMU {py}\nnative FMU {c}")

    ticks = args.ticks - args.ticks % 29
    runs = {"python, 1 tick/step": (py, 1), "native, 1 tick/step": (c, 1), "native, 29 ticks/step": (c, 29)}
    med = {}
    for label, (path, step) in runs.items():
        walls = [standalone(path, ticks, step) for _ in range(args.repeat)]
        med[label] = statistics.median(walls)
        print(f"stand-alone {label:24s}: median {med[label]:.4f} s for {ticks} ticks = "
              f"{1e6 * med[label] / ticks:8.2f} us/tick (runs: {', '.join(f'{w:.4f}' for w in walls)})")
    base = med["python, 1 tick/step"]
    print(f"stand-alone speed ratio python/native: {base / med['native, 1 tick/step']:.1f}x at 1 tick/step, "
          f"{base / med['native, 29 ticks/step']:.1f}x at 29 ticks/step")

    scenario = ROOT / "scenarios" / "trajectory_z_sine.toml"
    text = scenario.read_text()
    swapped, n = re.subn(r'(\[instances\.actuators\]\n)component = "actuators"',
                         lambda m: m[1] + f'fmu = "{c.as_posix()}"', text)
    if n != 1:
        print("scenario: cannot swap the actuators line; skipped")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        native_scenario = Path(tmp) / "trajectory_z_sine_native.toml"
        native_scenario.write_text(swapped)
        walls = {"python": [], "native": []}
        for _ in range(args.repeat):   # interleaved, so drifts in machine load hit both
            walls["python"].append(scenario_wall(scenario))
            walls["native"].append(scenario_wall(native_scenario))
    m = {k: statistics.median(v) for k, v in walls.items()}
    for k, v in walls.items():
        print(f"z-sine scenario, {k:6s} actuators: median wall {m[k]:.3f} s, real-time factor {3.0 / m[k]:.2f} "
              f"(runs: {', '.join(f'{w:.3f}' for w in v)})")
    print(f"z-sine scenario speed ratio python/native: {m['python'] / m['native']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
