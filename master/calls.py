"""The record of the FMI call a run is in, kept by the call path for the watchdog.

Before each FMI call the run makes, the code that makes it sets :attr:`CallRecord.now` to
an entry built once for that instance and call (:meth:`CallRecord.entry`): one attribute
store, cheap enough for every call of the Python loop. The compiled loop (:mod:`.tickloop`)
keeps the same record in its own state (the slot and the call), which :meth:`current`
reads while that loop runs. The watchdog (:mod:`.watchdog`) and the exit hooks
(:mod:`.process_exit`) ask :meth:`current` which instance is in which function at which
tick; nothing inspects the stack.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Call:
    instance: str
    function: str          #: the FMI function, e.g. fmi2DoStep
    in_loop: bool = True   #: a call of the tick loop (its tick is the heartbeat's), or of set-up
    hosted: bool = False   #: an isolated instance's: its proxy bounds it (and kills the process)


class CallRecord:
    """What the run is calling now (module doc)."""

    def __init__(self):
        self.now: Call | None = None
        #: ``() -> Call | None`` while the compiled loop runs (it keeps the record itself)
        self.compiled = None

    @staticmethod
    def entry(instance: str, function: str, in_loop: bool = True, hosted: bool = False) -> Call:
        return Call(instance, function, in_loop, hosted)

    def current(self, tick: int) -> tuple | None:
        """(instance, FMI function, tick or None) of the call in progress, given the
        heartbeat's ``tick``; None for a call watched elsewhere (an isolated instance's)."""
        call = self.compiled() if self.compiled is not None else None
        if call is None:
            call = self.now
        if call is None:
            return ("?", "an FMU call", None)
        if call.hosted:
            return None
        return (call.instance, call.function, tick if call.in_loop and tick >= 0 else None)
