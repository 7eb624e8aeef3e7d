"""The watchdog on the FMU calls of instances hosted in the master's process.

``simulation.watchdog`` (s; default :data:`.scenario.DEFAULT_WATCHDOG_S`, 0: off) bounds
how long one base tick (every FMU call it makes) or one initialization call may take. The
execution bumps a heartbeat before each; a monitor thread watches it. An instance hosted
out of process (``isolate``, :mod:`.proxy`) is watched by its proxy instead, exactly per
call, and its process killed.

An in-process call cannot be cut short from outside, so a stuck run is ended in two stages:

1. The monitor finds which instance is in which call (from the record the call path
   keeps, :mod:`.calls`: the Python loop notes each call before making it, the compiled
   loop in its own state) and sends the run thread a signal (SIGALRM). A call that runs Python (a pythonfmu FMU sleeping
   or looping) is interrupted by it: the FMU reports the exception as fmi2Error or
   fmi2Fatal, and the execution ends the run with :class:`.errors.WatchdogTimeout`
   naming the instance, the FMI function and the time, its rows kept (a fatally failed
   instance is abandoned, not freed, as FMI 2.0 requires).
2. A call stuck in native code ignores the signal. After :data:`GRACE_S` more, the
   monitor writes the rows recorded so far and hands the error to the run's ``on_stuck``
   callback: the API writes the manifest ("failed", naming the instance and the time);
   the command line then ends the process with exit code 3. Called through the API, the
   run's thread stays blocked inside the FMU for good (Python cannot interrupt it): a
   scenario that must survive such an FMU hosts it out of process (``isolate = true``).

The signal is sent only when the run goes in the main thread (where Python runs signal
handlers); otherwise stage 2 alone applies.
"""
from __future__ import annotations

import ctypes
import logging
import os
import signal
import sys
import threading
import time as wallclock
from typing import Callable

from . import tempfiles
from .errors import SimulationError, WatchdogTimeout

#: s after the signal before a call is taken to be stuck in native code
GRACE_S = 2.0
WATCHDOG_SIGNAL = signal.SIGALRM


class WatchdogInterrupt(BaseException):
    """Raised in the run thread by the watchdog's signal (BaseException, so that no
    ``except Exception`` in an FMU's own Python code swallows it)."""


class Watch:
    """Heartbeat, monitor thread and signal handler of one run (a context manager).

    ``locate()`` -> (instance, FMI function, tick) names the call in progress, or None for
    a call watched elsewhere; ``on_stuck(found)`` is stage 2 (module doc). ``beat`` is
    bumped by the run: a one-element C array (:meth:`heartbeat`), which the compiled loop
    writes too; ``Watch(..., beat=...)`` watches one the run already holds."""

    @staticmethod
    def heartbeat():
        return (ctypes.c_int64 * 1)()

    def __init__(self, limit: float, locate: Callable, on_stuck: Callable[[tuple], None], beat=None):
        self.limit = float(limit)
        self.beat = beat if beat is not None else self.heartbeat()
        self.fired: tuple | None = None     #: (instance, function, tick) once the limit passed
        self._locate = locate
        self._on_stuck = on_stuck
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._run_thread = threading.get_ident()
        self._previous = None
        self._signal = threading.current_thread() is threading.main_thread()

    def __enter__(self) -> "Watch":
        if self.limit <= 0:
            return self
        if self._signal:
            self._previous = signal.signal(WATCHDOG_SIGNAL, self._handler)
        self._thread = threading.Thread(target=self._monitor, name="ves-watchdog", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self._previous is not None:
            signal.signal(WATCHDOG_SIGNAL, self._previous)
            self._previous = None

    def _handler(self, signum, frame) -> None:
        if self.fired is not None:
            raise WatchdogInterrupt()

    def _monitor(self) -> None:
        period = min(0.25, self.limit / 4)
        last, since = self.beat[0], wallclock.monotonic()
        while not self._stop.wait(period):
            beat = self.beat[0]
            if beat != last:
                last, since = beat, wallclock.monotonic()
                continue
            if wallclock.monotonic() - since < self.limit:
                continue
            found = self._locate()
            if found is None:       # a call that is watched elsewhere (an isolated instance's)
                since = wallclock.monotonic()
                continue
            self.fired = found
            if self._signal:
                signal.pthread_kill(self._run_thread, WATCHDOG_SIGNAL)
            if not self._stop.wait(GRACE_S):
                self._on_stuck(self.fired)
            return


class StuckCall:
    """What a run does with a call that does not come back: name it (from the call record,
    :mod:`.calls`), turn it into a :class:`.errors.WatchdogTimeout`, and in stage 2 (or
    when an FMU ends the process, :mod:`.process_exit`) hand the rows recorded so far on
    (``flush_rows``) and the error to ``on_stuck``; with ``exit_when_stuck`` the process
    then ends with the error's exit code (the command line)."""

    def __init__(self, calls, beat, grid, scenario, flush_rows: Callable[[], None],
                 on_stuck: Callable | None, exit_when_stuck: bool):
        self.calls, self.beat, self.grid, self.scenario = calls, beat, grid, scenario
        self.flush_rows, self.on_stuck, self.exit_when_stuck = flush_rows, on_stuck, exit_when_stuck

    def locate(self) -> tuple | None:
        """(instance, FMI function, tick) of the call in progress; None while the run waits
        for an instance hosted apart: its proxy bounds that call itself (and kills the process)."""
        return self.calls.current(self.beat[0])

    def _time(self, tick) -> float | None:
        return self.grid.time(tick) if isinstance(tick, int) and tick >= 0 else None

    def timeout(self, fired: tuple, stuck: bool = False) -> WatchdogTimeout:
        instance, function, tick = fired
        t = self._time(tick)
        return WatchdogTimeout(instance, function, self.scenario.watchdog,
                               float(self.scenario.start) if t is None else t, abandoned=True, stuck=stuck)

    def stuck(self, fired: tuple) -> None:
        """Stage 2: the call ignored the signal (native code). Runs in the monitor's thread,
        while the run's thread is blocked inside the FMU (so not in the recorder)."""
        error = self.timeout(fired, stuck=True)
        self.flush_rows()
        if self.on_stuck is not None:
            self.on_stuck(error)
        if self.exit_when_stuck:
            print(f"ves-cosim: {error}", file=sys.stderr, flush=True)
            tempfiles.remove()       # os._exit runs no exit handler
            os._exit(int(error.exit_code))
        logging.getLogger("master.execution").critical("%s; the run's thread stays blocked", error)

    def process_ended(self, status: int | None) -> SimulationError:
        """An FMU is ending the process: the rows so far go to the writers, and the error
        names the instance, the FMI call and the time the call record holds."""
        fired = self.locate()
        instance, function, tick = fired if fired else ("?", "an FMU call", None)
        self.flush_rows()
        said = f"exit status {status}" if status is not None else "SystemExit"
        return SimulationError(instance, f"the FMU ended the master's process in {function} ({said}); the rows "
                               "recorded so far are written, the MAT file and plots are not (isolate = true "
                               "hosts it in a process of its own, where that is an ordinary failure)",
                               self._time(tick))
