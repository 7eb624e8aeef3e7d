"""Study 2, can the VES emulate it: class every point of the two sweeps and draw the maps
(sweeps/emulation_map_*.toml; study 1's motions run on the VES beside their direct runs).

    ves-cosim sweep sweeps/emulation_map_puma560.toml
    ves-cosim sweep sweeps/emulation_map_doss.toml
    python analysis/emulation_map.py [--runs results/sweeps] [--out docs/figures]

Each point is classed, in this order:

1. ``failed``: the run failed (its message says why);
2. ``unstable``: the stability prediction says unstable, or the run shows the loop's own
   mode growing (the ``loop_mode`` metric, sweeps/critical_mass.toml's criterion);
3. ``outside the envelope``: the motion leaves what the VES can do: a safety check stopped
   the run (its code: workspace, leg speed, position error, ...) or the sensor's A/D
   clipped (32767 counts);
4. ``faithful`` or ``unfaithful``: the fidelity against the direct run meets, or misses,
   the goal of the 4.3 comparison (peak ratio 0.9-1.1, correlation at least 0.95, residual
   frequency within 2 % and damping ratio within 30 %), where the sweep measures it;
   ``ran`` where it does not.

Prints one line per point and the counts per class, and draws ``study_emulation_map_<robot>.png``:
per configuration (and per case, as built or compensated, when the sweep has cases) a map
over motion time x payload, each cell coloured by its class and labelled with its peak
ratio and correlation where they were measured.
"""
from __future__ import annotations

import functools
import math
import re
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from analysis import study_arguments  # noqa: E402
from ves_cosim.sweep.summary import read_table  # noqa: E402

ROBOTS = {"puma560": "PUMA 560, joint 1", "doss": "DOSS, shoulder pitch"}
CONFIGURATIONS = ("capture", "unberth", "low_hover", "deploy")
CONFIGURATION = "controller.modal.configuration"
CLASSES = {"faithful": "#2e7d32", "unfaithful": "#f9a825", "ran": "#90caf9", "unstable": "#c62828",
           "outside the envelope": "#6d4c41", "failed": "#424242"}
#: the stop message names the safety code by the controller FMU's own names for its values
SAFETY_STOP = re.compile(r"controller\.safety\.code\s*=\s*\d+\s*\(([^()]+)\)")


@functools.lru_cache(maxsize=1)
def adc_clip() -> float:
    """The A/D's saturation, counts (the sensor's data file: 2^(bits-1) - 1)."""
    from components.sensor_data import load_sensor_params
    return float(load_sensor_params().adc_max_counts)


def _number(row: dict, key: str) -> float:
    try:
        return float(row.get(key, "nan"))
    except ValueError:
        return math.nan


def classify(row: dict) -> tuple[str, str]:
    """(class, why) of one summary row (module doc)."""
    status = row["status"]
    if status not in ("ok", "stopped", "terminated"):
        return "failed", f"{status}: {row['message']}"
    verdict = row.get("stability.verdict", "")
    if verdict == "unstable":
        return "unstable", f"predicted: growth {_number(row, 'stability'):+.3g} 1/s at " \
                           f"{_number(row, 'stability.frequency_hz'):.3g} Hz"
    if row.get("loop_mode.class") == "growing":
        return "unstable", f"observed: the loop mode grows at {_number(row, 'loop_mode'):+.3g} 1/s " \
                           f"(predicted {verdict or 'nothing'})"
    if status == "stopped":
        m = SAFETY_STOP.search(row["message"])
        return "outside the envelope", f"safety stop: {m[1] if m else row['message']}"
    if _number(row, "adc_peak") >= adc_clip():
        return "outside the envelope", "the sensor's A/D clipped"
    faithful = row.get("fidelity.faithful")
    if faithful in ("true", "false"):
        return ("faithful" if faithful == "true" else "unfaithful"), _fidelity_text(row)
    if verdict == "stable":
        return "ran", f"predicted stable (growth {_number(row, 'stability'):+.3g} 1/s, margin " \
                      f"x{_number(row, 'stability.critical_scale'):.3g} on the payload's mass properties)"
    return "ran", f"no verdict ({verdict or 'no prediction'})"


