"""The project's benchmarks: every one through this master and through libcosim, one table.

    python benchmarks/run.py [--repeat N] [--only NAME ...] [--no-libcosim] [--profile NAME]
                             [--blas-threads N]

Benchmarks (``--only`` takes these names):

- ``puma_on_msd``: scenarios/puma_on_msd.toml as is (four Python FMUs, 8 s simulated);
- ``puma_on_msd_c``: the same with the hardware-rate loop on the native twins
  (``actuators_c``, ``robot_c``, ``sensor_c``) and the Python controller; libcosim runs it
  with and without the stop condition;
- ``z_sine_python``: scenarios/trajectory_z_sine.toml as is (3 s, Python FMUs);
- ``z_sine_c``: the same with the actuators instance swapped to the native C twin
  (``component = "actuators_c"``);
- ``master_null_pair``: the master's own cost per base tick: two do-nothing native FMUs
  (benchmarks/null_fmu/), ``fast`` at 1/2900 s and ``slow`` at 1/100 s, 6 reals each way,
  all 24 outputs recorded at 1/100 s and one stop condition that never holds;
- ``end_to_end``: ``ves-cosim run`` of the z-sine with ``actuators_c`` and ``--no-plots``
  in a fresh interpreter, timed by part (benchmarks/bench_startup.py).

``puma_on_msd_c``, ``z_sine_c`` and ``master_null_pair`` also run in the Python tick loop
(``Execution(loop="python")``), interleaved, and a note gives both loops' stepping.

Per benchmark: wall time of ``Execution(scenario).run()`` (median of ``--repeat``; includes
instantiation and initialization, not loading the scenario or writing results), real-time
factor, the share of wall time inside each instance's FMI calls (doStep, get, set, as the
master times them) and the master's share (the rest), and libcosim's wall time on the
same FMUs, graph and rates (``master.libcosim.run_libcosim``, in a child process),
measured in the same invocation, repetitions interleaved with ours. See
benchmarks/README.md for how to read the table. ``--profile NAME`` runs one repetition of
a benchmark under cProfile and prints the top functions, in microseconds per base tick.

Machines are shared and noisy: compare medians of one invocation only. numpy's OpenBLAS
starts one thread per CPU unless told otherwise; the Python FMUs' small matrix products
then hand work to threads that spin, which on a loaded 2-CPU machine made the sensor FMU
8-12 times slower (2026-12). The header says what was set; ``--blas-threads 1`` pins it.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import os
import platform
import pstats
import statistics
import subprocess
import sys
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
SCENARIOS = ROOT / "scenarios"


# -- the master: every use of its internals is here (it is being restructured) -------------

@dataclass
class Info:
    """What a benchmark needs to know of a loaded scenario."""
    ticks: int            #: base steps from start to stop
    simulated: float      #: s
    instances: list[str]


@dataclass
class Run:
    """One run through this master."""
    wall: float                       #: s, whole Execution.run (instantiate .. free)
    initialization: float             #: s of it before the first step
    inside: dict[str, float]          #: s inside each instance's FMI calls
    steps: dict[str, int]
    error: Exception | None
    loop: str = ""                    #: which tick loop ran (RunStats.loop)


@dataclass
class LibcosimRun:
    """One run through libcosim."""
    wall: float                       #: s, as run_libcosim reports it (see master_api)
    error: Exception | None
    versions: dict[str, str] = field(default_factory=dict)


def master_api():
    """(load, run, libcosim): the three calls the benchmarks make into the master.

    - ``load(path) -> (scenario, Info)``: validate, build the FMUs and extract them (all
      outside the timing: ``FmuFile.unzip_dir`` extracts once per process, lazily, so the
      first run would otherwise pay it);
    - ``run(scenario, loop="auto") -> Run``: ``Execution(scenario, loop=loop).run()`` and its
      ``RunStats`` (``loop="python"``: the Python tick loop, for the comparison with the
      compiled one);
    - ``libcosim(path) -> LibcosimRun``: ``run_libcosim(path)`` (a child process that
      loads the scenario file). Its ``wall`` is measured in the child from before
      ``CosimExecution.from_osp_config_file`` (which unzips and instantiates the FMUs) to
      the end of the stepping: it includes FMU loading and initialization, not the
      child's start, its scenario load or writing libcosim's configuration.
    """
    import master
    from master.execution import Execution
    from master.libcosim import run_libcosim

    def load(path: Path):
        scenario = master.load(path)
        for inst in scenario.instances.values():
            inst.fmu.unzip_dir   # noqa: B018  (extract now)
        return scenario, Info(ticks=scenario.n_ticks, simulated=float(scenario.stop - scenario.start),
                              instances=list(scenario.instances))

    def run(scenario, loop: str = "auto") -> Run:
        outcome = Execution(scenario, loop=loop).run()
        st = outcome.stats
        return Run(wall=st.wall, initialization=st.initialization, inside=dict(st.inside_fmus),
                   steps=dict(st.steps), error=outcome.error, loop=st.loop)

    def libcosim(path: Path) -> LibcosimRun:
        r = run_libcosim(path)
        return LibcosimRun(wall=r.wall, error=r.error, versions=dict(r.versions))

    return load, run, libcosim


# -- scenario variants: overrides of a scenario's specification, written as files -------------

def write_variant(src: Path, overrides: dict, path: Path) -> Path:
    """``src``'s specification with ``overrides`` (master.spec keys) written to ``path`` (its
    relative references made absolute: it lives elsewhere)."""
    from master.spec import ScenarioSpec
    return ScenarioSpec.from_file(src).with_overrides(overrides, name=path.stem).write(path)


def z_sine_c(tmp: Path) -> Path:
    """scenarios/trajectory_z_sine.toml with the actuators instance on the native twin."""
    return write_variant(SCENARIOS / "trajectory_z_sine.toml", {"instances.actuators.component": "actuators_c"},
                         tmp / "trajectory_z_sine_c.toml")


#: The instances of the hardware-rate loop and their native twins.
NATIVE_LOOP = {"actuators": "actuators_c", "robot": "robot_c", "sensor": "sensor_c"}


def puma_on_msd_c(tmp: Path) -> Path:
    """scenarios/puma_on_msd.toml with the actuators, the robot and the sensor on their twins."""
    return write_variant(SCENARIOS / "puma_on_msd.toml",
                         {f"instances.{name}.component": twin for name, twin in NATIVE_LOOP.items()},
                         tmp / "puma_on_msd_c.toml")


NULL_STOP = 20          #: s simulated by the null pair: 58 000 base ticks, about 1 s of wall time (2026)
NULL_STOP_WHEN = "fast.y[1] > 1e30"


def null_pair_data(fmu: Path, stop: float = NULL_STOP, stop_when: bool = True) -> dict:
    sim = {"description": "two do-nothing native FMUs: the master's own cost per base tick",
           "start": 0, "stop": stop, "base_step": "1/2900", "algorithm": "jacobi"}
    if stop_when:
        sim["stop_when"] = [NULL_STOP_WHEN]   # never holds, but is checked
    return {
        "simulation": sim,
        "instances": {"fast": {"fmu": str(fmu), "step": "1/2900"},
                      "slow": {"fmu": str(fmu), "step": "1/100"}},
        "connections": [{"from": "fast.y[1:6]", "to": "slow.u[1:6]"},
                        {"from": "slow.y[1:6]", "to": "fast.u[1:6]"}],
        "record": {"interval": "1/100", "variables": ["fast.y[1:12]", "slow.y[1:12]"]},
    }


def master_null_pair(tmp: Path) -> Path:
    sys.path.insert(0, str(HERE / "null_fmu"))
    try:
        import build as null_build   # benchmarks/null_fmu/build.py
    finally:
        sys.path.pop(0)
    fmu = null_build.build()
    from master.spec import ScenarioSpec
    return ScenarioSpec(null_pair_data(fmu), tmp / "master_null_pair.toml").write(tmp / "master_null_pair.toml")


#: ``ves-cosim run`` of the z-sine with actuators_c, timed by part (benchmarks/bench_startup.py)
END_TO_END = "end_to_end"

BENCHMARKS = {
    "puma_on_msd": lambda tmp: SCENARIOS / "puma_on_msd.toml",
    "puma_on_msd_c": puma_on_msd_c,
    "z_sine_python": lambda tmp: SCENARIOS / "trajectory_z_sine.toml",
    "z_sine_c": z_sine_c,
    "master_null_pair": master_null_pair,
}


# -- machine -------------------------------------------------------------------------------

def machine() -> list[str]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    from importlib.metadata import PackageNotFoundError, version

    def v(pkg: str) -> str:
        try:
            return version(pkg)
        except PackageNotFoundError:
            return "-"
    try:
        commit = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
                                capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    commit = f"{commit} ({ROOT})" if commit else f"{ROOT} (not a git checkout)"
    threads = ", ".join(f"{k}={os.environ[k]}" for k in BLAS_THREAD_VARS if k in os.environ)
    return [f"machine: {platform.platform()}; CPU {cpu}; {os.cpu_count()} CPUs",
            f"python {platform.python_version()}, numpy {v('numpy')}, fmpy {v('fmpy')}, "
            f"libcosimpy {v('libcosimpy')}; tree {commit}",
            f"BLAS threads: {threads or f'not set (OpenBLAS starts one thread per CPU; see --blas-threads)'}"]


#: Environment variables that fix the thread pools of numpy's BLAS (read when numpy loads).
BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def tree_fingerprint() -> str:
    """Names, sizes and modification times of the sources a run uses: if they change during
    an invocation (someone editing the tree), its numbers mix versions."""
    import hashlib
    h = hashlib.sha256()
    for top in ("master", "components", "ves_cosim", "fmus", "scenarios"):
        base = ROOT / top
        if not base.is_dir():
            continue
        for p in sorted(base.rglob("*")):
            if p.suffix in (".py", ".c", ".h", ".toml") and "__pycache__" not in p.parts:
                st = p.stat()
                h.update(f"{p.relative_to(ROOT)} {st.st_size} {st.st_mtime_ns}\n".encode())
    return h.hexdigest()


# -- measuring -------------------------------------------------------------------------------

@dataclass
class Result:
    name: str
    info: Info
    ours: list[Run] = field(default_factory=list)
    libcosim: list[float] = field(default_factory=list)       #: s, libcosim's walls
    libcosim_failure: str | None = None
    libcosim_versions: dict[str, str] = field(default_factory=dict)
    libcosim_setup: float | None = None         #: s: wall of a libcosim run of one record interval
    libcosim_no_stop: list[float] = field(default_factory=list)   #: null pair without stop_when
    python_loop: list[Run] = field(default_factory=list)   #: the same runs in the Python tick loop
    failure: str | None = None


def med(xs) -> float:
    return statistics.median(xs) if xs else float("nan")


def short_variant(path: Path, tmp: Path, tag: str, **sim_changes) -> Path:
    """``path`` with [simulation] keys replaced (e.g. a shorter stop), written in ``tmp``."""
    return write_variant(path, {f"simulation.{k}": v for k, v in sim_changes.items()},
                         tmp / f"{path.stem}_{tag}.toml")


def measure(name: str, path: Path, tmp: Path, repeat: int, with_libcosim: bool, log) -> Result:
    load, run, libcosim = master_api()
    scenario, info = load(path)
    res = Result(name, info)
    lc_ok = with_libcosim

    def lc_run(p: Path) -> float | None:
        """libcosim's wall for ``p``, or None (and the reason noted) if libcosim fails."""
        nonlocal lc_ok
        try:
            lc = libcosim(p)
            failure = None if lc.error is None else f"{type(lc.error).__name__}: {lc.error}"
        except Exception as exc:   # run_libcosim raises what the child reported
            lc, failure = None, f"{type(exc).__name__}: {exc}"
        if failure is not None:
            res.libcosim_failure = failure
            lc_ok = False
            log(f"  {name}: libcosim failed, no libcosim numbers for this benchmark: {failure}")
            return None
        if not res.libcosim_versions:
            res.libcosim_versions = lc.versions
        return lc.wall

    for i in range(repeat):   # interleaved: drifts in machine load hit both
        r = run(scenario)
        if r.error is not None:
            res.failure = f"ours: {type(r.error).__name__}: {r.error}"
            return res
        res.ours.append(r)
        msg = f"  {name} {i + 1}/{repeat}: ours {r.wall:.3f} s"
        if name in LOOP_COMPARISON and r.loop.startswith("compiled"):
            p = run(scenario, loop="python")
            res.python_loop.append(p)
            msg += f", ours in the Python loop {p.wall:.3f} s"
        if lc_ok:
            w = lc_run(path)
            if w is None:
                res.libcosim.clear()   # no median of a partial set
            else:
                res.libcosim.append(w)
                msg += f", libcosim {w:.3f} s"
        log(msg)
    if lc_ok:
        from fractions import Fraction
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        sim = data["simulation"]
        interval = data.get("record", {}).get("interval", sim.get("base_step"))
        short_stop = str(Fraction(str(sim.get("start", 0))) + Fraction(str(interval)))
        res.libcosim_setup = lc_run(short_variant(path, tmp, "setup", stop=short_stop))
        if res.libcosim_setup is not None:
            log(f"  {name}: libcosim setup (a run of one record interval) {res.libcosim_setup:.3f} s")
    if lc_ok and name in NO_STOP_VARIANTS:
        no_stop = write_variant(path, {"simulation.stop_when": None}, tmp / f"{path.stem}_no_stop_when.toml")
        for _ in range(repeat):
            if (w := lc_run(no_stop)) is not None:
                res.libcosim_no_stop.append(w)
        if res.libcosim_no_stop:
            log(f"  {name}: libcosim without stop_when {med(res.libcosim_no_stop):.3f} s")
    return res


