"""``ves-cosim``: build FMUs, validate and run scenarios.

The application's front end: it passes the built-in components (:mod:`.components`) to
the master and adds the commands that need them (build, describe, regress, srms-compare).

Exit codes (``master.errors.ExitCode``): 0 success, 2 malformed scenario or FMU (nothing
ran), 3 an FMU failed during the run (results up to the failure are written), 4 a stop
condition ended the run (results written), 5 results outside their tolerance (compare,
regress), 6 the emulation is predicted unstable (``stability``), 7 its stability cannot be
predicted (``stability``; :mod:`.stability`), 1 an internal error.
"""
from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

# Before numpy loads: the FMUs' small matrix products gain nothing from OpenBLAS's threads,
# which hand work back and forth and, on a loaded machine, slow runs many times over.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from master import api  # noqa: E402
from master.errors import (ExitCode, InitializationError, ScenarioError, SimulationError,  # noqa: E402
                           StopConditionMet, VesError)

from master.interrupts import Interrupted  # noqa: E402

from .components import BuiltinComponents  # noqa: E402


def _load(args, output_folder: str | None = None):
    """Load a scenario; output files FMUs write resolve against ``output_folder`` (the run's
    ``--out``; None: the scenario's default) and may go into the ``--allow-write`` folders."""
    from master.limits import Limits
    writable = tuple(getattr(args, "allow_write", None) or ()) + ((output_folder,) if output_folder else ())
    return api.load(args.scenario, components=BuiltinComponents(args.fmu_dir),
                    limits=Limits(max_ticks=args.max_ticks, output_folder=output_folder, write_folders=writable))


def _emulates(scenario) -> bool:
    """Whether the scenario has built-in components: only then can there be a loop to predict
    (and only then is any physics imported; the prediction says "not applicable" when
    nothing is emulated)."""
    return any(inst.component is not None for inst in scenario.instances.values())


def _stability_first(args, scenario, checks: dict) -> int | None:
    """The stability prediction before a run, into ``checks`` (the manifest's): a warning
    when it says unstable (or cannot say); with ``--strict`` the run is refused (exit 6
    unstable, 7 cannot predict)."""
    if not _emulates(scenario):
        return None
    from .stability import predict
    prediction = predict(scenario)
    checks["stability"] = prediction.as_dict()
    if prediction.status in ("stable", "not applicable"):
        return None
    what = (f"the emulation is predicted UNSTABLE: {prediction.lines()[-1]}" if prediction.status == "unstable"
            else f"its stability cannot be predicted: {prediction.reason}")
    if args.strict:
        print(f"ves-cosim: {scenario.path}: {what}; refused (--strict; ves-cosim stability has the details)",
              file=sys.stderr)
        return prediction.exit_code
    print(f"ves-cosim: warning: {scenario.path}: {what} (ves-cosim stability has the details)", file=sys.stderr)
    return None


def _real_time_factor(text: str) -> float:
    from master.scenario.simulation import MAX_REAL_TIME, MIN_REAL_TIME
    try:
        factor = float(text)
    except ValueError:
        factor = float("nan")
    if not MIN_REAL_TIME <= factor <= MAX_REAL_TIME:
        raise argparse.ArgumentTypeError(f"must be a number in {MIN_REAL_TIME:g}..{MAX_REAL_TIME:g} (simulated "
                                         f"seconds per wall-clock second), got {text!r}")
    return factor


