"""End to end: what a user waits for ``ves-cosim run`` of the 3 s z-sine with ``actuators_c``.

    python benchmarks/bench_startup.py [--repeat 5]

Each repetition starts a fresh interpreter that runs the command line as its entry point
does (``ves_cosim.cli.entry``: ``main(["run", SCENARIO, "--no-plots", "-q", "--out", DIR])``
with the native exit hook in place, then the process ended through
``master.process_exit.exit_now``, which runs the exit handlers and skips the interpreter's
finalisation), with timers around its parts (the FMUs are built beforehand, once):

- ``imports``: the interpreter's start and importing the command line (``ves_cosim.cli``,
  the master);
- ``up-to-date``: deciding that the built FMUs are current (``ensure_built``);
- ``validation``: the rest of loading the scenario (``master.load``: reading, validating,
  the application's checks);
- ``stability``: the stability prediction ``run`` makes first;
- ``instantiation``: instantiating and initializing the FMUs (``RunStats.initialization``);
- ``stepping``: the tick loop (``RunStats.wall`` less initialization);
- ``writing``: results, MAT file and manifest (``master.run`` less the execution);
- ``total``: the wall time of the whole process, measured from outside (the rest: the exit
  handlers, ``exit_now``'s flushing and the end of the process).

Prints the median of each over the repetitions; ``benchmarks/run.py`` prints the same line.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
PARTS = ("imports", "up-to-date", "validation", "stability", "instantiation", "stepping", "writing")


def child(scenario: str, out: str, started: float) -> None:
    """One timed run of the command line (in a fresh interpreter), ended as ``ves-cosim`` ends."""
    from master import execution
    from master.process_exit import exit_now, install_native_hook
    from ves_cosim import builders, cli
    times = {"imports": time.monotonic() - started}
    spent = {"up-to-date": 0.0, "load": 0.0, "stability": 0.0, "run": 0.0}
    stats = []

    def timed(key, fn):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[key] += time.perf_counter() - t0
        return wrapper

    builders.ensure_built = timed("up-to-date", builders.ensure_built)
    cli.api.load = timed("load", cli.api.load)
    cli._stability_first = timed("stability", cli._stability_first)
    cli.api.run = timed("run", cli.api.run)
    original = execution.Execution.run

    def run_and_keep(self):
        outcome = original(self)
        stats.append(outcome.stats)
        return outcome
    execution.Execution.run = run_and_keep
    install_native_hook()
    rc = cli.main(["run", scenario, "--no-plots", "-q", "--out", out])
    st = stats[0]
    times.update({"up-to-date": spent["up-to-date"], "validation": spent["load"] - spent["up-to-date"],
                  "stability": spent["stability"], "instantiation": st.initialization,
                  "stepping": st.wall - st.initialization, "writing": spent["run"] - st.wall,
                  "rc": rc, "loop": st.loop})
    print(json.dumps(times))
    exit_now(0)


def measure(repeat: int, log=lambda m: None) -> dict:
    """Median seconds of each part and of the whole process over ``repeat`` runs."""
    sys.path.insert(0, str(HERE))
    import run as bench
    with tempfile.TemporaryDirectory(prefix="ves_startup_") as tmp:
        tmp = Path(tmp)
        scenario = bench.z_sine_c(tmp)
        subprocess.run([sys.executable, "-m", "ves_cosim.cli", "run", str(scenario), "--no-plots", "-q",
                        "--out", str(tmp / "warm")], check=True, cwd=ROOT, capture_output=True)  # builds the FMUs
        rows = []
        for i in range(repeat):
            t0 = time.monotonic()
            done = subprocess.run([sys.executable, str(Path(__file__)), "--child", str(scenario), str(tmp / f"out{i}"),
                                   repr(t0)], capture_output=True, text=True, cwd=ROOT)
            total = time.monotonic() - t0
            if done.returncode != 0:
                raise RuntimeError(f"the timed run failed: {done.stderr[-2000:]}")
            row = json.loads(done.stdout.strip().splitlines()[-1])
            row["total"] = total
            rows.append(row)
            log(f"  end to end {i + 1}/{repeat}: {total:.3f} s")
    out = {k: statistics.median(r[k] for r in rows) for k in (*PARTS, "total")}
    out["loop"] = rows[0]["loop"]
    return out


def line(m: dict) -> str:
    parts = ", ".join(f"{k} {m[k]:.3f}" for k in PARTS)
    return (f"end to end, `ves-cosim run` of the 3 s z-sine with actuators_c --no-plots: {m['total']:.3f} s "
            f"(median; {parts}; the rest is the process's exit); loop: {m['loop']}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--child", nargs=3, metavar=("SCENARIO", "OUT", "STARTED"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.child[0], args.child[1], float(args.child[2]))
        return 0
    print(line(measure(args.repeat, log=lambda m: print(m, file=sys.stderr))))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
