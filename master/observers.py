"""Observers: they read the published values at chosen ticks and never change them.

- :class:`Recorder` samples the recorded variables every ``interval`` ticks into blocks of
  rows and hands whole blocks to the row spool and the streaming writers, at least once
  per wall-clock second;
- :class:`StopConditions` evaluates the scenario's ``stop_when`` whenever the instance that
  owns a condition's variable publishes, and ends the run with ``StopConditionMet``;
- :class:`Progress` moves a progress bar on a terminal.

An observer is built before the run over the published buffers it reads (views, no
copies per tick); the execution calls it from its schedule.
"""
from __future__ import annotations

import sys
import time as wallclock
from typing import Callable, Sequence

import numpy as np

from .errors import StopConditionMet
from .timebase import TimeGrid

#: Rows per block of the recorder (a block is flushed when full or after a wall second).
BLOCK_ROWS = 1024


class Recorder:
    """Samples ``sources`` (per published buffer: its numpy view, the positions to take,
    the columns they go to) into rows ``(time, values...)``.

    Parameters
    ----------
    sources : list of (view, positions, columns)
        ``view`` a numpy view of a published buffer; ``positions`` and ``columns`` integer
        arrays: ``row[columns] = view[positions]``.
    n_columns : int
        Recorded variables (the row has one more, time first).
    grid : TimeGrid
    sinks : list of callables
        Each takes a block of whole rows (the spool's ``append``, the writers' ``rows``).
    flush_interval_s : float
        Longest wall-clock time rows wait before they are handed on.
    """

    def __init__(self, sources, n_columns: int, grid: TimeGrid, sinks: Sequence[Callable],
                 flush_interval_s: float = 1.0):
        self.sources = [(v, np.asarray(p, dtype=np.intp), np.asarray(c, dtype=np.intp) + 1)
                        for v, p, c in sources]
        self.block = np.empty((BLOCK_ROWS, 1 + n_columns))   #: fixed: the compiled loop writes into it
        self.n = 0
        self.grid = grid
        self.sinks = list(sinks)
        self.flush_interval_s = flush_interval_s
        self.last_flush = wallclock.monotonic()
        self.last_tick = -1
        #: per column, the (outputs, position) it samples, where the execution says
        #: (the compiled loop writes the rows from them into the same block)
        self.cells: list | None = None

    def sample(self, k: int) -> None:
        row = self.block[self.n]
        row[0] = self.grid.time(k)
        for view, positions, columns in self.sources:
            row[columns] = view[positions]
        self.n += 1
        self.last_tick = k
        if self.n == len(self.block) or wallclock.monotonic() - self.last_flush >= self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        block = self.block[:self.n]
        for sink in self.sinks:
            sink(block)
        self.n = 0
        self.last_flush = wallclock.monotonic()


class StopConditions:
    """The scenario's stop conditions on one instance: each reads one published value.

    ``checks`` are (condition, buffer, position); ``report`` the (name, buffer, position,
    value names) of the values the stop message shows (``simulation.stop_report``), the
    value names (value -> what it means) as the FMU declares them, or empty.
    """

    def __init__(self, checks, report, grid: TimeGrid, before_stop: Callable[[int], None]):
        self.checks = list(checks)
        self.report = list(report)
        self.grid = grid
        self.before_stop = before_stop

    def check(self, k: int) -> None:
        for cond, buf, pos in self.checks:
            if cond.holds(buf[pos]):
                self.before_stop(k)
                values = {name: _plain(buf_[p]) for name, buf_, p, _ in self.report}
                names = {name: labels[values[name]] for name, _, _, labels in self.report
                         if values[name] in labels}
                raise StopConditionMet(cond.text, self.grid.time(k), values, names)


def _plain(value):
    """Booleans and whole numbers as ints (the form the manifest and messages use)."""
    if isinstance(value, bool) or (isinstance(value, float) and value.is_integer()):
        return int(value)
    return value


class Progress:
    """A tqdm bar on a terminal, shown only if the run lasts longer than a second."""

    def __init__(self, n_ticks: int, duration_s: float):
        self.bar = None
        self.done = 0
        if sys.stderr.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=n_ticks, delay=1.0, unit="tick", leave=False,
                            desc=f"simulating {duration_s:g} s", file=sys.stderr)

    def update(self, k: int) -> None:
        if self.bar is not None:
            self.bar.update(k - self.done)
            self.done = k

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
