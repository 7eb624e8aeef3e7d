"""SIGINT and SIGTERM during a run: a flag the execution checks between ticks.

An FMU that runs Python in the host (pythonfmu) turns a ``KeyboardInterrupt`` raised in
its code into fmi2Fatal, which would blame whichever FMU was stepping and leave it
unfreeable. So while a run goes, the handlers only set a flag; the execution ends the run
at the next tick as *interrupted* (no FMU blamed, every instance terminated and freed,
results flushed, manifest "interrupted"). A second SIGINT ends at once, as Python does.
Handlers are installed for the run only, in the main thread, and restored after.
"""
from __future__ import annotations

import signal
import threading

from .errors import PartialResults

#: exit codes of an interrupted run, by signal (128 + the signal number, as shells report)
EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


class Interrupted(PartialResults, KeyboardInterrupt):
    """The run ended on SIGINT or SIGTERM; carries the signal, the time and (from the API)
    the partial results, as ``SimulationError`` does."""

    def __init__(self, signum: int, time: float):
        self.signal = signum
        self.time = time
        self.exit_code = EXIT_CODES.get(signum, 130)
        super().__init__(f"interrupted by {signal.Signals(signum).name} at t = {time:g} s; "
                         "every instance terminated and freed, results up to then written")

    def __str__(self) -> str:
        return self.args[0]


class SignalFlag:
    """Context manager: ``hit[0]`` is the signal number once SIGINT or SIGTERM arrived."""

    def __init__(self):
        self.hit = [0]
        self._previous: dict[int, object] = {}

    def _handler(self, signum, frame):
        if self.hit[0] and signum == signal.SIGINT:
            signal.signal(signal.SIGINT, signal.default_int_handler)
            raise KeyboardInterrupt   # a second Ctrl-C: at once
        self.hit[0] = signum

    def __enter__(self) -> "SignalFlag":
        if threading.current_thread() is threading.main_thread():
            for s in EXIT_CODES:
                self._previous[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        self._previous.clear()
