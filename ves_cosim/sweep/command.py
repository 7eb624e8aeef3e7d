"""``ves-cosim sweep SWEEP.toml``: read and check the sweep file, skip what is complete, run the
rest, write the summary (README "Sweeps").

Exit codes: 0 every run ended ok, stopped or terminated; 3 a run failed; 2 the sweep file
was refused (nothing ran) or its output folder is another sweep's now; 130 / 143 the sweep
was interrupted by SIGINT / SIGTERM (the summary so far written).
"""
from __future__ import annotations

import argparse
import collections
import contextlib
import fcntl
import os
import sys
from pathlib import Path

SUMMARY = "run a scenario over the points of a sweep file (local processes or Dask); a summary table"
DESCRIPTION = """Run the base scenario of a sweep file over its points (a grid, cases, seeded random
samples), each run in its own folder under OUT/runs/, and write OUT/summary.csv (one row per run:
the parameters, status, message, metrics, wall time, host, folder) and the declared plots. A run
whose folder holds a complete record of the same key (its specification, FMUs, data files and
the package version) is not run again: a rerun resumes an interrupted sweep."""
EPILOG = """exit codes: 0 every run ended ok, stopped or terminated; 3 a run failed; 2 the sweep file
was refused (nothing ran); 130 / 143 interrupted by SIGINT / SIGTERM (the summary so far written)"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("sweep", type=Path, help="the sweep file (TOML)")
    p.add_argument("--out", type=Path, help="output folder (default: the file's sweep.output, else "
                                            "results/sweeps/<sweep name>/)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the CPU count)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster of this scheduler "
                                                              "(e.g. tcp://host:8786)")
    where.add_argument("--dask-local", type=int, metavar="N", help="run on a Dask LocalCluster of N workers")
    p.add_argument("--points", type=_indices, metavar="LIST",
                   help="run only these points, by index as the summary numbers them (e.g. 0,3-5)")
    p.add_argument("--rerun-failed", action="store_true", help="run again the runs that failed (complete otherwise)")
    p.add_argument("--no-plots", action="store_true", help="skip the sweep's plots")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or messages")


def _indices(text: str) -> frozenset[int]:
    out = set()
    try:
        for part in text.split(","):
            a, _, b = part.partition("-")
            out.update(range(int(a), int(b or a) + 1))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of point indices such as 0,3-5: {text!r}") from None
    return frozenset(out)


class _Lock:
    """One sweep at a time per output folder (a ``flock`` on ``.lock`` there)."""

    def __init__(self, folder: Path):
        self.path = folder / ".lock"

    def __enter__(self):
        from master.errors import Problem, ScenarioError
        self.fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self.fd)
            raise ScenarioError(Problem(str(self.path.parent), "", "another sweep is writing into this folder")) \
                from None
        return self

    def __exit__(self, *exc):
        os.close(self.fd)


def plan(sweep, out: Path, fmu_dir, max_ticks: int, rerun_failed: bool = False, only=None):
    """(points with their keys, the tasks to run, the records of complete runs, folders by
    point index). Points that make the same run (one key) share one task."""
    from .task import Keys, Task, complete, metrics_hash, read_record
    keys = Keys(str(fmu_dir) if fmu_dir else None)
    mhash = metrics_hash(sweep.metrics)
    pointed, tasks, done, folders = [], {}, {}, {}
    points = sweep.points()
    unknown = sorted(set(only or ()) - {p.index for p in points})
    if unknown:
        from master.errors import Problem, ScenarioError
        raise ScenarioError(Problem(str(sweep.path), "", f"--points: the sweep has points 0..{len(points) - 1}, "
                                                         f"not {', '.join(map(str, unknown))}"))
    for p in points:
        if only is not None and p.index not in only:
            continue
        spec, ref = sweep.spec_of(p), sweep.reference_of(p)
        key, fmus = keys.key(spec, ref)
        folder = out / "runs" / key
        folders[p.index] = f"runs/{key}"
        pointed.append((p, key))
        if key in tasks or key in done:
            continue
        record = read_record(folder)
        if complete(record, key, mhash, rerun_failed):
            done[key] = record
            continue
        tasks[key] = Task(p.index, key, spec, str(folder.resolve()), sweep.metrics, ref, sweep.run_plots, fmus,
                          str(fmu_dir) if fmu_dir else None, max_ticks)
    return pointed, list(tasks.values()), done, folders


def run(args) -> int:
    # every point's scenario warns alike: the runs' records keep the warnings, reported once below
    with _scenario_warnings_held(not args.verbose):
        return _sweep(args)


@contextlib.contextmanager
def _scenario_warnings_held(held: bool):
    import logging
    log = logging.getLogger("master.scenario")
    level = log.level
    if held:
        log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def _sweep(args) -> int:
    from .local import Signals, SweepError, run_local
    from .spec import read_sweep
    from .summary import bracket_lines, brackets, plot, rows, write_table
    from .task import SUCCESS, write_record
    from master.limits import Limits

    sweep = read_sweep(args.sweep, Limits(max_ticks=args.max_ticks))
    out = Path(args.out) if args.out else sweep.default_output()
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr))
    with _Lock(out):
        (out / "sweep.toml").write_text(args.sweep.read_text(encoding="utf-8"), encoding="utf-8")
        pointed, tasks, records, folders = plan(sweep, out, args.fmu_dir, args.max_ticks, args.rerun_failed,
                                                   args.points)
        workers = args.workers or os.cpu_count() or 1
        where = (f"a Dask LocalCluster of {args.dask_local} workers" if args.dask_local else
                 f"Dask at {args.scheduler}" if args.scheduler else f"{min(workers, max(len(tasks), 1))} local worker "
                 "process(es)")
        say(f"sweep {sweep.name}: {len(pointed)} points, {len(records)} complete, {len(tasks)} to run on {where}; "
            f"output {out}/")
        bar = _bar(len(records) + len(tasks), len(records), args.quiet)

        def on_record(record: dict) -> None:
            write_record(out / "runs" / record["key"], record)
            records[record["key"]] = record
            if bar is not None:
                bar.update(1)

        with Signals() as stop:
            try:
                if tasks and (args.scheduler or args.dask_local):
                    from .dask_backend import run_dask
                    run_dask(tasks, on_record, stop, address=args.scheduler, local_workers=args.dask_local,
                             verbose=args.verbose)
                elif tasks:
                    run_local(tasks, workers, on_record, stop, verbose=args.verbose)
            except SweepError as exc:
                print(f"ves-cosim sweep: {exc}", file=sys.stderr)
                return 1
            finally:
                if bar is not None:
                    bar.close()
            table = rows(sweep, pointed, records, folders)
            write_table(out / "summary.csv", sweep, table)
            found = brackets(sweep, table)
            for line in bracket_lines(found):
                print(line)
            if sweep.plots and not args.no_plots and table and not stop.signum:
                for name in plot(out, sweep, table, found):
                    say(f"plotted {out / name}")
            statuses = collections.Counter(r["status"] for r in table)
            say(f"summary: {out / 'summary.csv'} ({', '.join(f'{n} {s}' for s, n in sorted(statuses.items()))})")
            for r in table:
                if r["status"] not in SUCCESS:
                    say(f"  point {r['index']} {r['status']}: {r['message']}")
            for line in _warning_lines(records.values()):
                say(line)
            if stop.signum:
                from master.interrupts import EXIT_CODES
                say(f"ves-cosim sweep: interrupted; {len(table)} of {len(pointed)} runs in the summary, "
                    "a rerun runs the rest")
                return EXIT_CODES.get(stop.signum, 130)
        return 0 if all(s in SUCCESS for s in statuses) and len(table) == len(pointed) else 3


def _warning_lines(records, shown: int = 3) -> list[str]:
    """The runs' scenario warnings, each distinct one once with the number of runs it came
    from (a sweep's points share their scenario, so a warning repeats in every run)."""
    from .task import RECORD
    warned = [r for r in records if r.get("warnings")]
    if not warned:
        return []
    counts = collections.Counter(w for r in warned for w in r["warnings"])
    out = [f"warnings: {len(warned)} run(s) warned (each run's {RECORD} lists its own):"]
    out += [f"  {n} x {text}" for text, n in counts.most_common(shown)]
    if len(counts) > shown:
        out.append(f"  ... and {len(counts) - shown} other message(s)")
    return out


def _bar(total: int, initial: int, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, unit="run", desc="sweep", file=sys.stderr)