def _fidelity_text(row: dict) -> str:
    return (f"peak ratio {_number(row, 'fidelity'):.3f}, correlation "
            f"{_number(row, 'fidelity.correlation'):.3f}, frequency {_number(row, 'fidelity.frequency_error'):+.1%}, "
            f"damping {_number(row, 'fidelity.damping_error'):+.0%}")


def read(runs: Path, robot: str) -> list[dict]:
    path = runs / f"emulation_map_{robot}" / "summary.csv"
    if not path.is_file():
        raise SystemExit(f"{path}: not found: run `ves-cosim sweep sweeps/emulation_map_{robot}.toml` first")
    return read_table(path)


def report(robot: str, rows: list[dict]) -> list[str]:
    counts: Counter[str] = Counter()
    lines = [f"{ROBOTS[robot]}: {len(rows)} points"]
    for r in rows:
        cls, why = classify(r)
        counts[cls] += 1
        case = f" {r['case']}" if "case" in r else ""
        lines.append(f"  {r['index']:>3}{case} {r[CONFIGURATION]:<10} T {float(r['motion_time']):>4g} s "
                     f"payload {float(r['payload']):>4g} kg: {cls}: {why}")
    lines.append("  " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return lines


def plot(robot: str, rows: list[dict], out: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch
    cases = sorted({r["case"] for r in rows}) if rows and "case" in rows[0] else [""]
    times = sorted({float(r["motion_time"]) for r in rows})
    payloads = sorted({float(r["payload"]) for r in rows})
    fig, axes = plt.subplots(len(cases), len(CONFIGURATIONS), figsize=(3.3 * len(CONFIGURATIONS), 2.6 * len(cases)),
                             squeeze=False)
    for ci, case in enumerate(cases):
        for gi, config in enumerate(CONFIGURATIONS):
            ax = axes[ci][gi]
            for r in rows:
                if r[CONFIGURATION] != config or (case and r["case"] != case):
                    continue
                x, y = times.index(float(r["motion_time"])), payloads.index(float(r["payload"]))
                cls, _ = classify(r)
                ax.add_patch(plt.Rectangle((x - 0.5, y - 0.5), 1, 1, color=CLASSES[cls]))
                ratio, corr = _number(r, "fidelity"), _number(r, "fidelity.correlation")
                if not math.isnan(ratio):
                    ax.text(x, y, f"{ratio:.2f}\n{corr:.2f}", ha="center", va="center", fontsize=7,
                            color="black" if cls in ("unfaithful", "ran") else "white")
            ax.set_xlim(-0.5, len(times) - 0.5)
            ax.set_ylim(-0.5, len(payloads) - 0.5)
            ax.set_xticks(range(len(times)), [f"{t:g}" for t in times])
            ax.set_yticks(range(len(payloads)), [f"{p:g}" for p in payloads])
            ax.set_title(f"{config}" + (f", {case}" if case else ""), fontsize=9)
            if ci == len(cases) - 1:
                ax.set_xlabel("motion time [s]")
            if gi == 0:
                ax.set_ylabel("payload [kg]")
    fig.legend(handles=[Patch(color=c, label=k) for k, c in CLASSES.items()], loc="lower center", ncol=len(CLASSES),
               fontsize=8)
    fig.suptitle(f"Study 2: can the VES emulate the SRMS under the {ROBOTS[robot]} turn? "
                 "(cells: peak ratio, correlation)", fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    path = out / f"study_emulation_map_{robot}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    args = study_arguments(__doc__.split("\n")[0], argv)
    for robot in ROBOTS:
        rows = read(args.runs, robot)
        print("\n".join(report(robot, rows)))
        print(f"figure: {plot(robot, rows, args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
