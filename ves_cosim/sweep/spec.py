"""The sweep file: reading and validating it (README "Sweeps").

Every problem is collected and reported at once, each naming the sweep file and the key
(``sweeps/x.toml: grid[1].values: empty``), as a scenario file's are. Beyond the file's own
structure, the overrides are checked against the scenario they make before any run: the
scenario of the first point is built (``Scenario.from_spec``, which resolves and reads the
FMUs), and then, for every dimension, the first point with each of that dimension's other
choices; a problem the scenario validation reports about an overridden key (a parameter
the FMU does not have, a value of the wrong type or outside the FMU's declared range, a
step off the base-step grid) is reported under the sweep file's key that set it. A
problem that only a combination of choices of different dimensions causes is left to the
run, which then fails naming it.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from master.errors import Problem, Problems, ScenarioError
from master.limits import DEFAULT_LIMITS, Limits, read_toml
from master.spec import ScenarioSpec

from . import metrics as m
from .points import Choice, Point, tidy, axis_values, count, product, random_samples

TOP = {"sweep", "overrides", "grid", "cases", "random", "reference", "metrics", "plots", "brackets"}
SWEEP_KEYS = {"scenario", "description", "plots", "output"}
AXIS_KEYS = {"key", "keys", "name", "set", "values", "range", "linspace"}
DISTRIBUTIONS = {"uniform", "log_uniform", "normal", "integers", "choice"}
PLOT_KEYS = {"file", "x", "y", "color", "title", "xlabel", "ylabel", "logy"}
#: the summary table's own columns (README "Sweeps"); parameters and metrics may not take them
FIXED_COLUMNS = ("index", "status", "message", "wall_s", "host", "folder", "key")
#: more points than this are refused: a product of axes that large is a typo, not a study
MAX_POINTS = 100_000


@dataclass(frozen=True)
class Reference:
    spec: ScenarioSpec                  #: the reference scenario with its own overrides
    passed: tuple[str, ...]             #: the point's override keys it also takes
    renamed: tuple[tuple[str, str], ...] = ()   #: (the point's key, the reference's key) it takes renamed


@dataclass(frozen=True)
class Plot:
    file: str
    x: str
    y: tuple[str, ...]
    color: str | None = None            #: a map: x and y parameters, the colour a metric
    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    logy: bool = False


@dataclass(frozen=True)
class Bracket:
    over: str
    metric: str


@dataclass(frozen=True)
class SweepFile:
    """A validated sweep file (:func:`read_sweep`)."""

    path: Path
    description: str
    base: ScenarioSpec
    overrides: dict
    dimensions: list
    metrics: tuple
    reference: Reference | None
    plots: tuple
    brackets: tuple
    run_plots: bool
    output: Path | None
    parameter_columns: tuple = field(default=())

    @property
    def name(self) -> str:
        return self.path.stem

    def points(self) -> list[Point]:
        return product(self.dimensions)

    def spec_of(self, point: Point) -> ScenarioSpec:
        """The scenario of a point: the base with the sweep's and the point's overrides."""
        return self.base.with_overrides({**self.overrides, **point.overrides}, name=f"{self.name}_{point.index:04d}")

    def reference_of(self, point: Point) -> ScenarioSpec | None:
        if self.reference is None:
            return None
        given = {**self.overrides, **point.overrides}
        passed = {k: v for k, v in given.items() if k in self.reference.passed}
        passed.update({theirs: given[ours] for ours, theirs in self.reference.renamed if ours in given})
        return self.reference.spec.with_overrides(passed)

    def metric_columns(self) -> list[str]:
        return [c for metric in self.metrics for c in metric.columns()]

    def default_output(self) -> Path:
        return self.output if self.output is not None else Path("results") / "sweeps" / self.name


def canonical(key: str, spec: ScenarioSpec) -> str:
    """An override key in the long form the scenario validation names problems by:
    ``robot.gravity`` -> ``instances.robot.parameters.gravity``."""
    head = key.split(".", 1)[0]
    if head in spec.instance_names and head not in ("simulation", "parameters", "instances", "record", "output",
                                                    "plots", "connections") and "." in key:
        return f"instances.{head}.parameters.{key.split('.', 1)[1]}"
    return key


def _quoted(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else f'"{key}"'


class _Reader:
    def __init__(self, path: Path, limits: Limits):
        self.path, self.limits = path, limits
        self.problems = Problems(str(path))
        self.base: ScenarioSpec | None = None
        self.metric_keys: dict[str, str] = {}       #: metric name -> its variable(s) key

    def add(self, key: str, message: str) -> None:
        self.problems.add(key, message)

    # -- small typed readers ------------------------------------------------------------------
    def table(self, data, key: str) -> dict:
        if not isinstance(data, dict):
            self.add(key, f"must be a table, got {type(data).__name__}")
            return {}
        return data

    def tables(self, data, key: str) -> list[dict]:
        if data is None:
            return []
        if not isinstance(data, list) or not all(isinstance(x, dict) for x in data):
            self.add(key, f"must be an array of tables ([[{key}]])")
            return []
        return data

    def string(self, table: dict, key: str, where: str, required: bool = False) -> str | None:
        v = table.get(key)
        if v is None:
            if required:
                self.add(f"{where}.{key}" if where else key, "missing")
            return None
        if not isinstance(v, str) or not v:
            self.add(f"{where}.{key}" if where else key, f"must be a non-empty string, got {v!r}")
            return None
        return v

    def number(self, v, key: str, positive: bool = False) -> float | None:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.add(key, f"must be a finite number, got {v!r}")
            return None
        if positive and v <= 0:
            self.add(key, f"must be > 0, got {v!r}")
            return None
        return float(v)

    def numbers(self, v, key: str, n: int) -> list[float] | None:
        if not isinstance(v, list) or len(v) != n:
            self.add(key, f"must be a list of {n} numbers, got {v!r}")
            return None
        out = [self.number(x, f"{key}[{i}]") for i, x in enumerate(v)]
        return None if any(x is None for x in out) else out

    # -- the sections ---------------------------------------------------------------------------
    def read(self) -> SweepFile:
        text, data, problem = read_toml(self.path, "sweep file", self.limits)
        if problem is not None:
            raise ScenarioError(problem)
        self.problems.unknown_keys(data, TOP, "")
        sweep = self.table(data.get("sweep", {}), "sweep")
        self.problems.unknown_keys(sweep, SWEEP_KEYS, "sweep")
        scenario = self.string(sweep, "scenario", "sweep", required=True)
        if scenario is not None:
            self.base = self._scenario(scenario, "sweep.scenario")
        description = self.string(sweep, "description", "sweep") or ""
        run_plots = sweep.get("plots", False)
        if not isinstance(run_plots, bool):
            self.add("sweep.plots", f"must be true or false, got {run_plots!r}")
        output = self.string(sweep, "output", "sweep")
        output = (self.path.parent / output) if output else None

        overrides = self.table(data.get("overrides", {}), "overrides")
        where_fixed = {k: f"overrides.{_quoted(k)}" for k in overrides}
        self._structure(overrides, where_fixed)

        dimensions = []         # in the order the file declares them: the first varies slowest
        for section in (k for k in data if k in ("grid", "cases", "random")):
            if section == "grid":
                dims = [self._axis(axis, f"grid[{i}]") for i, axis in enumerate(self.tables(data["grid"], "grid"))]
            elif section == "cases":
                dims = [self._cases(data["cases"])]
            else:
                dims = [self._random(self.table(data["random"], "random"))]
            dimensions += [d for d in dims if d is not None]
        if not any(k in data for k in ("grid", "cases", "random")):
            self.add("", "declares no points: give [[grid]] axes, [[cases]] or [random] samples")
        self._conflicts(dimensions, overrides)
        columns = []
        for dim in dimensions:
            for c in dim[0].columns if dim else ():
                if c in columns:
                    self.add("", f"the column '{c}' is declared by two dimensions")
                columns.append(c)
        for c in columns:
            if c in FIXED_COLUMNS:
                self.add("", f"a parameter may not be named '{c}', a column of the summary table's own")
        n = count(dimensions) if dimensions else 0
        if n > MAX_POINTS:
            self.add("", f"declares {n} points, more than {MAX_POINTS}: a product of axes this large is refused")

        reference = self._reference(data.get("reference"), overrides) if "reference" in data else None
        metrics = self._metrics(data.get("metrics"), columns, "reference" in data)
        metric_columns = [c for metric in metrics for c in metric.columns()]
        plots = self._plots(data.get("plots"), columns, metric_columns)
        brackets = self._brackets(data.get("brackets"), columns, metric_columns)
        sweep_file = SweepFile(self.path, description, self.base, dict(overrides), dimensions, tuple(metrics),
                               reference, tuple(plots), tuple(brackets), run_plots, output, tuple(columns))
        # the dimensions that read well are checked against the scenario even when others did
        # not, so that one report lists everything
        fixed_ok = not any(p.key.startswith("overrides") for p in self.problems.problems)
        if self.base is not None and dimensions and fixed_ok and n <= MAX_POINTS:
            self._against_scenarios(sweep_file, where_fixed)
        self.problems.raise_if_any()
        return sweep_file

    def _scenario(self, name: str, key: str) -> ScenarioSpec | None:
        path = (self.path.parent / name)
        if not path.is_file():
            self.add(key, f"no scenario file {path}")
            return None
        try:
            return ScenarioSpec.from_file(path, self.limits)
        except ScenarioError as exc:
            self.problems.extend(exc.problems)
            return None

    def _structure(self, overrides: dict, where: dict, spec: ScenarioSpec | None = None) -> bool:
        """Whether the specification takes these override keys (an unknown instance, a key
        under a value that is not a table are refused here, each under its sweep key)."""
        spec = spec or self.base
        if spec is None:
            return False
        ok = True
        for key, value in overrides.items():
            try:
                spec.with_overrides({key: value})
            except ScenarioError as exc:
                ok = False
                for p in exc.problems:
                    self.add(where[key], p.message)
        return ok

    def _axis(self, axis: dict, where: str) -> list[Choice] | None:
        self.problems.unknown_keys(axis, AXIS_KEYS, where)
        given = [k for k in ("values", "range", "linspace") if k in axis]
        if len(given) != 1:
            self.add(where, "give exactly one of values, range = [start, stop, step] or linspace = "
                            f"[start, stop, count] (got {', '.join(given) or 'none'})")
            return None
        values = None
        if "values" in axis:
            if not isinstance(axis["values"], list):
                self.add(f"{where}.values", f"must be a list, got {axis['values']!r}")
            elif not axis["values"]:
                self.add(f"{where}.values", "empty: an axis needs at least one value")
            else:
                values = axis["values"]
        elif "range" in axis:
            r = self.numbers(axis["range"], f"{where}.range", 3)
            if r is not None:
                if r[2] <= 0 or r[1] < r[0]:
                    self.add(f"{where}.range", f"needs start <= stop and a step > 0, got {axis['range']!r}")
                elif (r[1] - r[0]) / r[2] > MAX_POINTS:
                    self.add(f"{where}.range", f"more than {MAX_POINTS} values")
                else:
                    values = axis_values({"range": r})
        else:
            r = self.numbers(axis["linspace"], f"{where}.linspace", 3)
            if r is not None:
                if r[2] != int(r[2]) or not 1 <= r[2] <= MAX_POINTS:
                    self.add(f"{where}.linspace", f"the count must be an integer 1..{MAX_POINTS}, got {r[2]!r}")
                else:
                    values = axis_values({"linspace": r})
        forms = [k for k in ("key", "keys", "set") if k in axis]
        if len(forms) != 1:
            self.add(where, "give exactly one of key (one override), keys (several set together) or name "
                            f"and set (overrides derived from the value) (got {', '.join(forms) or 'none'})")
            return None
        if values is None:
            return None
        vwhere = f"{where}.{given[0]}"
        if "key" in axis:
            key = axis["key"]
            if not isinstance(key, str) or not key:
                self.add(f"{where}.key", f"must be an override key, got {key!r}")
                return None
            name = self.string(axis, "name", where) or key
            wh = {key: f"{where}.key"}
            if not self._structure({key: values[0]}, wh):
                return None
            return [Choice({name: v}, {key: v}, {key: f"{vwhere}[{j}]"}) for j, v in enumerate(values)]
        if "keys" in axis:
            keys = axis["keys"]
            if not isinstance(keys, list) or not keys or not all(isinstance(k, str) and k for k in keys) \
                    or len(set(keys)) != len(keys):
                self.add(f"{where}.keys", f"must be a list of distinct override keys, got {keys!r}")
                return None
            if "name" in axis:
                self.add(f"{where}.name", "an axis of several keys has one column per key; give no name")
            bad = [j for j, v in enumerate(values) if not isinstance(v, list) or len(v) != len(keys)]
            for j in bad:
                self.add(f"{vwhere}[{j}]", f"must be a list of {len(keys)} values, one per key, got {values[j]!r}")
            if bad or not self._structure(dict(zip(keys, values[0])), {k: f"{where}.keys" for k in keys}):
                return None
            return [Choice(dict(zip(keys, v)), dict(zip(keys, v)), {k: f"{vwhere}[{j}]" for k in keys})
                    for j, v in enumerate(values)]
        name = self.string(axis, "name", where, required=True)
        setters = self.table(axis["set"], f"{where}.set")
        if not setters:
            self.add(f"{where}.set", "empty: name the overrides the value sets")
        maps = {}
        for key, how in setters.items():
            kw = f"{where}.set.{_quoted(key)}"
            how = self.table(how, kw)
            self.problems.unknown_keys(how, {"scale", "offset"}, kw)
            scale = self.number(how.get("scale", 1.0), f"{kw}.scale")
            offset = self.number(how.get("offset", 0.0), f"{kw}.offset")
            if scale is not None and offset is not None:
                maps[key] = (scale, offset)
        numeric = [j for j, v in enumerate(values) if isinstance(v, bool) or not isinstance(v, (int, float))]
        for j in numeric:
            self.add(f"{vwhere}[{j}]", f"an axis with set takes numbers, got {values[j]!r}")
        if name is None or numeric or len(maps) != len(setters) or not setters:
            return None
        if not self._structure({k: 0.0 for k in maps}, {k: f"{where}.set.{_quoted(k)}" for k in maps}):
            return None
        return [Choice({name: v}, {k: tidy(a * v + b) for k, (a, b) in maps.items()},
                       {k: f"{vwhere}[{j}] (through {where}.set.{_quoted(k)})" for k in maps})
                for j, v in enumerate(values)]

    def _cases(self, cases) -> list[Choice] | None:
        cases = self.tables(cases, "cases")
        if not cases:
            if isinstance(cases, list):     # not a list of tables: tables() said so
                self.add("cases", "empty: give at least one [[cases]] table")
            return None
        named = any("name" in c for c in cases)
        keys = []
        for c in cases:
            keys += [k for k in c if k != "name" and k not in keys]
        out, ok = [], True
        for j, case in enumerate(cases):
            where = f"cases[{j}]"
            overrides = {k: v for k, v in case.items() if k != "name"}
            if not overrides:
                self.add(where, "empty: a case overrides at least one key")
                ok = False
                continue
            name = self.string(case, "name", where) if "name" in case else ""
            wh = {k: f"{where}.{_quoted(k)}" for k in overrides}
            ok = self._structure(overrides, wh) and ok
            columns = ({"case": name or f"{j}"} if named else {}) | {k: case.get(k, "") for k in keys}
            out.append(Choice(columns, overrides, wh))
        return out if ok else None

    def _random(self, spec: dict) -> list[Choice] | None:
        self.problems.unknown_keys(spec, {"samples", "seed", "parameters"}, "random")
        samples, seed = spec.get("samples"), spec.get("seed")
        ok = True
        if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_POINTS:
            self.add("random.samples", f"must be an integer 1..{MAX_POINTS}, got {samples!r}")
            ok = False
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            self.add("random.seed", f"must be an integer >= 0 (the samples are drawn from it), got {seed!r}")
            ok = False
        params = self.table(spec.get("parameters", {}), "random.parameters")
        if not params:
            self.add("random.parameters", "empty: name the overrides to draw and their distributions")
            ok = False
        for key, dist in params.items():
            kw = f"random.parameters.{_quoted(key)}"
            if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in DISTRIBUTIONS:
                self.add(kw, f"must be one of {{ {' | '.join(sorted(DISTRIBUTIONS))} = [...] }}, got {dist!r}")
                ok = False
                continue
            (kind, args), = dist.items()
            kw = f"{kw}.{kind}"
            if kind == "choice":
                if not isinstance(args, list) or not args:
                    self.add(kw, "must be a non-empty list of values")
                    ok = False
                continue
            r = self.numbers(args, kw, 2)
            if r is None:
                ok = False
            elif kind == "integers" and not all(isinstance(x, int) for x in args):
                self.add(kw, f"must be two integers, got {args!r}")
                ok = False
            elif (kind in ("uniform", "log_uniform", "integers") and r[1] < r[0]) or (kind == "normal" and r[1] <= 0) \
                    or (kind == "log_uniform" and r[0] <= 0):
                self.add(kw, {"normal": "needs [mean, standard deviation > 0]",
                              "log_uniform": "needs [low > 0, high >= low]"}.get(kind, "needs [low, high >= low]")
                         + f", got {args!r}")
                ok = False
        if not ok:
            return None
        wh = {k: f"random.parameters.{_quoted(k)}" for k in params}
        draws = random_samples(params, samples, seed)
        if not self._structure(draws[0], wh):
            return None
        return [Choice(dict(d), dict(d), {k: f"{wh[k]} (sample {j})" for k in d}) for j, d in enumerate(draws)]

    def _conflicts(self, dimensions: list, overrides: dict) -> None:
        seen = {k: "overrides" for k in overrides}
        for i, dim in enumerate(dimensions):
            keys = {k for c in dim for k in c.overrides}
            for k in sorted(keys):
                if k in seen:
                    self.add(next(c.where[k] for c in dim if k in c.where).split("[")[0],
                             f"'{k}' is also set by {seen[k]}: one key, one place")
                seen.setdefault(k, "another dimension" if i else "the first dimension")

    def _reference(self, ref, overrides: dict) -> Reference | None:
        ref = self.table(ref, "reference")
        self.problems.unknown_keys(ref, {"scenario", "pass", "rename", "overrides"}, "reference")
        name = self.string(ref, "scenario", "reference", required=True)
        spec = self._scenario(name, "reference.scenario") if name else None
        passed = ref.get("pass", [])
        if not isinstance(passed, list) or not all(isinstance(k, str) for k in passed):
            self.add("reference.pass", f"must be a list of override keys, got {passed!r}")
            passed = []
        renamed = self.table(ref.get("rename", {}), "reference.rename")
        for ours, theirs in renamed.items():
            if not isinstance(theirs, str) or not theirs:
                self.add(f"reference.rename.{_quoted(ours)}", f"must be the reference's key for it, got {theirs!r}")
        renamed = {k: v for k, v in renamed.items() if isinstance(v, str) and v}
        own = self.table(ref.get("overrides", {}), "reference.overrides")
        if spec is None:
            return None
        if self._structure(own, {k: f"reference.overrides.{_quoted(k)}" for k in own}, spec):
            spec = spec.with_overrides(own)
        return Reference(spec, tuple(passed), tuple(renamed.items()))

    def _metrics(self, data, columns: list[str], has_reference: bool) -> list[m.Metric]:
        out, names = [], set(columns) | set(FIXED_COLUMNS)
        for i, t in enumerate(self.tables(data, "metrics")):
            where = f"metrics[{i}]"
            kind = t.get("kind")
            allowed = {"name", "kind", "variable", "variables", "after_s"} | set(m.OPTIONS.get(kind, ()))
            self.problems.unknown_keys(t, allowed, where)
            name = self.string(t, "name", where, required=True)
            if kind not in m.KINDS:
                self.add(f"{where}.kind", f"must be one of {', '.join(m.KINDS)}, got {kind!r}")
                continue
            if kind in m.UNRECORDED:
                if "variable" in t or "variables" in t:
                    self.add(where, f"a {kind} metric reads no recorded variable: give none")
                variables, vkey = [], where
            elif ("variable" in t) == ("variables" in t):
                self.add(where, "give exactly one of variable or variables")
                continue
            else:
                variables = [t["variable"]] if "variable" in t else t["variables"]
                vkey = f"{where}.{'variable' if 'variable' in t else 'variables'}"
            if kind not in m.UNRECORDED and not (isinstance(variables, list) and variables
                                                 and all(isinstance(v, str) and v for v in variables)):
                self.add(vkey, f"must name recorded variables, got {t.get('variable', t.get('variables'))!r}")
                continue
            if kind in m.SINGLE and (len(variables) > 1 or re.search(r"\[\d+:\d+\]$", variables[0])):
                self.add(vkey, f"a {kind} metric takes one variable")
            options = {}
            for opt in m.OPTIONS.get(kind, ()):
                if opt in t:
                    options[opt] = self._option(opt, t[opt], f"{where}.{opt}")
            after = self.number(t["after_s"], f"{where}.after_s") if "after_s" in t else None
            if kind in m.AGAINST_REFERENCE and not has_reference:
                self.add(f"{where}.kind", f"a {kind} metric needs a [reference] run")
            if name is not None:
                for c in m.Metric(name, kind, ()).columns():
                    if c in names:
                        self.add(f"{where}.name", f"'{c}' is already a column of the summary table")
                    names.add(c)
                self.metric_keys[name] = vkey
                out.append(m.Metric(name, kind, tuple(variables), after,
                                    {k: v for k, v in options.items() if v is not None}))
        return out

    def _option(self, opt: str, v, key: str):
        if opt == "band_hz":
            r = self.numbers(v, key, 2)
            if r is not None and not 0 < r[0] < r[1]:
                self.add(key, f"must be [low, high] with 0 < low < high, got {v!r}")
                return None
            return r
        if opt in ("window_s", "settle_s"):
            return self.number(v, key, positive=opt == "window_s")
        if opt == "floor":
            x = self.number(v, key)
            if x is not None and x < 0:
                self.add(key, f"must be >= 0, got {v!r}")
                return None
            return x
        if opt == "norm":
            if not isinstance(v, bool):
                self.add(key, f"must be true or false, got {v!r}")
                return None
            return v
        if opt == "of":
            if v not in ("peak", "rms"):
                self.add(key, f"must be \"peak\" or \"rms\", got {v!r}")
                return None
            return v
        if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):      # reference_variables, still
            self.add(key, f"must be a list of the {'run' if opt == 'still' else 'reference'}'s variables, got {v!r}")
            return None
        return list(v)

    def _plots(self, data, columns: list[str], metric_columns: list[str]) -> list[Plot]:
        out, files = [], set()
        for i, t in enumerate(self.tables(data, "plots")):
            where = f"plots[{i}]"
            self.problems.unknown_keys(t, PLOT_KEYS, where)
            file = self.string(t, "file", where, required=True)
            if file is not None and (not re.fullmatch(r"[A-Za-z0-9_.-]+\.png", file) or file in files):
                self.add(f"{where}.file", f"must be a new file name ending in .png, no folders, got {file!r}")
            files.add(file)
            x = self.string(t, "x", where, required=True)
            if x is not None and x not in columns:
                self.add(f"{where}.x", f"'{x}' is not a parameter of the sweep ({', '.join(columns) or 'none'})")
            y = t.get("y")
            ys = [y] if isinstance(y, str) else y
            color = self.string(t, "color", where)
            if color is not None:       # a map over two parameters
                if not isinstance(y, str) or y not in columns:
                    self.add(f"{where}.y", f"a map's y must be a parameter of the sweep, got {y!r}")
                if color not in metric_columns:
                    self.add(f"{where}.color", f"'{color}' is not a metric column ({', '.join(metric_columns)})")
            elif not isinstance(ys, list) or not ys or not all(isinstance(c, str) and c in metric_columns for c in ys):
                self.add(f"{where}.y", f"must name metric columns ({', '.join(metric_columns) or 'none declared'}), "
                                       f"got {y!r}")
            texts = {k: t.get(k, "") for k in ("title", "xlabel", "ylabel")}
            for k, v in texts.items():
                if not isinstance(v, str):
                    self.add(f"{where}.{k}", f"must be a string, got {v!r}")
            logy = t.get("logy", False)
            if not isinstance(logy, bool):
                self.add(f"{where}.logy", f"must be true or false, got {logy!r}")
            if file and x and isinstance(ys, list):
                out.append(Plot(file, x, tuple(ys), color, **{k: str(v) for k, v in texts.items()}, logy=bool(logy)))
        return out

    def _brackets(self, data, columns: list[str], metric_columns: list[str]) -> list[Bracket]:
        out = []
        for i, t in enumerate(self.tables(data, "brackets")):
            where = f"brackets[{i}]"
            self.problems.unknown_keys(t, {"over", "metric"}, where)
            over, metric = self.string(t, "over", where, True), self.string(t, "metric", where, True)
            if over is not None and over not in columns:
                self.add(f"{where}.over", f"'{over}' is not a parameter of the sweep")
            if metric is not None and metric not in metric_columns + ["status"]:
                self.add(f"{where}.metric", f"'{metric}' is not a metric column ({', '.join(metric_columns)})")
            if over and metric:
                out.append(Bracket(over, metric))
        return out

    # -- against the scenarios ---------------------------------------------------------------
    def _against_scenarios(self, sweep: SweepFile, where_fixed: dict) -> None:
        """Build the scenario of the first point and of one point per other choice of each
        dimension (module doc); problems about overridden keys go under the sweep's keys."""
        from .task import components_for
        points = sweep.points()
        first = points[0]
        trials = [first]
        seen = set()
        for i, dim in enumerate(sweep.dimensions):
            for choice in dim[1:]:
                merged = {**first.overrides, **choice.overrides}
                token = repr(sorted(merged.items(), key=lambda kv: kv[0]))
                if token not in seen:
                    seen.add(token)
                    trials.append(Point(-1, {}, merged, {**first.where, **choice.where}))
        components = components_for(None)
        reported: dict = {}
        recorded = None
        for point in trials:
            variant = sweep.spec_of(point)
            try:
                scenario = self._build(variant, components)
            except ScenarioError as exc:
                where = {**where_fixed, **point.where}
                for p in exc.problems:
                    token = (p.key, p.message)
                    if token in reported:       # made by another value too: the axis's key is at fault
                        self._blame_axis(reported[token])
                        continue
                    reported[token] = len(self.problems.problems)
                    self.problems.problems.append(self._attributed(p, where, sweep.base, point, variant.path))
                continue
            if recorded is None:
                recorded = {str(r) for r in scenario.record}
        if recorded is not None:
            self._recorded(sweep, recorded)
        if sweep.reference is not None and not self.problems:
            try:
                ref = self._build(sweep.reference_of(first), components)
            except ScenarioError as exc:
                for p in exc.problems:
                    self.problems.problems.append(Problem(str(self.path), "reference",
                                                          f"the reference of the first point: {p}"))
            else:
                self._recorded(sweep, {str(r) for r in ref.record}, reference=True)

    def _blame_axis(self, i: int) -> None:
        """Problem ``i`` was reported for one value of an axis and recurs for another: it is
        about the axis's key(s), not the value (an unknown parameter)."""
        p = self.problems.problems[i]
        m = re.match(r"^(grid\[\d+\])\.(values|range|linspace)\[\d+\]", p.key)
        if m:
            self.problems.problems[i] = Problem(p.source, f"{m[1]}.key", re.sub(r" \([^()]* = [^()]*\)$", "", p.message))

    def _build(self, spec: ScenarioSpec, components):
        from master.scenario import Scenario
        return Scenario.from_spec(spec, components, self.limits)

    def _attributed(self, p: Problem, where: dict, base: ScenarioSpec, point: Point, variant: Path) -> Problem:
        for key, sweep_key in where.items():
            c = canonical(key, base)
            if p.key == c or p.key.startswith(c + ".") or p.key.startswith(c + "["):
                value = point.overrides.get(key, None)
                shown = f" ({key} = {value!r})" if value is not None and sweep_key.startswith(("grid", "random")) else ""
                return Problem(str(self.path), sweep_key, f"{p.message}{shown}")
        source = str(base.path) if p.source == str(variant) else p.source   # the file, not the variant's name
        return Problem(source, p.key, p.message + (f" (the sweep's point {point.describe()})"
                                                     if point.index >= 0 else " (a point of the sweep)"))

    def _recorded(self, sweep: SweepFile, recorded: set[str], reference: bool = False) -> None:
        from master.names import expand
        for i, metric in enumerate(sweep.metrics):
            given = metric.reference_variables()
            if reference and metric.kind not in m.AGAINST_REFERENCE:
                continue
            names, key = metric.variables, self.metric_keys[metric.name]
            if not reference and metric.options.get("still"):
                names = list(names) + list(metric.options["still"])
            if reference and given:
                names, key = given, f"metrics[{i}].reference_variables"
            for v in names:
                try:
                    expand(v, recorded)
                except (KeyError, ValueError) as exc:
                    what = "the reference scenario" if reference else "the scenario"
                    self.add(key, f"'{v}' is not recorded by {what} ({exc.args[0]}): add it to record.variables "
                                  "(an override of [overrides] or [reference.overrides])")


def read_sweep(path: str | Path, limits: Limits = DEFAULT_LIMITS) -> SweepFile:
    """Read and validate a sweep file; raise ``ScenarioError`` listing every problem."""
    return _Reader(Path(path), limits).read()
