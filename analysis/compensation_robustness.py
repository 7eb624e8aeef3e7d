"""The robustness of the legs' lag compensation (docs/compensation.md section 5, README 4.3):
one sweep file per compensated case, written from one pattern, and the table of their runs.

    python analysis/compensation_robustness.py write [--check] [--adapt]
    python analysis/compensation_robustness.py table [--results DIR] [--cases CASE ...]

``write`` writes ``sweeps/compensation_robustness_<case>.toml`` for the eight cases of
``scenarios/srms_<case>_ves_compensated.toml`` (``--check``: writes nothing, exit 1 when a
committed file differs from what it would write). Each is the same grid over that case's
own tuning: the compensations' model of the legs (``compensate.leg_model``) with its loop
gains 0.8, 1.0 and 1.2 times the tuned ones (the scenario's ``gain_scale``, read from it)
and its delay -10 ms, 0 and +10 ms; nine 35 s runs against the case's direct simulation.
The sweep format has no include, so the pattern is here and the files are its output (a
test holds the committed files to it). A scenario with the lead adapted
(``compensate.lead.adapt``, docs/compensation.md section 6) has its sweep state it in the
overrides with its tuning (``compensate.lead.adapt.tuning``); ``--adapt`` writes that for
the scenarios that have it off too (the tuning then their ``gain_scale``). The grid is then
the identifier's prior (the model's gains over the tuning) wrong by the same factors and
delays.

``table`` reads the sweeps' results (``ves-cosim sweep sweeps/compensation_robustness_<case>.toml
--workers 1``, by default under ``results/sweeps/<file stem>/``) and prints, per case and
point, the prediction (the run's own stability verdict, the least stable mode's growth rate
and frequency), what the run did, and the fidelity figures. What the run did: ``stopped``
when a safety check ended it; otherwise the growth rate of the commanded pose's envelope in
a band around the predicted least stable mode's frequency (0.75-1.25 times it, as the
stability tests read a run; components/stability/envelope.py, windows of one period of the
band's lower edge) over the residual, the
coordinate where that band carries the most motion, and ``grows`` when that rate is
positive and the last window's envelope above the first's, ``decays`` when both say the
opposite, ``neither`` when they disagree (a beat, or a mode held at a floor). Where prediction and run disagree the run is the
answer (the linear model linearises about rest, with the switching valve's describing function).
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from ves_cosim import srms_comparison as sc  # noqa: E402
from ves_cosim.paths import SCENARIO_DIR  # noqa: E402

SWEEP_DIR = ROOT / "sweeps"
RESULTS_DIR = ROOT / "results" / "sweeps"
#: the grid: the model's loop gains over the tuned ones, its extra delay [s]
MODEL_GAINS = (0.8, 1.0, 1.2)
MODEL_DELAYS_S = (-0.01, 0.0, 0.01)
#: the band, relative to the predicted mode's frequency, whose envelope tells a run's growth
BAND = (0.75, 1.25)
POSE_COORDINATES = 6

PATTERN = '''\
# Robustness of the legs' lag compensation (docs/compensation.md section 5, README 4.3): the
# {title} case compensated (scenarios/srms_{case}_ves_compensated.toml, its legs' model
# tuned to {tuned!r} x their loop gains) with the compensations' model of the legs wrong by
# -20 %, 0 and +20 % in gain and -10 ms, 0 and +10 ms in delay, nine 35 s runs.
#
# Written by `python analysis/compensation_robustness.py write` (one pattern for the eight
# cases; edit the pattern there, not this file).
#
# Per run (the stability prediction of every case over this grid is
# tests/scenarios/test_srms_compensated.py's study): the compensation's cost, the
# largest leg speed and valve current; the stability prediction of the run's own scenario; and
# the fidelity against the direct simulation of the same motion (the `fidelity` metric: the
# 4.3 comparison's figures against the arm with all its modes up to 50 Hz, the SRMS plant
# at 1/290 s; `ves-cosim srms-compare --variant compensated --set ...` compares with the
# VES's own modes instead).

[sweep]
description = "Legs' lag compensation, {title}: the legs' model wrong by +-20 % in gain, +-10 ms in delay"
scenario = "../scenarios/srms_{case}_ves_compensated.toml"

{adapt}[[grid]]
name = "model_gain"        # the model's loop gains over the tuned ones
values = [{gains}]
set = {{ "controller.compensate.leg_model.gain_scale" = {{ scale = {tuned!r} }} }}

[[grid]]
key = "controller.compensate.leg_model.delay"
values = [{delays}]

[reference]                # the direct simulation of the same motion, as long as the runs
scenario = "../scenarios/srms_{case}_direct.toml"
[reference.overrides]
"simulation.stop" = {stop!r}
"instances.srms.step" = "1/290"

[[metrics]]
name = "stability"
kind = "stability"

[[metrics]]
name = "fidelity"
kind = "fidelity"
variable = "controller.command.pose"
still = ["robot.q"]

[[metrics]]
name = "leg_speed"
kind = "peak"
variables = ["actuators.leg.velocity[1:6]"]

[[metrics]]
name = "valve_current"
kind = "peak"
variables = ["actuators.leg.current[1:6]"]

[[plots]]
file = "compensation_robustness_{case}.png"
x = "model_gain"
y = "controller.compensate.leg_model.delay"
color = "fidelity.damping_error"
# The residual's damping is the fit's (the fidelity metric), not an envelope's growth: two
# close modes beat (the unberth DOSS's 0.47 and 0.55 Hz at the flange, a 12 s period), and
# a fitted envelope over 6-35 s then rises by 0.006-0.03 1/s in every run, the nominal one
# included, while the fit recovers the modes' damping (ves_cosim/damped_fit.py).
'''


def _title(case: str) -> str:
    configuration, robot = sc._split(case)
    return f"{configuration.replace('_', ' ')} {'PUMA 560' if robot == 'puma560' else robot.upper()}"


def tuned_gain_scale(case: str) -> float:
    """The compensated scenario's ``compensate.leg_model.gain_scale`` (the controller's
    default, 1, when it does not set it)."""
    path = sc.ves_path(case, SCENARIO_DIR, "compensated")
    parameters = tomllib.loads(path.read_text(encoding="utf-8"))["instances"]["controller"]["parameters"]
    return float(parameters.get("compensate.leg_model.gain_scale", 1.0))


def adapts(case: str) -> bool:
    """Whether the case's compensated scenario has the lead adapted (``compensate.lead.adapt``)."""
    path = sc.ves_path(case, SCENARIO_DIR, "compensated")
    parameters = tomllib.loads(path.read_text(encoding="utf-8"))["instances"]["controller"]["parameters"]
    return bool(parameters.get("compensate.lead.adapt", False))