def _cmd_run(args) -> int:
    scenario = _load(args, args.out)
    if args.real_time is not None:
        import dataclasses
        scenario = dataclasses.replace(scenario, real_time=args.real_time)
    checks: dict = {}
    refused = _stability_first(args, scenario, checks)
    if refused is not None:
        return refused
    out = Path(args.out) if args.out else api.default_out_dir(scenario)
    progress = not args.quiet and sys.stderr.isatty()
    try:
        result = api.run(scenario, out, progress=progress, plots=not args.no_plots, exit_when_stuck=True,
                         checks=checks)
    except (SimulationError, StopConditionMet, Interrupted) as exc:
        print(f"ves-cosim: {exc}", file=sys.stderr)
        if not isinstance(exc, InitializationError) and getattr(exc, "run_result", None) is not None:
            print(f"results up to t = {exc.run_result.outcome.end_time:g} s written to {out}/", file=sys.stderr)
        return int(exc.exit_code)
    stats = result.outcome.stats
    if scenario.summarize and not args.quiet:
        from master.results import summary, summary_table
        names = [str(r) for r in scenario.summarize]
        units = {str(r): scenario.variable(r).unit or "" for r in scenario.summarize}
        print(summary_table(summary(result.outcome.data, result.outcome.names, names), units))
    if result.outcome.terminated is not None:
        print(f"ves-cosim: {api.terminated_message(result.outcome)}", file=sys.stderr)
    if not args.quiet:
        sim = float(result.outcome.end_time - float(scenario.start))
        print(f"{scenario.name}: {sim:g} s simulated in {stats.wall:.2f} s wall "
              f"({sim / stats.wall:.2f}x real time); {len(result.outcome.data)} rows")
        print(f"wrote {', '.join(result.files)} to {out}/")
    return 0


def _cmd_validate(args) -> int:
    sc = _load(args, args.out)
    print(f"{sc.path}: OK ({len(sc.instances)} instances, {len(sc.connections)} connections, "
          f"{sc.n_ticks} ticks of {sc.base_step} s)")
    from master.timebase import format_time
    print(f"  start {format_time(sc.start)} s ({sc.sources.get('simulation.start', 'scenario')}), "
          f"stop {format_time(sc.stop)} s ({sc.sources.get('simulation.stop', 'scenario')})")
    for name, inst in sc.instances.items():
        print(f"  {name}: step {format_time(inst.step)} s ({inst.step_source})")
    if sc.not_recorded:
        print(f"  not recorded by default ({len(sc.not_recorded)}): " + "; ".join(sc.not_recorded))
    if any(inst.component for inst in sc.instances.values()):   # the rule is about built-in components
        from .emulation import scenario_verdicts
        for name, verdict in scenario_verdicts(sc).items():
            print(f"{name}: emulated modes (appendix E rule): {verdict}")
    if _emulates(sc):
        from .stability import predict
        prediction = predict(sc)
        if prediction.status != "not applicable":
            print(f"stability of the whole loop (ves-cosim stability): {prediction.lines()[-1]}")
    return 0


def _cmd_stability(args) -> int:
    sc = _load(args)
    print(f"{sc.path}: stability of the emulation (linear model of the whole VES loop)")
    if not _emulates(sc):
        print("not applicable: no built-in controller, the scenario emulates nothing")
        return 0
    from .emulation import scenario_verdicts
    from .stability import predict
    prediction = predict(sc)
    print(prediction)
    for name, verdict in scenario_verdicts(sc).items():
        print(f"{name}: emulated modes (appendix E rule): {verdict}")
    if prediction.exit_code == 0 and prediction.status == "not applicable":
        return 0
    return prediction.exit_code


def _cmd_export_ssp(args) -> int:
    from master.ssp import export_ssp
    scenario = _load(args)
    out = export_ssp(scenario, args.out)
    print(f"wrote {out} ({len(scenario.instances)} components, {len(scenario.connections)} connections)")
    if args.osp_dir:
        from master.osp import write_osp
        print(f"wrote {write_osp(scenario, Path(args.osp_dir))}")
    return 0


def _cmd_build(args) -> int:
    from . import builders
    names = args.components or builders.component_names()
    versions = ("2.0", "3.0") if args.fmi == "all" else (args.fmi,)
    for name in names:
        # the native twins are C compiled with the system compiler, for both versions too
        for fmi in builders.NATIVE.get(name, versions):
            try:
                print(f"built {builders.build(name, fmi, args.fmu_dir)}")
            except KeyError as exc:
                print(f"ves-cosim build: {exc.args[0]}", file=sys.stderr)
                return int(ExitCode.SCENARIO)
    return 0


