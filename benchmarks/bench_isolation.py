"""Cost of hosting an instance out of process (``isolate = true``, master/proxy.py).

    python benchmarks/bench_isolation.py [--repeat 5] [--seconds 2]

Runs the two-probe scenario (probe ``a`` drives probe ``b`` at 1 kHz, both recorded) with
every instance in the master's process and with ``a`` hosted in a process of its own, and
prints the medians of the wall time per step of ``a`` and their difference: the round trip
a hosted instance costs per step (its inputs travel with the step request, its outputs
with the reply). Measured in one run, so the ratio holds on a loaded machine.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import master  # noqa: E402
from master.execution import Execution  # noqa: E402
from probe_pair import probe_pair_toml  # noqa: E402



def wall_per_step(folder: Path, isolate: bool, seconds: float) -> tuple[float, float]:
    path = folder / f"isolate_{isolate}.toml"
    path.write_text(probe_pair_toml(seconds, isolate))
    outcome = Execution(master.load(path)).run()
    assert outcome.error is None, outcome.error
    steps = outcome.stats.steps["a"]
    return (outcome.stats.wall - outcome.stats.initialization) / steps, outcome.stats.initialization


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per run (1000 steps each)")
    args = ap.parse_args(argv)
    runs = {False: [], True: []}
    inits = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            for isolate in (False, True):
                per_step, init = wall_per_step(Path(tmp), isolate, args.seconds)
                runs[isolate].append(per_step)
                if isolate:
                    inits.append(init)
    here, there = statistics.median(runs[False]), statistics.median(runs[True])
    print(f"machine: {platform.machine()} {platform.system()}, {os.cpu_count()} CPUs; medians of {args.repeat}")
    print(f"wall per base tick, both probes in process:  {here * 1e6:8.1f} us")
    print(f"wall per base tick, probe a hosted apart:    {there * 1e6:8.1f} us  (x{there / here:.2f})")
    print(f"cost of hosting one instance out of process: {(there - here) * 1e6:8.1f} us per step")
    print(f"initialization with a hosted instance:       {statistics.median(inits):8.2f} s (its interpreter starts)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