def adapt_tuning(case: str) -> float:
    """The tuning of the case's lead adapted: the scenario's ``compensate.lead.adapt.tuning``, else
    its ``gain_scale`` (so that the identifier's prior is the legs as the parameters give them)."""
    path = sc.ves_path(case, SCENARIO_DIR, "compensated")
    parameters = tomllib.loads(path.read_text(encoding="utf-8"))["instances"]["controller"]["parameters"]
    return float(parameters.get("compensate.lead.adapt.tuning", tuned_gain_scale(case)))


ADAPT = '''[overrides]                # the lead adapted (docs/compensation.md section 6): the grid moves its prior
"controller.compensate.lead.adapt" = true
"controller.compensate.lead.adapt.tuning" = {tuning!r}

'''


def sweep_path(case: str) -> Path:
    return SWEEP_DIR / f"compensation_robustness_{case}.toml"


def sweep_text(case: str, adapt: bool = False) -> str:
    """The sweep file of one case (the pattern with its tuning and its scenarios' names; ``adapt``:
    with the lead adapted in its overrides)."""
    path = sc.ves_path(case, SCENARIO_DIR, "compensated")
    stop = tomllib.loads(path.read_text(encoding="utf-8"))["simulation"]["stop"]
    return PATTERN.format(case=case, title=_title(case), tuned=tuned_gain_scale(case), stop=stop,
                          adapt=ADAPT.format(tuning=adapt_tuning(case)) if adapt or adapts(case) else "",
                          gains=", ".join(repr(g) for g in MODEL_GAINS),
                          delays=", ".join(repr(d) for d in MODEL_DELAYS_S))


def compensated_cases() -> list[str]:
    return [c for c in sc.cases() if sc.ves_path(c, SCENARIO_DIR, "compensated").is_file()]


def write(check: bool = False, adapt: bool = False) -> int:
    stale = []
    for case in compensated_cases():
        path, text = sweep_path(case), sweep_text(case, adapt)
        if check:
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                stale.append(path)
        else:
            path.write_text(text, encoding="utf-8")
            print(path.relative_to(ROOT))
    for path in stale:
        print(f"{path.relative_to(ROOT)}: differs from the pattern (python analysis/compensation_robustness.py write)",
              file=sys.stderr)
    return 1 if stale else 0


# -- the table of the runs ----------------------------------------------------------------