def _cmd_compare(args) -> int:
    from master.compare import compare, load_tolerances, plot_failures, read_results, report
    from .regression import TOLERANCES
    tolerances = load_tolerances(args.tolerances or (TOLERANCES if TOLERANCES.is_file() else None))
    actual, reference = read_results(args.new), read_results(args.reference)
    if reference.scenario:      # the rules of its [scenarios."..."] sections, as regress applies them
        tolerances = tolerances.for_scenario(reference.scenario)
    from .renames import former_names
    renames = former_names()
    deviations = compare(actual, reference, tolerances, renames)
    print(report(deviations, f"{args.new} against {args.reference}", only_failures=args.failures_only))
    if args.plot:
        for path in plot_failures(actual, reference, deviations, Path(args.plot), tolerances, renames):
            print(f"plotted {path}")
    return 0 if all(d.passed for d in deviations) else int(ExitCode.REGRESSION)


def _cmd_regress(args) -> int:
    from . import regression
    paths = [Path(p) for p in args.scenarios] or regression.scenario_files()
    failed = 0
    for path in paths:
        if args.update:
            regression.write_golden(regression.golden_path(path), regression.run_scenario(path))
            print(f"{path.stem}: golden written to {regression.golden_path(path)}")
            continue
        if not regression.golden_path(path).is_file():
            print(f"{path.stem}: no golden (create it with ves-cosim regress --update {path})")
            failed += 1
            continue
        _, message = regression.check(path)
        print(message or f"{path.stem}: ok")
        failed += message is not None
    return int(ExitCode.REGRESSION) if failed else 0


def _cmd_srms_compare(args) -> int:
    from .srms_comparison import compare_cases
    return compare_cases(args, BuiltinComponents(args.fmu_dir), progress=not args.quiet and sys.stderr.isatty())


def _cmd_sweep(args) -> int:
    from .sweep.command import run
    return run(args)


