"""The validation grids of the stability prediction (sweeps/stability_grid_*.toml): the
co-simulated runs against the prediction at their points (README "Results", issue 20).

The full grids are studies; the slow tier runs eight points of each loop whose predicted
growth rate lies outside +-0.05 1/s and holds each to its prediction."""
from __future__ import annotations

import math
import re
import tomllib

import numpy as np
import pytest

from conftest import ROOT
from components.controller.admittance import load_admittance_model
from components.stewart.mounting import load_mounting
from ves_cosim.cli import main
from ves_cosim.stability_grid import (BAND, DATA_DIR, GridRow, agreement, data_file_text, data_files_named,
                                      evaluate, with_held_gain)
from ves_cosim.stability_points import FZ_CAPACITY_N, control_rate_hz
from ves_cosim.sweep import read_sweep

IDEALISED = ROOT / "sweeps" / "stability_grid_idealised.toml"
FULL_LOOP = ROOT / "sweeps" / "stability_grid_full_loop.toml"
FULL_LOOP_GRAVITY = ROOT / "sweeps" / "stability_grid_full_loop_gravity.toml"
GRIDS = (IDEALISED, FULL_LOOP, FULL_LOOP_GRAVITY)


def test_the_grid_data_files_are_what_their_names_say():
    named = {n for g in GRIDS for n in data_files_named(g)}
    assert named == {p.name for p in DATA_DIR.glob("*.toml")}
    for name in named:
        path = DATA_DIR / name
        assert path.read_text(encoding="utf-8") == data_file_text(name), f"{name}: rerun analysis/stability_grid.py data"
        if name.startswith("base_"):
            mass, fr, zeta = (float(x) for x in name[5:-5].replace("kg_f", " ").replace("_zeta", " ").split())
            model = load_admittance_model(path)
            m, c, k = (np.diag(x) for x in (model.M, model.C, model.K))
            np.testing.assert_allclose(m, [mass] * 3 + [mass / 2] * 3, rtol=1e-12)
            np.testing.assert_allclose(np.sqrt(k / m) / (2 * math.pi), control_rate_hz() / fr, rtol=1e-12)
            np.testing.assert_allclose(c / (2 * np.sqrt(k * m)), zeta, rtol=1e-12)
        else:
            mounting = load_mounting(path)
            m1 = float(name[len("plates_"):-len("kg.toml")])
            assert mounting.top_plate.mass_kg + mounting.adapter_plate.mass_kg == pytest.approx(m1, rel=1e-12)


def test_with_gravity_the_heaviest_mass_weighs_less_than_the_sensors_fz_capacity():
    (grid,) = tomllib.loads(FULL_LOOP_GRAVITY.read_text(encoding="utf-8"))["grid"]
    assert grid["keys"] == ["robot.adapter_plate.mass", "robot.mounting.file", "controller.mounting.file"]
    for adapter, robot_file, controller_file in grid["values"]:
        assert robot_file == controller_file        # the gravity compensation knows the plates
        m1 = load_mounting(ROOT / "scenarios" / robot_file["path"]).top_plate.mass_kg + adapter
        assert m1 == pytest.approx(float(re.search(r"plates_([0-9.]+)kg", robot_file["path"])[1]), rel=1e-12)
        assert m1 * 9.81 <= FZ_CAPACITY_N, m1


def _row(predicted, kind, observed=math.nan, mass_ratio=1.0, boundary=1.0, held_gain=math.nan):
    return GridRow(0, mass_ratio, 10.0, 0.1, False, 100.0, predicted, math.nan, held_gain, "ok", observed, kind,
                   boundary)


def test_what_counts_as_observed_unstable_and_as_agreeing():
    assert _row(1.0, "growing").agrees and _row(-1.0, "decaying").agrees
    assert not _row(1.0, "decaying").agrees and not _row(-1.0, "limit cycle").agrees
    # a stop condition after growth is growth; one without a fitted rate says nothing
    assert _row(1.0, "tripped", observed=0.3).agrees and not _row(1.0, "tripped", observed=-0.3).agrees
    assert _row(1.0, "tripped").observed_unstable is None and _row(1.0, "failed").observed_unstable is None
    assert not _row(0.9 * BAND, "growing").decisive and _row(-1.1 * BAND, "growing").decisive
    assert _row(1.0, "growing", mass_ratio=1.2).near_boundary and not _row(1.0, "growing", mass_ratio=1.21).near_boundary
    a = agreement([_row(1.0, "growing"), _row(-1.0, "growing"), _row(0.0, "decaying"), _row(1.0, "failed")])
    assert (a.points, a.decisive, a.agreeing, len(a.disagreements), len(a.undecided)) == (4, 3, 1, 1, 1)
    # the full loop's bracket: the worse valve gain held is the prediction
    m = agreement(with_held_gain([_row(-0.3, "decaying", held_gain=0.1), _row(-0.3, "decaying", held_gain=-0.01)]))
    assert (m.decisive, m.agreeing, len(m.disagreements)) == (1, 0, 1)


