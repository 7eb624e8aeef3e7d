"""The schedule, built once before the run: the operations of every tick of the period.

The pattern of due instances repeats with the least common multiple of the decimations
and the record interval; every tick of that period gets its pair of operation tuples:
*before* (publish what the due instances computed, record, the stop conditions of the
instances that published) and *steps* (the algorithm's operations for the due
instances, :mod:`.algorithms`). Between the two the loop checks for a signal. Both loops
walk this table: the Python loop calls the operations, the compiled loop
(:mod:`.tickloop`) executes their translation.
"""
from __future__ import annotations

import math
from typing import Callable

from .algorithms import ALGORITHMS

#: Periods up to this many ticks are tabulated before the run; longer patterns (steps
#: with a huge common multiple) are tabulated per distinct set of due instances instead.
MAX_TABULATED_PERIOD = 1 << 16


class Schedule:
    """``phase(k) -> (before, steps)``; ``table`` (one pair per phase of ``period``) when
    the period is tabulated, else None."""

    def __init__(self, phase: Callable[[int], tuple], period: int, table: list | None):
        self.phase = phase
        self.period = period
        self.table = table


def build(scenario, slots: dict, recorder, conditions: dict) -> Schedule:
    """The schedule of ``scenario`` over its ``slots`` (name -> slot), with the recorder's
    ``sample`` and the stop conditions (instance name -> :class:`.observers.StopConditions`)."""
    algorithm = ALGORITHMS[scenario.algorithm](scenario.order)
    order = scenario.order if algorithm.uses_order else list(slots)
    ordered = [slots[n] for n in order]
    rec = scenario.record_decimation
    period = math.lcm(rec, *(s.decimation for s in ordered))
    cache: dict[tuple, tuple] = {}

    def operations(due_mask: tuple, recording: bool) -> tuple:
        key = (due_mask, recording)
        if key not in cache:
            due = [s for s, d in zip(ordered, due_mask) if d]
            ops: list = [s.publish for s in due]
            if recording:
                ops.append(recorder.sample)
            ops += [conditions[s.name].check for s in due if s.name in conditions]
            cache[key] = (tuple(ops), tuple(algorithm.operations(due)))
        return cache[key]

    def at_tick(k: int) -> tuple:
        return operations(tuple(k % s.decimation == 0 for s in ordered), k % rec == 0)

    if period <= MAX_TABULATED_PERIOD:
        table = [at_tick(p) for p in range(period)]
        return Schedule(lambda k: table[k % period], period, table)
    return Schedule(at_tick, period, None)
