"""sweeps/critical_mass.toml: analysis/critical_mass.py's search for the full loop's critical
added-mass ratio as a sweep, against the script's bracket (1.499-1.517, README "Results")."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT, load_analysis
from ves_cosim.cli import main
from ves_cosim.sweep import read_sweep
from ves_cosim.sweep.summary import brackets, read_table

SWEEP = ROOT / "sweeps" / "critical_mass.toml"
SCRIPT_BRACKET = (1.499, 1.517)     # analysis/critical_mass.py, 16 s runs (README "Results")


def _run(out, *options) -> list[dict]:
    assert main(["sweep", str(SWEEP), "--out", str(out), "-q", "--workers", "2", *options]) == 0
    return read_table(out / "summary.csv")


@pytest.mark.study
def test_the_sweep_brackets_the_scripts_critical_mass_ratio(tmp_path):
    rows = _run(tmp_path)
    assert len(rows) == len(read_sweep(SWEEP).points())
    ratio = [float(r["mass_ratio"]) for r in rows]
    growing = [r["loop_mode.growing"] == "true" for r in rows]
    assert ratio == sorted(ratio)
    # one boundary: decaying below, growing (or tripping) above
    changes = [i for i in range(len(rows) - 1) if growing[i] != growing[i + 1]]
    assert len(changes) == 1 and not growing[0] and growing[-1], list(zip(ratio, growing))
    low, high = ratio[changes[0]], ratio[changes[0] + 1]
    assert high - low <= 0.025
    assert low < SCRIPT_BRACKET[1] and high > SCRIPT_BRACKET[0], (low, high)
    # the summary's own bracket says the same
    found = brackets(read_sweep(SWEEP), [dict(r, mass_ratio=float(r["mass_ratio"])) for r in rows])
    assert [(f["low"], f["high"]) for f in found] == [(low, high)]


@pytest.mark.slow
def test_either_side_of_the_boundary_by_the_scripts_own_criterion(tmp_path):
    points = read_sweep(SWEEP).points()
    pick = [p.index for p in points if p.columns["mass_ratio"] in (1.45, 1.6)]
    rows = _run(tmp_path, "--points", ",".join(map(str, pick)))
    by = {float(r["mass_ratio"]): r for r in rows}
    # appendix E's limit (E.14) is 1 for a bare zero-order hold; the real loop low-passes the
    # fed-back acceleration (leg servos, filters 1-3, the sensor's filter) and is stable beyond it
    assert by[1.45]["loop_mode.growing"] == "false" and by[1.6]["loop_mode.growing"] == "true", rows
    # the script's criterion applied to the run's own results.csv: the largest rate over
    # the six coordinates, growing in any
    script = load_analysis("critical_mass")
    from components.stability.envelope import envelope_growth
    for ratio, row in by.items():
        data = np.genfromtxt(tmp_path / row["folder"] / "results.csv", delimiter=",", names=True)
        fits = [envelope_growth(data["time"], data[f"controllercommandpose{i}"], band_hz=script.BAND_HZ,
                                settle_s=2.0, floor=script.FLOOR, tripped=row["status"] == "stopped")
                for i in range(1, 7)]
        assert float(row["loop_mode"]) == pytest.approx(max(g.rate_per_s for g in fits), rel=1e-6)
        assert any(g.kind == "growing" for g in fits) == (ratio == 1.6)