def _sweep(path, out, points=None) -> list[GridRow]:
    """The sweep run (these points, else all) beside the prediction; the boundaries only for
    the whole grid."""
    options = ["--points", ",".join(map(str, points))] if points else []
    assert main(["sweep", str(path), "--out", str(out), "-q", "--workers", "2", *options]) == 0
    return evaluate(path, out / "summary.csv", boundaries=points is None)


#: Eight points of each loop, half predicted decaying and half growing, far from the boundary
#: (indices into the sweeps' points: m1/m, f/F, zeta in the comments)
SLOW_POINTS = {
    IDEALISED: [0, 84, 42, 126,         # 0.5 at f/F 5, 10, 50, 100 (zeta 0.1, 0.5, 0.1, 0.5)
                12, 96, 54, 138],       # 3.0 at the same f/F and zeta
    FULL_LOOP: [1, 51,                  # 0.4 at f/F 25 (zeta 0.1), 25 (zeta 0.3)
                39, 89],                # 2.0 at f/F 200 (zeta 0.1), 200 (zeta 0.3)
    FULL_LOOP_GRAVITY: [21, 71,         # 0.4 at f/F 100 (zeta 0.1, 0.3)
                        49, 99],        # 2.0 at f/F 400 (zeta 0.1, 0.3)
}


@pytest.mark.slow
def test_eight_points_of_each_loop_do_what_the_prediction_says(tmp_path):
    full = []
    for path, points in SLOW_POINTS.items():
        rows = _sweep(path, tmp_path / path.stem, points)
        assert sorted(r.index for r in rows) == sorted(points)
        assert all(r.decisive for r in rows), [(r.index, r.predicted) for r in rows]
        assert sum(r.predicted > 0 for r in rows) == len(points) // 2
        assert all(r.agrees for r in rows), [(r.index, r.predicted, r.observed, r.kind) for r in rows]
        if path != IDEALISED:
            full += rows
    assert len(full) == 8 and {r.gravity for r in full} == {False, True}


def _holds_the_issues_counts(path, rows) -> None:
    """A whole grid: every point run, at least 60, at least 15 within 20 % of the boundary."""
    a = agreement(rows)
    assert sorted(r.index for r in rows) == [p.index for p in read_sweep(path).points()]
    assert a.points >= 60 and a.near_boundary >= 15, (a.points, a.near_boundary)
    assert not a.undecided, [(r.index, r.status, r.kind) for r in a.undecided]


@pytest.mark.study
def test_the_idealised_grid_agrees_wherever_the_prediction_is_decisive(tmp_path):
    rows = _sweep(IDEALISED, tmp_path)
    _holds_the_issues_counts(IDEALISED, rows)
    a = agreement(rows)
    assert a.agreeing == a.decisive, [(r.index, r.predicted, r.observed, r.kind) for r in a.disagreements]


@pytest.fixture(scope="module")
def full_loop_rows(tmp_path_factory) -> list[GridRow]:
    """Both full-loop grids run whole (gravity off, then on), beside their predictions."""
    rows = []
    for path, gravity in ((FULL_LOOP, False), (FULL_LOOP_GRAVITY, True)):
        grid = _sweep(path, tmp_path_factory.mktemp(path.stem))
        _holds_the_issues_counts(path, grid)
        assert {r.gravity for r in grid} == {gravity}
        rows += grid
    return rows


@pytest.mark.study
def test_the_full_loop_verdict_agrees_at_95_percent_of_the_decisive_points(full_loop_rows):
    a = agreement(full_loop_rows)
    assert a.fraction >= 0.95, (a.agreeing, a.decisive, [(r.index, r.gravity, r.predicted, r.observed, r.kind)
                                                         for r in a.disagreements])


@pytest.mark.study
def test_the_held_valve_gain_errs_only_on_the_safe_side(full_loop_rows):
    # the worse gain held alone is the loop of a leg moving one way: stabler runs than it says
    a = agreement(with_held_gain(full_loop_rows))
    assert all(r.predicted > 0 and r.observed_unstable is False for r in a.disagreements), \
        [(r.index, r.gravity, r.predicted, r.observed, r.kind) for r in a.disagreements]
