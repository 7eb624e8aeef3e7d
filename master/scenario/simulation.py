"""The ``[simulation]`` table: times (the FMUs' default experiment where the scenario gives
none), the base step, the algorithm and its order, the stop conditions."""
from __future__ import annotations

from fractions import Fraction

from ..algorithms import ALGORITHMS
from ..conditions import Condition, parse_condition
from ..limits import Limits
from ..names import suggest
from ..timebase import MAX_TICKS_PER_STEP, _show, format_time, fraction_gcd, rational, ticks
from .collect import Collector, resolve_refs, str_list, time_value
from .model import DEFAULT_WATCHDOG_S, INT32_MAX, MAX_WATCHDOG_S, Instance


def simulation_settings(c: Collector, sim: dict) -> tuple[str, int, float, bool]:
    """``simulation.algorithm``, ``seed``, ``watchdog`` and ``isolate``, each checked (a bad
    one reported and replaced by its default, so the other checks go on)."""
    algorithm = sim.get("algorithm", "jacobi")
    if algorithm not in ALGORITHMS:
        c.add("simulation.algorithm", f"'{algorithm}' is not one of {', '.join(ALGORITHMS)}")
        algorithm = "jacobi"
    seed = sim.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= INT32_MAX:
        c.add("simulation.seed", f"must be an integer in 0..{INT32_MAX} (it is set into FMU Integer "
              f"parameters), got {_show(seed)}")
        seed = 0
    watchdog = sim.get("watchdog", DEFAULT_WATCHDOG_S)
    if (not isinstance(watchdog, (int, float)) or isinstance(watchdog, bool)
            or not 0 <= watchdog <= MAX_WATCHDOG_S):      # (a NaN fails the comparison too)
        c.add("simulation.watchdog", f"must be a number of seconds in 0..{MAX_WATCHDOG_S:g} (0: no watchdog), "
              f"got {_show(watchdog)}")
        watchdog = DEFAULT_WATCHDOG_S
    isolate = sim.get("isolate", False)
    if not isinstance(isolate, bool):
        c.add("simulation.isolate", f"must be true or false, got {isolate!r}")
        isolate = False
    return algorithm, seed, float(watchdog), isolate


def real_time_of(c: Collector, sim: dict) -> float | None:
    """``simulation.real_time``: the pacing factor (simulated seconds per wall second, as
    libcosim's real-time mode; :mod:`master.pacing`), or None to run as fast as possible."""
    factor = sim.get("real_time")
    if factor is None:
        return None
    if (not isinstance(factor, (int, float)) or isinstance(factor, bool)
            or not MIN_REAL_TIME <= factor <= MAX_REAL_TIME):      # (a NaN fails the comparison too)
        c.add("simulation.real_time", f"must be a number in {MIN_REAL_TIME:g}..{MAX_REAL_TIME:g} (simulated "
              f"seconds per wall-clock second; 1: real time), got {_show(factor)}")
        return None
    return float(factor)


#: the range of simulation.real_time: beyond it a paced run is a typo (a 1e-6 factor takes
#: 12 days per simulated second; at 1e6 no loop keeps up)
MIN_REAL_TIME, MAX_REAL_TIME = 1e-6, 1e6


def order_of(c: Collector, sim: dict, algorithm: str, instances: dict[str, Instance]) -> list[str]:
    """``simulation.order`` for an algorithm that uses one (the instances it does not name
    step after those it names, in file order); refused for one that does not."""
    order = sim.get("order", [])
    if not isinstance(order, list) or not all(isinstance(o, str) for o in order):
        c.add("simulation.order", "must be a list of instance names")
        order = []
    for i, name in enumerate(order):
        if name not in instances and name not in c.broken_instances:
            c.add(f"simulation.order[{i}]", f"unknown instance '{name}'" + suggest(name, instances))
    if ALGORITHMS[algorithm].uses_order:
        return list(order) + [n for n in instances if n not in order]
    if order:
        users = [n for n, cls in ALGORITHMS.items() if cls.uses_order]
        c.add("simulation.order", "only used with algorithm = " + " or ".join(f'"{n}"' for n in users))
    return order