#: Benchmarks whose cost per base tick the note gives, each instance's and the master's,
#: against the budget of a real-time factor (name -> RTF).
PER_TICK = {"puma_on_msd": 1.0, "puma_on_msd_c": 8.0}

#: Benchmarks also run in the Python tick loop, interleaved, for the compiled loop's gain
LOOP_COMPARISON = ("puma_on_msd_c", "z_sine_c", "master_null_pair")

#: Benchmarks libcosim also runs without their stop condition (run_libcosim then steps many
#: base ticks per call instead of one).
NO_STOP_VARIANTS = ("master_null_pair", "puma_on_msd_c")


# -- the table -----------------------------------------------------------------------------

def table(results: list[Result], repeat: int) -> list[str]:
    head = ["benchmark", "sim s", "ticks", "wall s", "RTF", "init s", "master %", "inside FMUs % (per instance)",
            "libcosim s", "lc setup s", "lc/ours", "lc/ours step"]
    rows = []
    notes = []
    for r in results:
        if r.failure:
            rows.append([r.name, f"{r.info.simulated:g}", str(r.info.ticks), "FAILED"] + [""] * (len(head) - 4))
            notes.append(f"{r.name}: {r.failure}")
            continue
        wall = med([x.wall for x in r.ours])
        init = med([x.initialization for x in r.ours])
        share = {n: med([x.inside[n] / x.wall for x in r.ours]) for n in r.info.instances}
        master_share = med([1 - sum(x.inside.values()) / x.wall for x in r.ours])
        per = ", ".join(f"{n} {100 * s:.1f}" for n, s in share.items())
        lc = lc_setup = ratio = ratio_step = ""
        if r.libcosim_failure:
            notes.append(f"{r.name}: libcosim failed: {r.libcosim_failure}")
            if not r.libcosim:
                lc = "failed"
        if r.libcosim:
            lw = med(r.libcosim)
            lc = f"{lw:.3f}"
            ratio = f"{lw / wall:.2f}"
            if r.libcosim_setup is not None:
                lc_setup = f"{r.libcosim_setup:.3f}"
                ratio_step = f"{(lw - r.libcosim_setup) / (wall - init):.2f}"
        rows.append([r.name, f"{r.info.simulated:g}", str(r.info.ticks), f"{wall:.3f}",
                     f"{r.info.simulated / wall:.2f}", f"{init:.3f}", f"{100 * master_share:.1f}", per,
                     lc, lc_setup, ratio, ratio_step])
        if r.python_loop:
            step_c = med([x.wall - x.initialization for x in r.ours])
            step_py = med([x.wall - x.initialization for x in r.python_loop])
            notes.append(f"{r.name}: stepping {step_c:.3f} s in the compiled loop, {step_py:.3f} s in the Python "
                         f"loop (compiled / Python {step_c / step_py:.2f}; RTF {r.info.simulated / wall:.2f} "
                         f"against {r.info.simulated / med([x.wall for x in r.python_loop]):.2f}); loop: {r.ours[0].loop}")
        if r.name in PER_TICK:
            ticks = r.info.ticks
            inst_us = {n: med([x.inside[n] / ticks for x in r.ours]) * 1e6 for n in r.info.instances}
            loop_us = med([(x.wall - x.initialization - sum(x.inside.values())) / ticks for x in r.ours]) * 1e6
            budget = 1e6 * r.info.simulated / (PER_TICK[r.name] * ticks)
            line = (f"{r.name}, per base tick ({ticks} ticks), against the {budget:.1f} us of RTF "
                    f"{PER_TICK[r.name]:g}: " + ", ".join(f"{n} {v:.2f} us" for n, v in inst_us.items())
                    + f" (inside its FMI calls, steps amortised over the ticks); master stepping loop {loop_us:.2f} us; "
                    f"wall {1e6 * wall / ticks:.2f} us (initialization included)")
            if r.libcosim and r.libcosim_setup is not None and r.libcosim_no_stop:
                lc_step = med(r.libcosim) - r.libcosim_setup
                lc_free = med(r.libcosim_no_stop) - r.libcosim_setup
                line += (f"; libcosim stepping {1e6 * lc_step / ticks:.2f} us with the stop condition "
                         f"(lc/ours step {lc_step / (wall - init):.2f}), {1e6 * lc_free / ticks:.2f} us without it "
                         f"(lc/ours step {lc_free / (wall - init):.2f})")
            notes.append(line)
        if r.name == "master_null_pair":
            ticks = r.info.ticks
            master_us = med([(x.wall - sum(x.inside.values())) / ticks for x in r.ours]) * 1e6
            loop_us = med([(x.wall - x.initialization - sum(x.inside.values())) / ticks for x in r.ours]) * 1e6
            inside_us = med([sum(x.inside.values()) / ticks for x in r.ours]) * 1e6
            line = (f"master_null_pair, per base tick ({ticks} ticks; fast steps every tick, slow every 29th): "
                    f"master (wall - inside FMU calls) {master_us:.2f} us (stepping loop only {loop_us:.2f} us), "
                    f"inside FMU calls {inside_us:.2f} us, wall {1e6 * wall / ticks:.2f} us")
            if r.libcosim:
                line += f"; libcosim wall {1e6 * med(r.libcosim) / ticks:.2f} us"
                if r.libcosim_setup is not None:
                    line += (f" (less setup {1e6 * (med(r.libcosim) - r.libcosim_setup) / ticks:.2f}"
                             " us)")
                if r.libcosim_no_stop:
                    free = med(r.libcosim_no_stop)
                    line += (f", libcosim without the stop condition {1e6 * free / ticks:.2f} us"
                             " (run_libcosim then steps 29 ticks per call instead of 1); our wall per base tick "
                             f"/ libcosim's without the stop condition: {wall / free:.2f}")
            notes.append(line)
    widths = [max(len(head[j]), *(len(row[j]) for row in rows)) if rows else len(head[j]) for j in range(len(head))]
    fmt = lambda cells: "  ".join(c.rjust(w) if j not in (0, 7) else c.ljust(w)  # noqa: E731
                                  for j, (c, w) in enumerate(zip(cells, widths)))
    out = [fmt(head), fmt(["-" * w for w in widths])] + [fmt(row) for row in rows]
    out.append("")
    out.append(f"medians of {repeat}; wall: Execution.run (instantiate .. free), init: its part before the first "
               "step; RTF: simulated / wall;")
    out.append("master %: wall outside FMU calls; inside FMUs: doStep/get/set as the master times them; "
               "libcosim s: run_libcosim's wall (FMU loading + initialization + stepping, in a fresh process);")
    out.append("lc setup s: libcosim's wall for one record interval (one run); lc/ours: libcosim s / wall s; "
               "lc/ours step: (libcosim s - lc setup s) / (wall s - init s). > 1: we are faster.")
    return out + [""] + notes