def _cmd_describe(args) -> int:
    from master.describe import variable_table

    from . import builders
    from .tables import all_tables
    if args.all:
        print(all_tables(args.fmu_dir), end="")
    elif args.fmu:
        path = Path(args.fmu)
        if path.suffix != ".fmu":
            try:
                path = builders.ensure_built(args.fmu, "2.0", args.fmu_dir)
            except KeyError as exc:
                print(f"ves-cosim describe: {exc.args[0]}", file=sys.stderr)
                return int(ExitCode.SCENARIO)
        print(variable_table(path))
    else:
        print("ves-cosim describe: name an FMU or component, or give --all", file=sys.stderr)
        return int(ExitCode.SCENARIO)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ves-cosim", description=__doc__.split("\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="where built-in component FMUs are built and found (default: fmus/)")
    parser.add_argument("--max-ticks", type=int, default=10**9, metavar="N",
                        help="refuse runs of more base ticks (default 10^9: 96 h at 2900 Hz)")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="show FMU log messages (-v: info, -vv: debug)")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run a scenario and write results, manifest and plots")
    p.add_argument("scenario", type=Path)
    p.add_argument("--out", help="output directory (default: results/<scenario>/)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    p.add_argument("--allow-write", action="append", metavar="DIR", default=[],
                   help="a folder FMUs may write files into besides the scenario's and the output folder "
                        "(repeatable)")
    p.add_argument("--real-time", type=_real_time_factor, metavar="FACTOR",
                   help="keep simulated time from running ahead of FACTOR x wall time (1: real time; "
                        "overrides simulation.real_time); the manifest reports the largest lag")
    p.add_argument("--strict", action="store_true",
                   help="refuse to run an emulation predicted unstable (exit 6) or whose stability cannot be "
                        "predicted (exit 7)")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("validate", help="load and check a scenario without running it")
    p.add_argument("scenario", type=Path)
    p.add_argument("--out", help="check the files FMUs write against this output folder (as run --out)")
    p.add_argument("--allow-write", action="append", metavar="DIR", default=[],
                   help="as for run")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("stability", help="predict whether the emulation is stable, and its margin (exit 6: "
                                         "unstable, 7: cannot predict)")
    p.add_argument("scenario", type=Path)
    p.set_defaults(func=_cmd_stability)

    p = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (FMUs included)")
    p.add_argument("scenario", type=Path)
    p.add_argument("out", type=Path, help="the .ssp file to write")
    p.add_argument("--osp-dir", help="also write libcosim's OspSystemStructure.xml and the FMUs here")
    p.set_defaults(func=_cmd_export_ssp)

    p = sub.add_parser("build", help="build the built-in components into FMUs")
    p.add_argument("components", nargs="*", help="component names (default: all)")
    p.add_argument("--fmi", default="all", choices=["2.0", "3.0", "all"],
                   help="FMI version to build (default: both)")
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("compare", help="compare results with a reference within tolerance tubes",
                       description="Per variable of the reference: its unit, the largest deviation of the new "
                                   "results, when, the tube's half width there (atol + rtol |reference|) and "
                                   "pass/fail. Units come from a golden's metadata or the manifest.json beside "
                                   "a results.csv (a CSV alone has none: '-'). Exit 5 if any variable fails.")
    p.add_argument("new", help="results.csv, a run directory, or a golden .npz")
    p.add_argument("reference", help="the reference, in any of the same forms")
    p.add_argument("--tolerances", type=Path, metavar="FILE",
                   help="tolerance file, TOML: [default], [units], [variables] patterns and "
                        "[scenarios.\"PATTERN\"] sections for the reference's scenario "
                        "(default: tests/regression/tolerances.toml)")
    p.add_argument("--plot", metavar="DIR",
                   help="write a PNG per failing variable to this directory: reference and new in the "
                        "variable's unit, and their difference against the tolerance tube")
    p.add_argument("--failures-only", action="store_true", help="list only the failing variables")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("regress", help="run scenarios against their goldens (or --update them)")
    p.add_argument("scenarios", nargs="*", help="scenario files (default: all of scenarios/)")
    p.add_argument("--update", action="store_true", help="regenerate the goldens after an intended change")
    p.set_defaults(func=_cmd_regress)

    from . import srms_command
    p = sub.add_parser("srms-compare", help=srms_command.SUMMARY, description=srms_command.DESCRIPTION,
                       epilog=srms_command.EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    srms_command.add_arguments(p)
    p.set_defaults(func=_cmd_srms_compare)

    from .sweep import command as sweep_command
    p = sub.add_parser("sweep", help=sweep_command.SUMMARY, description=sweep_command.DESCRIPTION,
                       epilog=sweep_command.EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    sweep_command.add_arguments(p)
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("describe", help="print the variable table of an FMU or built-in component")
    p.add_argument("fmu", nargs="?", help="an .fmu path or a component name")
    p.add_argument("--all", action="store_true", help="every built-in component (docs/fmus.md)")
    p.set_defaults(func=_cmd_describe)

    args = parser.parse_args(argv)
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.func(args)
    except ScenarioError as exc:
        print(f"ves-cosim: {exc}", file=sys.stderr)
        return int(ExitCode.SCENARIO)
    except VesError as exc:
        print(f"ves-cosim: {exc}", file=sys.stderr)
        return int(exc.exit_code)
    except KeyboardInterrupt:
        print("ves-cosim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of the output went away (``| head``): what it read is all it wanted; the
        # rest of the output goes nowhere, so that flushing it at exit raises nothing
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


def entry() -> None:
    """The ``ves-cosim`` command: :func:`main`, with an FMU's ``exit()`` in the master's
    process caught as a failed run (exit code 3, master/process_exit.py)."""
    from master.process_exit import exit_now, install_native_hook
    install_native_hook()
    try:
        code = main()
    except SystemExit as exc:
        # argparse's --help, --version and usage errors (it has printed its text): the
        # process must still end through exit_now, since with the native hook in place the
        # C library's exit calls into a Python that is gone (a segmentation fault, exit 139)
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        if isinstance(exc.code, str):
            print(exc.code, file=sys.stderr)
    exit_now(code)


if __name__ == "__main__":
    entry()