def check_the_grid(c: Collector, start, stop, base_step, limits: Limits) -> None:
    """Start and stop on the base-step grid, and the run within ``limits.max_ticks``."""
    for label, value in (("simulation.start", start), ("simulation.stop", stop)):
        if value is not None and base_step is not None and ticks(value, base_step) is None:
            c.add(label, f"{format_time(value)} s is not a multiple of the base step {format_time(base_step)} s")
    if start is not None and stop is not None and base_step is not None and stop > start:
        n = (stop - start) / base_step
        if n > limits.max_ticks:
            digits = len(str(int(n)))
            size = f"{float(n):.4g}" if digits < 300 else f"a {digits}-digit number of"
            c.add("simulation.stop", f"{format_time(stop - start) if digits < 300 else 'the run'} at a base step of "
                  f"{format_time(base_step) if len(str(base_step)) < 300 else 'that'} s is {size} ticks, beyond "
                  f"the limit of {limits.max_ticks} (raise it with --max-ticks)")

SIM_KEYS = {"description", "start", "stop", "base_step", "algorithm", "order", "seed",
             "stop_when", "stop_report", "watchdog", "isolate", "real_time"}

def experiment_time(c: Collector, which: str, given: Fraction | None, declared: bool,
                     instances: dict[str, Instance]) -> tuple[Fraction | None, str]:
    """``simulation.start`` / ``simulation.stop``: the scenario's; else the time the FMUs'
    DefaultExperiment declares, when every FMU that declares one agrees (FMUs declaring
    none do not count); else a start of 0, and for the stop a problem."""
    key = f"simulation.{which}"
    if declared:
        return given, "scenario"
    by_fmu: dict[Fraction, list[str]] = {}
    for name, inst in instances.items():
        text = inst.fmu.default_start if which == "start" else inst.fmu.default_stop
        if text is None:
            continue
        try:
            value = rational(text)
        except (ValueError, OverflowError):
            c.add(key, f"instance '{name}': {inst.fmu.path.name}'s DefaultExperiment {which}Time {text!r} "
                  "is not a time")
            return None, ""
        by_fmu.setdefault(value, []).append(name)
    if len(by_fmu) == 1:
        (value, names), = by_fmu.items()
        return value, f"the DefaultExperiment of {', '.join(names)}"
    if which == "start" and not by_fmu:
        return Fraction(0), "default (0)"
    if not by_fmu:
        c.add(key, "is required: no FMU of the scenario declares a DefaultExperiment stopTime")
    else:
        c.add(key, "is required: the FMUs' DefaultExperiment " + which + "Time values differ ("
              + "; ".join(f"{format_time(v)} s: {', '.join(n)}" for v, n in by_fmu.items()) + ")")
    return None, ""

def base_step_of(c: Collector, sim: dict, instances: dict[str, Instance]) -> Fraction | None:
    steps = {n: i.step for n, i in instances.items()}
    if "base_step" in sim:
        base = time_value(c, sim, "simulation.base_step", sim["base_step"], positive=True)
        if base is None:
            return None
        for name, step in steps.items():
            d = ticks(step, base)
            if d is None:
                c.add(f"instances.{name}.step", f"{format_time(step)} s is not an integer multiple of "
                      f"the declared base step {format_time(base)} s")
            else:
                instances[name].decimation = d
        return base
    if not steps:
        return None
    base = fraction_gcd(list(steps.values()))
    largest = max(steps.values())
    if largest / base > MAX_TICKS_PER_STEP:
        c.add("simulation.base_step",
              f"the steps ({', '.join(f'{n}: {format_time(s)}' for n, s in steps.items())}) have a common "
              f"base step of only {format_time(base)} s, {largest / base} ticks per largest step; "
              "declare simulation.base_step or fix a step that is almost but not exactly commensurate")
        return None
    for name, step in steps.items():
        instances[name].decimation = ticks(step, base)
    return base

def stop_conditions_of(c: Collector, sim: dict, instances: dict[str, Instance]) -> list[Condition]:
    result = []
    for i, text in enumerate(str_list(c, sim, "stop_when", "simulation.stop_when")):
        label = f"simulation.stop_when[{i}]"
        try:
            cond = parse_condition(text)
        except ValueError as exc:
            c.add(label, str(exc))
            continue
        refs = resolve_refs(c, label, str(cond.ref), instances, causality=("output",))
        if len(refs) != 1:
            if refs:
                c.add(label, f"'{cond.ref}' is a vector; name one element, e.g. '{refs[0]}'")
            continue
        var = instances[cond.ref.instance].variables[refs[0].variable]
        if var.kind == "string":
            c.add(label, f"'{cond.ref}' is a String and cannot be compared")
            continue
        if var.kind == "boolean" and not isinstance(cond.literal, bool):
            c.add(label, f"'{cond.ref}' is Boolean; compare it with true or false")
            continue
        result.append(Condition(cond.text, refs[0], cond.op, cond.literal))
    return result
