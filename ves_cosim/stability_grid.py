"""The validation grids of the stability prediction: each run of a grid sweep beside the
prediction for its point (README "Results", issue 20).

Two loops, one sweep file each (``sweeps/stability_grid_*.toml``), over the mass ratio
m1/m x the frequency ratio f/F at two dampings:

* **(a) appendix E's idealised loop** (an ``admittance`` and a ``payload`` instance): the
  prediction is E.9's transition matrix at the point
  (:func:`components.stability.acceleration_feedback.idealised_growth_rate`), the boundary
  the critical mass ratio of its spectral radius;
* **(b) the full VES loop with a rigid mass on the sensor** (a controller in admittance
  mode): the prediction is ``ves-cosim stability``'s verdict (:func:`.stability.predict`:
  the valve switching its gain with the sign of its current, whose describing function is
  the mean of the two gains), the boundary its critical payload scale times the point's
  mass ratio. Beside it, the worse of the two gains held alone (the bracket a leg moving
  one way would see; the verdict of the model's first version).

What a point is (mass ratio, f/F, zeta, gravity) is read from the point's scenario through
the components' typed parameters (``ves_cosim/parameters.py``), never from the sweep's
column names.

**The observed class** is the sweep's growth metric (components/stability/envelope.py):
``decaying``, ``growing``, ``tripped`` (a stop condition ended the run: the full loop's
safety checks, the idealised loop's divergence bound) or ``limit cycle`` (a saturation
holds the oscillation). A run is observed unstable when it grows, holds a limit cycle, or
tripped with a positive envelope growth rate before the trip; tripped and limit-cycle runs
are counted apart as well. Predicted and observed are compared where the predicted growth
rate lies outside +-:data:`BAND` per second (inside it, a finite run says nothing).

The full loop's grids name their emulated bases and plate stacks as data files
(``sweeps/data/stability_grid/``): :func:`data_file_text` writes each from its name.
"""
from __future__ import annotations

import dataclasses
import math
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from components.controller.admittance import AdmittanceParams
from components.controller.core import ControllerParams
from components.payload.core import PayloadParams
from components.stability import acceleration_feedback as af
from components.stability.leg_loop import DIRECTIONS, SWITCHING
from components.stability.ves_loop import LoopModel, LoopParameters

from .parameters import instance_parameters
from .paths import PROJECT_DIR
from .stability_points import base_model_text, control_rate_hz, mounting_text, plate_split

__all__ = ["BAND", "NEAR", "DATA_DIR", "GridRow", "Agreement", "data_file_text", "data_files_named",
           "evaluate", "agreement", "with_held_gain", "idealised_boundary", "full_loop_boundaries"]

#: Predicted growth rates within +-BAND 1/s are too slow for a run to tell (issue 20)
BAND = 0.05
#: "Near the boundary": within this fraction of the predicted critical mass ratio
NEAR = 0.2
DATA_DIR = PROJECT_DIR / "sweeps" / "data" / "stability_grid"

_BASE = re.compile(r"base_(?P<mass>[0-9.]+)kg_f(?P<fr>[0-9.]+)_zeta(?P<zeta>[0-9.]+)\.toml")
_PLATES = re.compile(r"plates_(?P<m1>[0-9.]+)kg\.toml")


def data_file_text(name: str) -> str:
    """The text of a grid data file from its name: ``base_<m>kg_f<f/F>_zeta<zeta>.toml``, a
    decoupled base of mass m at F = f / (f/F) (f the rigid-mass scenarios' control rate), or
    ``plates_<m1>kg.toml``, the built-in mounting file with the sensor top plate and the
    adapter plate making up m1 (ves_cosim/stability_points.py)."""
    header = f"# {name}: written by `python analysis/stability_grid.py data` from its name (ves_cosim/stability_grid.py)\n"
    m = _BASE.fullmatch(name)
    if m:
        return header + base_model_text(float(m["fr"]), float(m["zeta"]), float(m["mass"]), control_rate_hz())
    m = _PLATES.fullmatch(name)
    if m:
        return (header + f"# the built-in mounting file with plates of {float(m['m1']):g} kg in all\n"
                + mounting_text(*plate_split(float(m["m1"]))))
    raise ValueError(f"{name}: not a grid data file name (base_<m>kg_f<f/F>_zeta<zeta>.toml or plates_<m1>kg.toml)")


