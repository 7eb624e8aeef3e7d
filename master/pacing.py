"""Real-time pacing (``simulation.real_time = FACTOR``, ``ves-cosim run --real-time FACTOR``).

As libcosim's real-time mode: simulated time is kept from running ahead of FACTOR times
wall time. Tick ``k`` is due at ``origin + (t_k - t_0) / FACTOR`` on the monotonic clock
(``origin``: the start of the first tick); the loop waits for it before the tick's
publication, so no row is recorded (and so written) before its simulated time has passed
on the wall clock (scaled). A tick the loop reaches after its due time is *late*; the
manifest reports how many were and the largest lag. Both loops pace alike (the compiled
one in C, :mod:`.tickloop`); pacing changes no value.
"""
from __future__ import annotations

import time as wallclock

from .timebase import TimeGrid

#: s: the longest single sleep, so a signal ends a slow run's wait promptly
SLICE_S = 0.05


class Pacer:
    def __init__(self, factor: float, grid: TimeGrid):
        self.factor = float(factor)
        self.b, self.q = grid.b, grid.q
        self.origin = 0.0
        self.largest_lag = 0.0
        self.late = 0

    def start(self) -> None:
        self.origin = wallclock.monotonic()

    def wait(self, k: int, interrupt: list, beat=None) -> None:
        """Wait until tick ``k`` is due (the Python loop; tickloop.c's ``pace`` is the same),
        in slices that each bump the watchdog's heartbeat ``beat`` (a wait is no FMU call)."""
        due = self.origin + (k * self.b / self.q) / self.factor
        now = wallclock.monotonic()
        if now > due:
            lag = now - due
            if lag > self.largest_lag:
                self.largest_lag = lag
            self.late += 1
            return
        while not interrupt[0]:
            left = due - wallclock.monotonic()
            if left <= 0:
                break
            wallclock.sleep(min(left, SLICE_S))
            if beat is not None:
                beat[0] = ~beat[0]
        if beat is not None:
            beat[0] = k

    def merge(self, largest_lag: float, late: int) -> None:
        """What the compiled loop measured over its ticks (merged once, at its end)."""
        self.largest_lag = max(self.largest_lag, largest_lag)
        self.late += late

    def report(self) -> dict:
        return {"factor": self.factor, "largest_lag_s": round(self.largest_lag, 6), "ticks_late": self.late}
