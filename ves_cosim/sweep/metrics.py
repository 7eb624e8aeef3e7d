"""What a run yields for the summary table: metrics of its recorded variables.

Every metric names one or more recorded variables (ranges such as ``pose[1:6]`` allowed)
and, optionally, ``after_s``: only the samples from that time on count. The kinds:

- ``peak``: the largest magnitude, max |y|; ``max``, ``min``, ``mean``; ``rms``: the root
  mean square; ``final``: the last recorded value. With several variables, ``peak``,
  ``max`` and ``rms`` give the largest over them and ``min`` the smallest; ``mean`` and
  ``final`` take one variable; ``peak`` and ``rms`` with ``norm = true`` take the
  variables as one vector and give its magnitude's largest value or RMS (the distance an
  end effector moves, ``ee.pose[1:3]``, rather than its largest coordinate);
- ``growth``: the growth rate of the envelope (components/stability/envelope.py, with its
  options ``band_hz``, ``window_s``, ``settle_s``, ``floor``), the largest over the variables;
  two more columns, ``<name>.class`` (``tripped`` when a stop condition ended the run, else
  ``growing`` if any variable grows, else ``limit cycle`` if any holds one, else
  ``decaying``) and ``<name>.growing`` (tripped or growing: analysis/critical_mass.py's
  criterion). A variable whose record is too short to fit is skipped; when none fits, the
  rate is +inf for a tripped run and NaN otherwise;
- ``difference``: against the sweep's reference run, ``of = "peak"`` (default) the largest
  |y - y_ref|, ``of = "rms"`` its RMS, on the run's time grid over the times both cover (the
  reference interpolated linearly); ``reference_variables`` name the reference's variables
  when they are not the same names, one per variable. The largest over the variables;
- ``fidelity``: the report 4.3 comparison's figures of the run against the sweep's
  reference run, the direct simulation of the same point (:mod:`.fidelity`: the worst peak
  ratio, the lowest correlation, the residual's frequency and damping errors, the goal met);
- ``stability``: the run's stability prediction (ves_cosim/stability.py, what ``ves-cosim
  stability`` prints and the run's manifest holds), made from the run's scenario before it
  runs, so a run that fails or stops has it too; no variables. Columns ``<name>`` (the least
  stable mode's growth rate, 1/s; NaN when there is no verdict), ``<name>.verdict``
  (``stable``, ``unstable``, ``cannot predict``, ``not applicable``), ``<name>.frequency_hz``
  and ``<name>.critical_scale`` (the margin: the factor on the payload's mass properties at
  which the loop loses stability).

Metrics are computed for runs that ended ok, terminated or stopped (from the rows recorded
up to the stop); a failed or interrupted run has none but its stability prediction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

KINDS = ("peak", "max", "min", "mean", "rms", "final", "growth", "difference", "fidelity", "stability")
#: the kinds that take one variable only
SINGLE = ("mean", "final", "fidelity")
#: the kinds that compare the run with the sweep's reference run
AGAINST_REFERENCE = ("difference", "fidelity")
#: options each kind takes beyond ``variable(s)``, ``name``, ``kind`` and ``after_s``
OPTIONS = {"growth": ("band_hz", "window_s", "settle_s", "floor"),
           "difference": ("reference_variables", "of"), "peak": ("norm",), "rms": ("norm",),
           "fidelity": ("reference_variables", "still")}
#: the kinds that read no recorded variable
UNRECORDED = ("stability",)


@dataclass(frozen=True)
class Metric:
    name: str
    kind: str
    variables: tuple[str, ...]          #: as the sweep file writes them (ranges unexpanded)
    after_s: float | None = None
    options: dict = field(default_factory=dict)

    def columns(self) -> list[str]:
        """The summary-table columns this metric fills."""
        if self.kind == "growth":
            return [self.name, f"{self.name}.class", f"{self.name}.growing"]
        if self.kind == "fidelity":
            from .fidelity import columns
            return columns(self.name)
        if self.kind == "stability":
            return [self.name] + [f"{self.name}.{c}" for c in ("verdict", "frequency_hz", "critical_scale")]
        return [self.name]

    def reference_variables(self) -> list[str] | None:
        """The reference's variables it compares with: its ``reference_variables``, else the
        run's own names (``difference``) or the direct simulation's end-effector pose
        (``fidelity``, :data:`.fidelity.DEFAULT_REFERENCE`)."""
        given = self.options.get("reference_variables")
        if given or self.kind != "fidelity":
            return given
        from .fidelity import DEFAULT_REFERENCE
        return DEFAULT_REFERENCE

    def as_dict(self) -> dict:
        return {"name": self.name, "kind": self.kind, "variables": list(self.variables), "after_s": self.after_s,
                "options": {k: list(v) if isinstance(v, tuple) else v for k, v in self.options.items()}}


class Signals:
    """Recorded results by name: ``time`` and one array per variable (a structured array
    as ``master.simulate`` returns, or a mapping). ``names`` expands a variable as the
    sweep file writes it (``pose[1:6]``, a bare vector) into the recorded names."""

    def __init__(self, data):
        if isinstance(data, np.ndarray):
            self._columns = {n: np.asarray(data[n], float) for n in data.dtype.names}
        else:
            self._columns = {n: np.asarray(v, float) for n, v in data.items()}
        self.time = self._columns.get("time", np.zeros(0))

    def names(self, variable: str) -> list[str]:
        from master.names import expand
        return expand(variable, self._columns)

    def __getitem__(self, name: str) -> np.ndarray:
        return self._columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self._columns


def _window(t: np.ndarray, after_s: float | None) -> np.ndarray:
    return np.ones(t.shape, bool) if after_s is None else t >= after_s


def compute(metric: Metric, run: Signals, tripped: bool = False, reference: Signals | None = None) -> dict:
    """The columns of ``metric`` for one run (``tripped``: a stop condition ended it).
    Raises ``ValueError`` when the metric cannot be computed (a variable not recorded, no
    samples after ``after_s``), with the reason."""
    names = [n for v in metric.variables for n in _names(run, v)]
    keep = _window(run.time, metric.after_s)
    if metric.kind == "growth":
        return _growth(metric, run, names, keep, tripped)
    if not np.any(keep):
        raise ValueError(f"no samples after t = {metric.after_s:g} s")
    if metric.kind == "difference":
        return {metric.name: _difference(metric, run, names, keep, reference)}
    if metric.kind == "fidelity":
        from . import fidelity
        given = metric.reference_variables()
        ref_names = [n for v in given for n in _names(reference, v)] if reference is not None else []
        still = [n for v in metric.options.get("still", []) for n in _names(run, v)]
        return fidelity.compute(metric.name, run, reference, names, ref_names, still)
    values = [run[n][keep] for n in names]
    if metric.options.get("norm"):
        values = [np.sqrt(np.sum(np.square(values), axis=0))]
    if metric.kind == "peak":
        value = max(float(np.max(np.abs(y))) for y in values)
    elif metric.kind == "max":
        value = max(float(np.max(y)) for y in values)
    elif metric.kind == "min":
        value = min(float(np.min(y)) for y in values)
    elif metric.kind == "rms":
        value = max(float(np.sqrt(np.mean(np.square(y)))) for y in values)
    elif metric.kind == "mean":
        value = float(np.mean(values[0]))
    else:   # final
        value = float(values[0][-1])
    return {metric.name: value}


def _names(signals: Signals, variable: str) -> list[str]:
    try:
        return signals.names(variable)
    except (KeyError, ValueError) as exc:
        raise ValueError(f"'{variable}' is not recorded ({exc.args[0] if exc.args else exc})") from None


def _growth(metric: Metric, run: Signals, names: list[str], keep: np.ndarray, tripped: bool) -> dict:
    from components.stability.envelope import envelope_growth
    opts = dict(metric.options)
    if "band_hz" in opts:
        opts["band_hz"] = tuple(opts["band_hz"])
    fits = []
    for n in names:
        try:
            fits.append(envelope_growth(run.time[keep], run[n][keep], tripped=tripped, **opts))
        except ValueError:      # too short a record to fit (a run that tripped early)
            pass
    rate = max((g.rate_per_s for g in fits), default=math.inf if tripped else math.nan)
    kinds = {g.kind for g in fits}
    if tripped:
        kind = "tripped"
    elif not fits:
        kind = "no fit"
    else:
        kind = next(k for k in ("growing", "limit cycle", "decaying") if k in kinds)
    return {metric.name: float(rate), f"{metric.name}.class": kind,
            f"{metric.name}.growing": bool(tripped or kind == "growing")}


def _difference(metric: Metric, run: Signals, names: list[str], keep: np.ndarray,
                reference: Signals | None) -> float:
    if reference is None:
        raise ValueError("the reference run has no results")
    given = metric.reference_variables()
    ref_names = [n for v in given for n in _names(reference, v)] if given else names
    if len(ref_names) != len(names):
        raise ValueError(f"{len(names)} variable(s) against {len(ref_names)} of the reference")
    t = run.time
    inside = keep & (t >= reference.time[0] - 1e-12) & (t <= reference.time[-1] + 1e-12)
    if not np.any(inside):
        raise ValueError("the run and its reference share no time")
    of = metric.options.get("of", "peak")
    worst = 0.0
    for n, r in zip(names, ref_names):
        if r not in reference:
            raise ValueError(f"the reference does not record '{r}'")
        d = run[n][inside] - np.interp(t[inside], reference.time, reference[r])
        worst = max(worst, float(np.max(np.abs(d)) if of == "peak" else np.sqrt(np.mean(d * d))))
    return worst


def stability_columns(metric: Metric, prediction: dict | None) -> dict:
    """The columns of a ``stability`` metric from a prediction's manifest entry
    (:meth:`ves_cosim.stability.Prediction.as_dict`); None: the scenario did not load."""
    if prediction is None:
        return {c: math.nan for c in metric.columns()} | {f"{metric.name}.verdict": "no scenario"}

    def number(key):
        v = prediction.get(key)
        return math.nan if v is None else float(v)
    return {metric.name: number("growth_per_s"), f"{metric.name}.verdict": prediction["status"],
            f"{metric.name}.frequency_hz": number("frequency_hz"),
            f"{metric.name}.critical_scale": number("critical_scale")}