def data_files_named(sweep_path: Path) -> list[str]:
    """The grid data files a sweep file names (its text, so before they exist)."""
    text = Path(sweep_path).read_text(encoding="utf-8")
    return sorted(set(re.findall(r"stability_grid/([A-Za-z0-9_.]+\.toml)", text)))


@dataclass(frozen=True)
class GridRow:
    """One run of a grid beside its prediction."""

    index: int
    mass_ratio: float
    frequency_ratio: float
    zeta: float
    gravity: bool
    base_mass: float                    #: the emulated base's translational mass, kg
    predicted: float                    #: growth rate of the least stable mode, 1/s (the verdict's)
    predicted_hz: float                 #: its frequency (nan for the idealised loop)
    held_gain: float                    #: the full loop with the worse valve gain held, 1/s (nan for (a))
    status: str                         #: the run's
    observed: float                     #: the envelope's growth rate, 1/s (nan: no fit)
    kind: str                           #: the growth metric's class, or the run's status if it has none
    boundary: float = math.nan          #: predicted critical m1/m at this f/F and zeta
    held_boundary: float = math.nan     #: ... with the worse valve gain held

    @property
    def decisive(self) -> bool:
        return abs(self.predicted) > BAND

    @property
    def observed_unstable(self) -> bool | None:
        """Grows, holds a limit cycle, or grew until a stop condition; None: no verdict."""
        if self.kind in ("growing", "limit cycle"):
            return True
        if self.kind == "decaying":
            return False
        if self.kind == "tripped" and not math.isnan(self.observed):
            return self.observed > 0.0
        return None

    @property
    def agrees(self) -> bool:
        return self.observed_unstable is (self.predicted > 0.0)

    @property
    def near_boundary(self) -> bool:
        return abs(self.mass_ratio - self.boundary) <= NEAR * self.boundary


def _uniform(v: np.ndarray, what: str) -> float:
    """The one value of a quantity every coordinate of a grid's base shares."""
    if not np.allclose(v, v[0], rtol=1e-9, atol=0.0):
        raise ValueError(f"the base's {what} differs between coordinates ({v}): not a grid point")
    return float(v[0])


def _base(model, coordinates: int) -> tuple[float, float, float]:
    """(translational mass, natural frequency Hz, damping ratio) of a decoupled physical base
    whose first ``coordinates`` share one frequency and damping."""
    M, C, K = (np.asarray(x, float) for x in (model.M, model.C, model.K))
    for name, X in (("M", M), ("C", C), ("K", K)):
        if np.any(X - np.diag(np.diag(X))):
            raise ValueError(f"the base's {name} is not diagonal: not a decoupled grid point")
    m, c, k = (np.diag(X)[:coordinates] for X in (M, C, K))
    return (_uniform(m[:3], "mass"), _uniform(np.sqrt(k / m) / (2 * math.pi), "natural frequency"),
            _uniform(c / (2 * np.sqrt(k * m)), "damping ratio"))


def _idealised(typed: dict) -> dict:
    base = next(p for p in typed.values() if isinstance(p, AdmittanceParams))
    mass = next(p for p in typed.values() if isinstance(p, PayloadParams))
    m, F, zeta = _base(base.model, 3)     # the payload's mass acts in x, y and z alike
    f = 1.0 / base.period_s
    ratio = mass.mass_kg / m
    return {"mass_ratio": ratio, "frequency_ratio": f / F, "zeta": zeta, "gravity": False, "base_mass": m,
            "predicted": af.idealised_growth_rate(ratio, f / F, zeta, f), "predicted_hz": math.nan,
            "held_gain": math.nan}


def _full_loop(scenario, controller: ControllerParams) -> tuple[dict, LoopParameters]:
    from .stability import loop_parameters, predict
    params, _ = loop_parameters(scenario)
    m, F, zeta = _base(controller.admittance.model, 6)
    m1 = sum(params.robot.plate_masses_kg) + params.robot.model.total_mass
    prediction = predict(scenario)
    verdict, held = prediction.verdict, prediction.held
    return ({"mass_ratio": m1 / m, "frequency_ratio": 1.0 / (controller.period_s * F), "zeta": zeta,
             "gravity": bool(params.robot.gravity), "base_mass": m, "predicted": verdict.growth_per_s,
             "predicted_hz": verdict.frequency_hz, "held_gain": held.growth_per_s}, params)