def _float(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def run_growth(folder: Path, frequency_hz: float, motion_end_s: float = sc.MOTION_END_S):
    """(growth rate 1/s, coordinate, first and last envelope) of the run's commanded pose in
    the band around ``frequency_hz`` over the residual: the coordinate whose band carries the
    most motion (module doc); (nan, 0, nan, nan) without the run's results or a frequency."""
    from components.stability.envelope import envelope_growth
    from master.compare import read_results
    from master.errors import ScenarioError
    nothing = (math.nan, 0, math.nan, math.nan)
    if not np.isfinite(frequency_hz) or frequency_hz <= 0:
        return nothing
    try:
        results = read_results(folder)
    except ScenarioError:
        return nothing
    time_s = np.asarray(results.time, float)
    keep = time_s > motion_end_s + sc.RESIDUAL_SETTLE_S
    best, size_of_best = nothing, -1.0
    for i in range(1, POSE_COORDINATES + 1):
        y = np.asarray(results.columns[f"controller.command.pose[{i}]"], float)[keep]
        band = (BAND[0] * frequency_hz, BAND[1] * frequency_hz)
        # one period of the band's lower edge per window: eight or more over the residual
        g = envelope_growth(time_s[keep], y, band_hz=band, window_s=1.0 / band[0], settle_s=0.0)
        size = float(np.median(g.envelope)) if g.envelope.size else 0.0
        if size > size_of_best:
            best, size_of_best = (g.rate_per_s, i, float(g.envelope[0]), float(g.envelope[-1])), size
    return best


def read_case(case: str, results_dir: Path = RESULTS_DIR) -> list[dict]:
    """The rows of one case's sweep summary, with the run's growth (:func:`run_growth`)."""
    folder = results_dir / sweep_path(case).stem
    with open(folder / "summary.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        (row["run_growth"], row["run_coordinate"], row["run_envelope_first"],
         row["run_envelope_last"]) = run_growth(folder / row["folder"], _float(row.get("stability.frequency_hz")))
    return rows


def run_outcome(row: dict) -> str:
    if row["status"] != "ok":
        return f"{row['status']} ({row['message'][:60]})"
    rate = row["run_growth"]
    if not np.isfinite(rate):
        return "ran (no growth read)"
    # the band's motion at the first and last window: micrometres (x, y, z) or microradians
    unit = "um" if row["run_coordinate"] <= 3 else "urad"
    first, last = 1e6 * row["run_envelope_first"], 1e6 * row["run_envelope_last"]
    # the slope and the ends agree for a mode that grows or decays; a beat or a mode held at
    # a floor can make them disagree, and then the run says neither
    verdict = "grows" if rate > 0 and last > first else "decays" if rate < 0 and last < first else "neither"
    return f"{verdict} ({rate:+.3f}; {first:.0f} -> {last:.0f} {unit})"


def _pct(x: float) -> str:
    return "—" if not np.isfinite(x) else f"{100 * x:+.1f} %" if abs(x) < 0.1 else f"{100 * x:+.0f} %"


def case_table(case: str, rows: list[dict]) -> str:
    adapted = f", the lead adapted, tuning {adapt_tuning(case)!r}" if adapts(case) else ""
    lines = [f"**{case}** (tuned gain_scale {tuned_gain_scale(case)!r}{adapted})", "",
             "| model's gain x tuned, delay | prediction (growth 1/s, at Hz) | run (growth 1/s at that mode) | "
             "peak ratio (translation) | correlation | frequency | damping | leg speed, valve current |",
             "|---|---|---|---|---|---|---|---|"]
    for row in rows:
        gain, delay = _float(row["model_gain"]), _float(row["controller.compensate.leg_model.delay"])
        growth, freq = _float(row.get("stability")), _float(row.get("stability.frequency_hz"))
        verdict = row.get("stability.verdict", "")
        mark = f"**{verdict}**" if verdict == "unstable" else verdict
        tuned = " (as tuned)" if gain == 1.0 and delay == 0.0 else ""
        lines.append(
            f"| {gain:.1f} x, {1e3 * delay:+.0f} ms{tuned} | {mark} ({growth:+.3f}, {freq:.2f}) | {run_outcome(row)} | "
            f"{_float(row.get('fidelity')):.2f} ({_float(row.get('fidelity.translation')):.2f}) | "
            f"{_float(row.get('fidelity.correlation')):.3f} | {_pct(_float(row.get('fidelity.frequency_error')))} | "
            f"{_pct(_float(row.get('fidelity.damping_error')))} | "
            f"{1e3 * _float(row.get('leg_speed')):.1f} mm/s, {_float(row.get('valve_current')):.2f} mA |")
    return "\n".join(lines)


def table(cases, results_dir: Path = RESULTS_DIR) -> int:
    out = []
    for case in cases:
        if not (results_dir / sweep_path(case).stem / "summary.csv").is_file():
            print(f"{case}: no results under {results_dir / sweep_path(case).stem} "
                  f"(ves-cosim sweep {sweep_path(case).relative_to(ROOT)} --workers 1)", file=sys.stderr)
            continue
        out += [case_table(case, read_case(case, results_dir)), ""]
    print("\n".join(out))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/compensation_robustness.py",
                                 description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    w = sub.add_parser("write", help="write the sweep files from the pattern")
    w.add_argument("--check", action="store_true", help="write nothing; exit 1 when a committed file differs")
    w.add_argument("--adapt", action="store_true", help="with the lead adapted in the sweeps' overrides")
    t = sub.add_parser("table", help="tabulate the sweeps' runs")
    t.add_argument("--results", type=Path, default=RESULTS_DIR, help="the sweeps' output folders' parent")
    t.add_argument("--cases", nargs="+", default=None)
    args = ap.parse_args(argv)
    if args.command == "write":
        return write(args.check, args.adapt)
    return table(args.cases or compensated_cases(), args.results)


if __name__ == "__main__":
    sys.exit(main())
