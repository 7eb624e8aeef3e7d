"""The validation grids of the stability prediction: the predicted boundary over what the
co-simulated runs show (README "Results", issue 20).

    python analysis/stability_grid.py data
    python analysis/stability_grid.py report SWEEP [--out DIR] [--figure PNG [--dense N]]

``data`` writes the grid data files the committed grid sweeps name
(``sweeps/data/stability_grid/``, each from its name: ves_cosim/stability_grid.py).
``report`` reads a grid sweep's ``summary.csv`` (``--out``: the sweep's output folder,
default ``results/sweeps/<name>``, as ``ves-cosim sweep SWEEP --out DIR`` wrote it), sets the
prediction beside every run, prints the agreement, the boundary per frequency ratio and
every disagreement as markdown, and draws the predicted boundary over the observed points
(``--figure``: the boundary joined between the grid's frequency ratios; ``--dense N``
computes it at N more). Run the sweep first::

    ves-cosim sweep sweeps/stability_grid_full_loop.toml --workers 2
    python analysis/stability_grid.py report sweeps/stability_grid_full_loop.toml --figure docs/figures/x.png
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
GRIDS = ("stability_grid_idealised", "stability_grid_full_loop", "stability_grid_full_loop_gravity")
#: the observed classes as the figure draws them
MARKERS = {"decaying": ("o", "tab:blue"), "growing": ("^", "tab:red"), "tripped": ("x", "tab:red"),
           "limit cycle": ("s", "tab:orange")}


def write_data() -> list[Path]:
    from ves_cosim.stability_grid import DATA_DIR, data_file_text, data_files_named
    DATA_DIR.mkdir(parents=True, exist_ok=True)
    names = sorted({n for g in GRIDS for n in data_files_named(ROOT / "sweeps" / f"{g}.toml")})
    out = []
    for name in names:
        (DATA_DIR / name).write_text(data_file_text(name), encoding="utf-8")
        out.append(DATA_DIR / name)
    return out


def dense_boundary(rows, frequency_ratios) -> dict:
    """The predicted boundary (verdict, worse valve gain held) at more frequency ratios than the
    grid's, per damping: E.9's for the idealised loop, the full-loop model's for the other
    (its scenario from ves_cosim/stability_points.py at the grid's base mass and gravity)."""
    from ves_cosim.stability_grid import full_loop_boundaries, idealised_boundary
    out = {}
    for zeta in sorted({r.zeta for r in rows}):
        one = next(r for r in rows if r.zeta == zeta)
        if math.isnan(one.held_gain):
            out[zeta] = [(f, idealised_boundary(f, zeta), math.nan) for f in frequency_ratios]
            continue
        import master
        from ves_cosim.stability import loop_parameters
        from ves_cosim.stability_points import rigid_mass_scenario
        curve = []
        for f in frequency_ratios:
            params, _ = loop_parameters(master.load(rigid_mass_scenario(1.0, f, zeta, gravity=one.gravity,
                                                                        base_mass=one.base_mass)))
            b = full_loop_boundaries(params, 1.0)
            curve.append((f, b["verdict"], b["held"]))
        out[zeta] = curve
    return out


def grid_boundary(rows) -> dict:
    """The predicted boundary (verdict, worse valve gain held) at the grid's own frequency ratios,
    per damping, as :func:`ves_cosim.stability_grid.evaluate` found it."""
    out = {}
    for zeta in sorted({r.zeta for r in rows}):
        at = {r.frequency_ratio: (r.boundary, r.held_boundary) for r in rows if r.zeta == zeta}
        out[zeta] = [(f, *at[f]) for f in sorted(at)]
    return out


def observed_bracket(rows) -> tuple[float, float]:
    """(largest m1/m observed stable below the first observed unstable, that first unstable)."""
    seen = sorted((r.mass_ratio, r.observed_unstable) for r in rows if r.observed_unstable is not None)
    first = next((m for m, u in seen if u), math.nan)
    below = [m for m, u in seen if not u and not m > first]
    return (max(below) if below else math.nan), first


def _fmt(x: float, spec: str = ".3f") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def report_lines(name: str, rows, a) -> list[str]:
    full = not all(math.isnan(r.held_gain) for r in rows)
    out = [f"**{name}**: {a.points} runs, {a.near_boundary} within 20 % of the predicted boundary; "
           f"{a.decisive} predicted outside +-0.05 1/s, of which {a.agreeing} agree ({100 * a.fraction:.1f} %); "
           "observed " + ", ".join(f"{k} {v}" for k, v in sorted(a.classes.items()))]
    if full:
        from ves_cosim.stability_grid import agreement, with_held_gain
        m = agreement(with_held_gain(rows))
        out[0] += (f"; the model with the worse valve gain held: {m.decisive} outside +-0.05 1/s, of which "
                   f"{m.agreeing} agree ({100 * m.fraction:.1f} %)")
    out.append("")
    out += ["| zeta | f/F | predicted boundary m1/m" + (" | worse valve gain held" if full else "")
            + " | observed: stable up to, unstable from |",
            "|---|---|---|" + ("---|" if full else "") + "---|"]
    for key in sorted({(r.zeta, r.frequency_ratio) for r in rows}):
        group = [r for r in rows if (r.zeta, r.frequency_ratio) == key]
        lo, hi = observed_bracket(group)
        out.append(f"| {key[0]:g} | {key[1]:g} | {group[0].boundary:.3f}"
                   + (f" | {group[0].held_boundary:.3f}" if full else "") + f" | {_fmt(lo, '.2f')}, {_fmt(hi, '.2f')} |")
    bad = a.disagreements + a.undecided
    if bad:
        out += ["", "| run | m1/m | f/F | zeta | predicted 1/s (Hz) | " + ("worse valve gain held 1/s | " if full else "")
                + "observed 1/s | class |", "|---|---|---|---|---|" + ("---|" if full else "") + "---|---|"]
        for r in bad:
            out.append(f"| {r.index} | {r.mass_ratio:.2f} | {r.frequency_ratio:g} | {r.zeta:g} | "
                       f"{r.predicted:+.3f} ({_fmt(r.predicted_hz, '.2f')}) | "
                       + (f"{r.held_gain:+.3f} | " if full else "") + f"{_fmt(r.observed, '+.3f')} | {r.kind} |")
    return out


def figure(path: Path, title: str, rows, curves: dict, trip: str = "tripped") -> None:
    """Per damping, the predicted boundary over the observed points; ``trip`` names what a
    stop condition means in this loop."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    zetas = sorted(curves)
    fig, axes = plt.subplots(1, len(zetas), figsize=(6 * len(zetas), 4.8), sharey=True, squeeze=False)
    for ax, zeta in zip(axes[0], zetas):
        f, verdict, held = (np.array(c) for c in zip(*curves[zeta]))
        ax.plot(f, verdict, "k-", label="predicted boundary" + ("" if np.all(np.isnan(held)) else " (the verdict: switching valve)"))
        if not np.all(np.isnan(held)):
            ax.plot(f, held, "k--", lw=1, label="the worse valve gain held")
        group = [r for r in rows if r.zeta == zeta]
        for kind, (marker, colour) in MARKERS.items():
            pts = [r for r in group if r.kind == kind]
            if pts:
                ax.scatter([r.frequency_ratio for r in pts], [r.mass_ratio for r in pts], marker=marker,
                           color=colour, s=36, label=f"observed {trip if kind == 'tripped' else kind}", zorder=3)
        bad = [r for r in group if r.decisive and not r.agrees]
        if bad:
            ax.scatter([r.frequency_ratio for r in bad], [r.mass_ratio for r in bad], s=160, facecolors="none",
                       edgecolors="k", linewidths=1.2, label="disagrees with the prediction", zorder=4)
        band = [r for r in group if not r.decisive]
        if band:
            ax.scatter([r.frequency_ratio for r in band], [r.mass_ratio for r in band], s=110, facecolors="none",
                       edgecolors="tab:gray", linestyle=":", label="predicted within +-0.05 1/s", zorder=4)
        ax.set_xscale("log")
        ax.set_xlabel("frequency ratio f/F")
        ax.set_title(f"zeta = {zeta:g}")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("mass ratio m1/m")
    handles = {}
    for ax in axes[0]:
        for h, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, h)
    fig.legend(handles.values(), handles.keys(), loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("data", help="write the grid sweeps' data files")
    rep = sub.add_parser("report", help="a grid sweep's runs against the prediction")
    rep.add_argument("sweep", type=Path)
    rep.add_argument("--out", type=Path, help="the sweep's output folder (default results/sweeps/<name>)")
    rep.add_argument("--figure", type=Path)
    rep.add_argument("--dense", type=int, default=0, metavar="N",
                     help="draw the boundary at N frequency ratios across the grid's range as well as its own "
                          "(the full loop's: some 30 s each per damping); default: the grid's own only")
    args = parser.parse_args()
    if args.command == "data":
        for p in write_data():
            print(p.relative_to(ROOT))
        return 0
    from ves_cosim.stability_grid import agreement, evaluate
    from ves_cosim.sweep import read_sweep
    sweep = read_sweep(args.sweep)
    out = args.out or sweep.default_output()
    rows = evaluate(args.sweep, out / "summary.csv")
    print("\n".join(report_lines(sweep.name, rows, agreement(rows))))
    if args.figure:
        grid = sorted({r.frequency_ratio for r in rows})
        if args.dense:
            curves = dense_boundary(rows, sorted(set(np.geomspace(grid[0], grid[-1], args.dense).round(6)) | set(grid)))
        else:
            curves = grid_boundary(rows)
        idealised = all(math.isnan(r.held_gain) for r in rows)
        trip = "stopped at the divergence bound" if idealised else "tripped a safety check (after growing)"
        figure(args.figure, sweep.description, rows, curves, trip)
        print(f"\nfigure: {args.figure}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main())
