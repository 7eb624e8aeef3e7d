"""The command line of the report's 4.3 comparison (``ves-cosim srms-compare``, and
``python -m ves_cosim.srms_comparison`` with the same options): its cases and options.

Kept apart from :mod:`.srms_comparison`, which needs scipy and the components' cores
(about a second to import), because ``ves-cosim`` builds every command's options on every
call.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from .paths import SCENARIO_DIR

ROBOTS = {"puma560": 0, "doss": 2}      #: robot -> the joint report 4.3 moves (30 deg in 5 s)
DEFAULT_OUT = Path("results") / "srms_comparison"

SUMMARY = "report 4.3: the VES against the direct simulation of the SRMS end effector, per case"

DESCRIPTION = """\
Report 4.3: how closely the VES reproduces the end-effector motion the direct simulation
of the SRMS predicts, for the four arm configurations and the two robots.

Per case (CONFIGURATION_ROBOT) four runs, each one step of the progress bar: the VES
(scenarios/srms_<case>_ves.toml, or srms_<case>_ves_<variant>.toml with --variant: its
golden results, or a fresh run with --run), the report's direct split simulation at the
base step 1/2900 s and again at 1/290 s (the sampling error), and the exact coupled ODE
(the split error), each as long as the VES run; with --noise-floor a fifth, the VES with
the robot still. A case takes about 10 s
from the goldens and 30 s with --run (measured on a loaded 2-CPU machine)."""

EPILOG = """\
writes into --out:
  <case>_translation.png, <case>_rotation.png   the overlays of report figs 4.11-4.26
  comparison.md                                 the table of figures of merit (README, Results)
The output folder is printed first; the progress bar (on a terminal; -q: none) counts the
runs of every case and estimates the time left.

exit codes: 0 done; 2 a case's inputs are refused (a VES and direct scenario that describe
different arms, an unknown case, a malformed --set, a scenario that does not load), before
anything runs or is written; 3 a VES run failed; 4 a stop condition ended a VES run (its
safety checks tripped)."""


def cases() -> list[str]:
    """Every case: each built-in configuration of the arm with each robot."""
    from components.modal.structure import CONFIGURATIONS   # numpy: not on every command's start
    return [f"{c}_{r}" for c in CONFIGURATIONS for r in ROBOTS]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The comparison's options, on ``parser``."""
    parser.add_argument("--cases", nargs="+", metavar="CASE", default=None,
                        help="the cases to compare, CONFIGURATION_ROBOT (default: all eight, the four built-in "
                             f"configurations with {' and '.join(ROBOTS)}; e.g. unberth_puma560)")
    parser.add_argument("--run", action="store_true",
                        help="run the VES scenarios instead of reading their golden results "
                             "(tests/regression/goldens/srms_<case>_ves.npz)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="INSTANCE.PARAMETER=VALUE",
                        help="run the VES scenarios with this parameter value (repeatable; implies --run), "
                             "e.g. controller.compensate.robot=true; VALUE is read as TOML (true, 3, 0.5, \"text\"), "
                             "anything else as a string; the scenario files are not changed")
    parser.add_argument("--variant", default="", metavar="NAME",
                        help="compare the VES scenarios srms_<case>_ves_NAME.toml (e.g. compensated) instead of "
                             "srms_<case>_ves.toml; the direct simulation runs as long as they do")
    parser.add_argument("--noise-floor", action="store_true",
                        help="run each VES scenario once more with the robot still (the same seed: the motion the "
                             "sensor noise alone makes) and report each case's signal-to-noise ratio")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR",
                        help=f"the folder the overlays and comparison.md are written to (default: {DEFAULT_OUT}/)")
    parser.add_argument("--scenarios", type=Path, default=SCENARIO_DIR, metavar="DIR",
                        help="the folder of the srms_<case>_ves.toml and srms_<case>_direct.toml scenarios "
                             "(default: the project's scenarios/)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar and no per-case lines")


def parser(prog: str = "python -m ves_cosim.srms_comparison") -> argparse.ArgumentParser:
    """The module entry's parser (``ves-cosim srms-compare`` adds the same options)."""
    p = argparse.ArgumentParser(prog=prog, description=DESCRIPTION, epilog=EPILOG,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    return p
