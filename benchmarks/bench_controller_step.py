"""Benchmark: the controller core's step (components/controller/core.py) in Python, per step.

    python benchmarks/bench_controller_step.py [--repeat 5] [--steps 300] [--profile MODE]

Runs, for trajectory mode (a 0.2 m, 0.5 Hz z-sine) and admittance mode (the default model
released from 0.05 m in x, sensor unloaded), ``--steps`` steps of the core with the leg
counts fed back as measured, ``--repeat`` times, modes interleaved, and prints the median
microseconds per step of each mode (and every repetition). The core runs at 100 Hz, so
10 000 us per step is the whole control period. ``--profile MODE`` prints a cProfile of
one run of that mode instead. Machines are shared and noisy: compare medians of one
invocation; across commits, run the old tree's copy of this script in the same session
(``git archive`` a snapshot, benchmarks/README.md).
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this tree, not the virtualenv's editable install

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small products; see benchmarks/README.md

import numpy as np  # noqa: E402

MODES = ("trajectory", "admittance")


def _setup(mode: str):
    from components.controller import core, setup
    from components.stewart.geometry import load_geometry

    geom = load_geometry()
    if mode == "trajectory":
        kw = dict(sine_amplitude=[0, 0, 0.2, 0, 0, 0], sine_frequency_hz=[0, 0, 0.5, 0, 0, 0])
    else:
        kw = dict(initial_offset=np.array([0.05, 0, 0, 0, 0, 0]))
    params = setup.controller_params(geometry=geom, period_s=0.01, mode=mode, **kw)
    adc = np.zeros(6)
    state, _ = core.initial_state(params, core.ControllerInputs(leg_counts=setup.home_leg_counts(geom),
                                                                adc_counts=adc))
    return core, params, state, adc


def _runner(mode: str):
    """A function running n steps of ``mode`` from t = 0 (set up, imports done)."""
    core, params, state0, adc = _setup(mode)

    def run(n):
        s = state0
        for _ in range(n):
            s, _ = core.step(params, s, core.ControllerInputs(leg_counts=s.leg_command, adc_counts=adc), 0.01)
        if s.tripped:
            raise RuntimeError(f"{mode}: controller tripped ({s.details})")

    return run


def _run(mode: str, steps: int) -> float:
    """Seconds per step of ``steps`` steps from t = 0 (after 10 untimed ones)."""
    run = _runner(mode)
    run(10)
    t0 = time.perf_counter()
    run(steps)
    return (time.perf_counter() - t0) / steps


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--profile", choices=MODES)
    args = parser.parse_args()

    import components
    print(f"tree: {Path(components.__file__).resolve().parents[1]}")
    print(f"machine: {platform.platform()}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, Python {platform.python_version()}, numpy {np.__version__}, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    if args.profile:
        import cProfile
        import pstats
        run = _runner(args.profile)
        run(10)
        prof = cProfile.Profile()
        prof.runcall(run, args.steps)
        pstats.Stats(prof).sort_stats("cumtime").print_stats(45)
        return 0
    times: dict[str, list[float]] = {m: [] for m in MODES}
    for _ in range(args.repeat):
        for m in MODES:
            times[m].append(_run(m, args.steps) * 1e6)
    for m in MODES:
        runs = ", ".join(f"{t:.0f}" for t in times[m])
        print(f"{m:>10}: median {statistics.median(times[m]):6.0f} us per step "
              f"({args.steps} steps x {args.repeat}: {runs})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