def idealised_boundary(frequency_ratio: float, zeta: float) -> float:
    """E.9's critical mass ratio at f/F and zeta."""
    return af.critical_mass_ratio(zeta, frequency_ratio)


def full_loop_boundaries(params: LoopParameters, mass_ratio: float) -> dict:
    """The full loop's critical m1/m (``params``' payload is ``mass_ratio``): the verdict's
    (the switching valve), each valve gain held alone, and the lower of those."""
    model = LoopModel(params)
    out = {d: model.critical_scale(d, rel_tol=1e-5) * mass_ratio for d in (SWITCHING, *DIRECTIONS)}
    out["verdict"] = out[SWITCHING]
    out["held"] = min(out[d] for d in DIRECTIONS)
    return out


def _observed(row: dict, metric: str) -> tuple[float, str]:
    rate = row.get(metric, "")
    kind = row.get(f"{metric}.class", "") or row["status"]
    return (float(rate) if rate not in ("", None) else math.nan), kind


def evaluate(sweep_path: Path, summary_path: Path, boundaries: bool = True) -> list[GridRow]:
    """Every run of a grid sweep (its ``summary.csv``) beside the prediction for its point;
    with ``boundaries``, the predicted critical m1/m at its f/F and zeta too (the full loop's
    costs a few seconds per (f/F, zeta); without, nan)."""
    from master.scenario import Scenario
    from .sweep import read_sweep
    from .sweep.summary import read_table
    from .sweep.task import components_for
    sweep = read_sweep(sweep_path)
    metric = next(m.name for m in sweep.metrics if m.kind == "growth")
    table = {int(r["index"]): r for r in read_table(Path(summary_path))}
    components = components_for(None)
    rows, groups = [], {}
    for point in sweep.points():
        if point.index not in table:
            continue
        scenario = Scenario.from_spec(sweep.spec_of(point), components)
        typed = {n: instance_parameters(scenario, n) for n in scenario.instances}
        controller = next((p for p in typed.values() if isinstance(p, ControllerParams)), None)
        if controller is None:
            values, params = _idealised(typed), None
        else:
            values, params = _full_loop(scenario, controller)
        rate, kind = _observed(table[point.index], metric)
        row = GridRow(point.index, **values, status=table[point.index]["status"], observed=rate, kind=kind)
        key = (round(row.frequency_ratio, 9), round(row.zeta, 9), row.gravity)
        if not boundaries:
            groups[key] = {"verdict": math.nan, "held": math.nan}
        elif key not in groups:         # the boundary once per (f/F, zeta)
            if params is None:
                groups[key] = {"verdict": idealised_boundary(row.frequency_ratio, row.zeta), "held": math.nan}
            else:
                groups[key] = full_loop_boundaries(params, row.mass_ratio)
        rows.append(dataclasses.replace(row, boundary=groups[key]["verdict"], held_boundary=groups[key]["held"]))
    return rows


@dataclass(frozen=True)
class Agreement:
    """How a grid's runs compare with their predictions."""

    points: int
    near_boundary: int                  #: within NEAR of the predicted boundary
    decisive: int                       #: predicted growth rate outside +-BAND
    agreeing: int                       #: of the decisive ones
    classes: dict                       #: observed class -> count
    disagreements: tuple                #: the decisive rows that disagree
    undecided: tuple                    #: decisive rows without an observed verdict (failed, no fit)

    @property
    def fraction(self) -> float:
        return self.agreeing / self.decisive if self.decisive else math.nan


def with_held_gain(rows: list[GridRow]) -> list[GridRow]:
    """The full loop's rows as the model with the worse valve gain held predicts them."""
    return [dataclasses.replace(r, predicted=r.held_gain, boundary=r.held_boundary) for r in rows]


def agreement(rows: list[GridRow]) -> Agreement:
    decisive = [r for r in rows if r.decisive]
    return Agreement(len(rows), sum(r.near_boundary for r in rows), len(decisive),
                     sum(r.agrees for r in decisive), dict(Counter(r.kind for r in rows)),
                     tuple(r for r in decisive if r.observed_unstable is not None and not r.agrees),
                     tuple(r for r in decisive if r.observed_unstable is None))
