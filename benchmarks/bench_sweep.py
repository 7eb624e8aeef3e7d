"""Sweep throughput: runs per minute and the per-run overhead beyond stepping, for local worker
processes and a Dask LocalCluster, on the same sweep in one invocation.

    python benchmarks/bench_sweep.py [--runs 24] [--workers 2] [--seconds 2] [--repeat 2]

The sweep is a grid of probe runs (probe ``a`` driving probe ``b`` at 1 kHz, both recorded,
``--seconds`` simulated each: stepping dominates, as in a real sweep). Each backend runs it
into a fresh folder (so nothing is skipped), repetitions interleaved. Per backend:

- runs per minute: runs / the sweep command's wall time, worker start-up included;
- stepping per run: the median of the runs' own wall time as their manifests record it
  (instantiation to the last row: what the run costs wherever it runs);
- overhead per run in the worker: the median of the run's record wall time (the task, from
  receiving it to its record) less its stepping: loading and checking the scenario, writing
  its folder's results and manifest, the metrics;
- overhead per run all told: workers x sweep wall time / runs - stepping per run, which
  adds the sweep's fixed costs spread over the runs (reading and checking the sweep file
  against its scenarios, the keys, starting the workers or the cluster, the summary);
- fixed: sweep wall time - runs x task wall time / workers, those fixed costs alone.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from probe_pair import probe_pair_toml  # noqa: E402


SWEEP = """[sweep]
scenario = "probe.toml"
[[grid]]
key = "a.offset"
linspace = [0.0, 1.0, {runs}]
[[metrics]]
name = "y_peak"
kind = "peak"
variable = "a.y"
"""


def one(folder: Path, backend: list[str], label: str) -> dict:
    from ves_cosim.cli import main
    out = folder / label
    start = time.perf_counter()
    code = main(["sweep", str(folder / "sweep.toml"), "--out", str(out), "-q", *backend])
    wall = time.perf_counter() - start
    assert code == 0, f"{label}: exit {code}"
    runs = [(json.loads((d / "manifest.json").read_text())["wall_time_s"], json.loads((d / "sweep.json").read_text())
             ["wall_s"]) for d in (out / "runs").iterdir()]
    return {"wall": wall, "runs": len(runs), "stepping": statistics.median(s for s, _ in runs),
            "task": statistics.median(t for _, t in runs), "worker": statistics.median(t - s for s, t in runs)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per run (1000 steps each)")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    backends = {"local processes": ["--workers", str(args.workers)],
                "Dask LocalCluster": ["--dask-local", str(args.workers)]}
    results = {name: [] for name in backends}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "probe.toml").write_text(probe_pair_toml(args.seconds))
        (folder / "sweep.toml").write_text(SWEEP.format(runs=args.runs))
        for i in range(args.repeat):
            for name, options in backends.items():
                results[name].append(one(folder, options, f"{name.split()[0]}_{i}"))
    print(f"machine: {platform.machine()} {platform.system()}, {os.cpu_count()} CPUs; {args.runs} probe runs of "
          f"{args.seconds:g} s ({args.seconds * 1000:.0f} steps of two FMUs) on {args.workers} workers; medians of "
          f"{args.repeat}")
    print(f"{'backend':20s} {'runs/min':>9s} {'sweep wall':>11s} {'stepping/run':>13s} {'in worker':>10s} "
          f"{'all told':>9s} {'fixed':>7s}")
    for name, rs in results.items():
        wall, stepping, task, worker = (statistics.median(r[k] for r in rs) for k in ("wall", "stepping", "task",
                                                                                       "worker"))
        overhead = args.workers * wall / args.runs - stepping
        fixed = wall - args.runs * task / args.workers
        print(f"{name:20s} {60 * args.runs / wall:9.1f} {wall:10.2f}s {stepping:12.3f}s {worker:9.3f}s "
              f"{overhead:8.3f}s {fixed:6.2f}s")
    print("(overhead per run beyond stepping: 'in worker' per task, 'all told' with the fixed costs spread)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
