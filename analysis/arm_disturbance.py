"""Study 1, the arm's disturbance: read the two sweeps' summaries and say where the SRMS end
effector moves more than the report's 2 cm (report 4.3; sweeps/arm_disturbance_*.toml).

    ves-cosim sweep sweeps/arm_disturbance_puma560.toml
    ves-cosim sweep sweeps/arm_disturbance_doss.toml
    python analysis/arm_disturbance.py [--runs results/sweeps] [--out docs/figures]

Prints, per robot, configuration and payload, the peak displacement and rotation at each
motion time and the motion times whose peak passes 2 cm, and draws
``study_arm_disturbance.png``: the peak displacement over the motion time, one panel per
robot, one colour per configuration and one line style per payload, the 2 cm line across.
Every point of the sweeps is accounted for: a run that did not end ok is printed with its
status and message and left out of the figure.
"""
from __future__ import annotations

import math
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
LIMIT_M = 0.02            #: report 4.3: the disturbance the VES must reproduce is 2 cm and above
CONFIGURATION = "srms.modal.configuration"
PAYLOAD = "robot.payload.mass"


def read(runs: Path, robot: str) -> list[dict]:
    path = runs / f"arm_disturbance_{robot}" / "summary.csv"
    if not path.is_file():
        raise SystemExit(f"{path}: not found: run `ves-cosim sweep sweeps/arm_disturbance_{robot}.toml` first")
    return read_table(path)


def passing(rows: list[dict]) -> dict[tuple[str, float], list[float]]:
    """(configuration, payload) -> the motion times whose peak displacement passes 2 cm."""
    out: dict[tuple[str, float], list[float]] = {}
    for r in rows:
        if r["status"] != "ok":
            continue
        key = (r[CONFIGURATION], float(r[PAYLOAD]))
        out.setdefault(key, [])
        if float(r["translation_peak"]) > LIMIT_M:
            out[key].append(float(r["motion_time"]))
    return out


def report(robot: str, rows: list[dict]) -> list[str]:
    lines = [f"{ROBOTS[robot]}: {len(rows)} runs "
             f"({', '.join(f'{s} {n}' for s, n in sorted(Counter(r['status'] for r in rows).items()))})"]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"  point {r['index']}: {r['status']}: {r['message']}")
    lines.append(f"  {'configuration':<10} {'payload kg':>10} {'motion s':>8} {'peak mm':>8} {'rot mdeg':>8}")
    for r in sorted((r for r in rows if r["status"] == "ok"),
                    key=lambda r: (CONFIGURATIONS.index(r[CONFIGURATION]), float(r[PAYLOAD]), float(r["motion_time"]))):
        mark = "  > 2 cm" if float(r["translation_peak"]) > LIMIT_M else ""
        lines.append(f"  {r[CONFIGURATION]:<10} {float(r[PAYLOAD]):>10g} {float(r['motion_time']):>8g} "
                     f"{1e3 * float(r['translation_peak']):>8.1f} "
                     f"{1e3 * math.degrees(float(r['rotation_peak'])):>8.1f}{mark}")
    for (config, payload), times in passing(rows).items():
        said = (f"motion times {', '.join(f'{t:g}' for t in sorted(times))} s pass 2 cm" if times
                else "no motion time passes 2 cm")
        lines.append(f"  {config}, {payload:g} kg: {said}")
    return lines


def plot(tables: dict[str, list[dict]], out: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(tables), figsize=(6.0 * len(tables), 4.4), squeeze=False)
    styles = ("-", "--", ":")
    for ax, (robot, rows) in zip(axes[0], tables.items()):
        ok = [r for r in rows if r["status"] == "ok"]
        payloads = sorted({float(r[PAYLOAD]) for r in ok})
        for ci, config in enumerate(CONFIGURATIONS):
            for pi, payload in enumerate(payloads):
                line = sorted((float(r["motion_time"]), float(r["translation_peak"])) for r in ok
                              if r[CONFIGURATION] == config and float(r[PAYLOAD]) == payload)
                if line:
                    ax.plot([t for t, _ in line], [1e3 * p for _, p in line], styles[pi % len(styles)], marker="o",
                            ms=3, color=f"C{ci}", label=f"{config}, {payload:g} kg")
        ax.axhline(1e3 * LIMIT_M, color="k", lw=0.9, ls="-.", label="2 cm")
        ax.set_yscale("log")
        ax.set_xlabel("motion time of the 30 deg turn [s]")
        ax.set_ylabel("end-effector peak displacement [mm]")
        ax.set_title(f"Study 1: {ROBOTS[robot]} on the SRMS (direct simulation)", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6.5, ncol=2)
    fig.tight_layout()
    path = out / "study_arm_disturbance.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    args = study_arguments(__doc__.split("\n")[0], argv)
    tables = {robot: read(args.runs, robot) for robot in ROBOTS}
    for robot, rows in tables.items():
        print("\n".join(report(robot, rows)))
    print(f"figure: {plot(tables, args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