# -- profile ---------------------------------------------------------------------------------

def profile(name: str, path: Path, top: int = 30) -> list[str]:
    load, run, _ = master_api()
    scenario, info = load(path)
    run(scenario)   # warm: imports, first instantiation
    prof = cProfile.Profile()
    prof.enable()
    r = run(scenario)
    prof.disable()
    stats = pstats.Stats(prof)
    ticks = info.ticks
    total = sum(v[2] for v in stats.stats.values())   # tottime of everything
    rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:top]
    out = [f"cProfile of one run of {name} ({ticks} ticks; wall under the profiler {r.wall:.3f} s, "
           f"{1e6 * r.wall / ticks:.1f} us/tick; profiler overhead inflates every number, read the shares)",
           f"{'us/tick':>8}  {'share':>6}  {'calls/tick':>10}  function (own time, callees excluded)"]
    for (file, line, func), (cc, nc, tt, ct, callers) in rows:
        where = f"{Path(file).name}:{line}" if line else file
        out.append(f"{1e6 * tt / ticks:8.2f}  {100 * tt / total:5.1f}%  {nc / ticks:10.2f}  {func}  ({where})")
    by_file: dict[str, float] = {}
    for (file, line, func), (cc, nc, tt, ct, callers) in stats.stats.items():
        key = Path(file).name if line else "built-ins (ctypes calls, isinstance, gcd, ...)"
        by_file[key] = by_file.get(key, 0.0) + tt
    out += ["", "own time by file:"] + [f"{1e6 * tt / ticks:8.2f}  {100 * tt / total:5.1f}%  {f}" for f, tt in
                                        sorted(by_file.items(), key=lambda kv: kv[1], reverse=True)[:12]]
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(15)
    return out + ["", "by cumulative time:", buf.getvalue()]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="repetitions per benchmark (default 5)")
    ap.add_argument("--only", nargs="+", choices=list(BENCHMARKS) + [END_TO_END], metavar="NAME",
                    help=f"run only these ({', '.join(BENCHMARKS)}, {END_TO_END})")
    ap.add_argument("--no-libcosim", action="store_true", help="skip the libcosim runs")
    ap.add_argument("--profile", choices=list(BENCHMARKS), metavar="NAME",
                    help="instead of the table: one run of NAME under cProfile, top costs per base tick")
    ap.add_argument("--blas-threads", type=int, metavar="N",
                    help="set OPENBLAS_NUM_THREADS, OMP_NUM_THREADS and MKL_NUM_THREADS to N for this "
                         "process and libcosim's (default: the environment as it is)")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    if args.blas_threads is not None:
        if "numpy" in sys.modules:
            ap.error("--blas-threads: numpy is already loaded")   # the pools are sized when it loads
        for k in BLAS_THREAD_VARS:
            os.environ[k] = str(args.blas_threads)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    for line in machine():
        print(line, flush=True)
    # libcosim's child runs `python -m master.libcosim`, which imports the master found from
    # its working directory first: make that this tree's, the one this process imports
    os.chdir(ROOT)
    fingerprint = tree_fingerprint()
    with tempfile.TemporaryDirectory(prefix="ves_bench_") as tmp:
        tmp = Path(tmp)
        if args.profile:
            print("\n".join(profile(args.profile, BENCHMARKS[args.profile](tmp))))
            return 0
        results = []
        chosen = args.only or [*BENCHMARKS, END_TO_END]
        for name in chosen:
            if name == END_TO_END:
                continue
            log(f"{name}:")
            results.append(measure(name, BENCHMARKS[name](tmp), tmp, args.repeat, not args.no_libcosim, log))
        end_to_end = None
        if END_TO_END in chosen:
            log(f"{END_TO_END}:")
            sys.path.insert(0, str(HERE))
            import bench_startup
            end_to_end = bench_startup.line(bench_startup.measure(args.repeat, log))
    versions = next((r.libcosim_versions for r in results if r.libcosim_versions), None)
    if versions:
        print("libcosim: " + ", ".join(f"{k} {v}" for k, v in versions.items()))
    print()
    print("\n".join(table(results, args.repeat)))
    if end_to_end is not None:
        print(end_to_end)
    if tree_fingerprint() != fingerprint:
        print("\nWARNING: sources under master/, components/, ves_cosim/, fmus/ or scenarios/ changed during this "
              "invocation; its numbers (and libcosim's child processes) may mix versions. Benchmark a snapshot: "
              "git archive HEAD | tar -x -C DIR (see benchmarks/README.md).")
    return 1 if any(r.failure for r in results) else 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
