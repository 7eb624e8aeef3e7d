"""Execution of a validated scenario: the instances' lifecycle and the run.

Roles follow libcosim's: the *execution* (this module) owns the FMU instances and their
lifecycle (instantiate, set, initialize, run, terminate and free on every path); the
*exchange* (:mod:`.exchange`) holds the port buffers, their copiers and the slot
primitives; the *algorithm* (:mod:`.algorithms`) decides who steps at a tick and which
values each input sees, and the *schedule* (:mod:`.schedule`) tabulates that once before
the run; *observers* (:mod:`.observers`: the recorder, the stop conditions, the progress
bar) only read; *writers* (:mod:`.writers`) take the recorded rows while the run goes.
Two loops walk the schedule: the Python loop here and the compiled one
(:mod:`.tickloop`), which give the same bits. The watchdog (:mod:`.watchdog`) reads the
call in progress from the record the call path keeps (:mod:`.calls`).

Time and exchange semantics (DESIGN section 4):

- time is the integer tick ``k``; ``t = start + k * base_step`` (:class:`.TimeGrid`);
- an instance with decimation ``d`` steps at ticks ``k % d == 0``, from ``t_k`` by
  ``t_{k+d} - t_k`` (the difference of the two grid times, as libcosim hands it);
- the outputs an instance computes in its step from ``k`` to ``k + d`` are *published*
  at tick ``k + d``: that is when they become the instance's current values;
- the recorder samples published values, so a row at tick ``k`` holds every variable at
  ``t_k`` under every algorithm.
"""
from __future__ import annotations

import logging
import os
import tempfile
import threading
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import interrupts, schedule, tempfiles, tickloop
from .algorithms import ALGORITHMS
from .calls import CallRecord
from .errors import InitializationError, SimulationError, StopConditionMet, TerminateRequest, WatchdogTimeout
from .exchange import Slot
from .fmi import FmuInstance, fmi_function
from .interrupts import RESTORE_EVERY, Interrupted, SignalFlag
from .interrupts import restore as restore_signals
from .output_folder import WriteError
from .names import Ref
from .observers import Progress, Recorder, StopConditions
from .pacing import Pacer
from .scenario import Scenario
from .timebase import TimeGrid
from .watchdog import StuckCall, Watch, WatchdogInterrupt
from .writers import Columns, RowSpool

log = logging.getLogger("master.execution")

#: which tick loop a run uses: "auto" (the compiled one where the run fits it, else the
#: Python one), "compiled" (refuse to run without it) or "python"
LOOPS = ("auto", "compiled", "python")

@dataclass
class RunStats:
    """Wall-clock accounting of one run (seconds)."""

    wall: float = 0.0
    initialization: float = 0.0
    inside_fmus: dict[str, float] = field(default_factory=dict)  #: step + get + set, per instance
    steps: dict[str, int] = field(default_factory=dict)
    loop: str = ""              #: which tick loop ran, and why (:mod:`.tickloop`)
    pacing: dict | None = None  #: real-time pacing's factor, largest lag and late ticks (:mod:`.pacing`)

    @property
    def inside_fmus_total(self) -> float:
        return sum(self.inside_fmus.values())


@dataclass
class RunOutcome:
    """What happened: the recorded rows, and why the run ended."""

    names: list[str]
    kinds: list[str]
    data: np.ndarray            #: (rows, 1 + len(names)) float64, column 0 is time (may be a memory map)
    stats: RunStats
    error: BaseException | None = None   #: SimulationError, StopConditionMet or Interrupted if it ended early
    end_time: float | None = None
    #: the FMU's request that ended the run normally (status "terminated"), if one did
    terminated: TerminateRequest | None = None

    def structured(self) -> np.ndarray:
        """Results as a numpy structured array with ``time`` first, as fmpy returns them."""
        dtypes = [("time", "f8")] + [(n, {"real": "f8", "integer": "i8", "boolean": "?"}[k])
                                      for n, k in zip(self.names, self.kinds)]
        out = np.empty(len(self.data), dtype=dtypes)
        out["time"] = self.data[:, 0]
        for j, (n, k) in enumerate(zip(self.names, self.kinds), start=1):
            col = self.data[:, j]
            out[n] = col if k == "real" else (col != 0 if k == "boolean" else np.rint(col))
        return out


class Execution:
    """Runs one scenario; always terminates and frees every instance it created.

    Parameters
    ----------
    scenario : Scenario
    progress : bool
        Show a progress bar on a terminal.
    sinks : callable, optional
        Called once initialization has succeeded with the recorded :class:`.Columns`;
        returns the callables that take blocks of rows while the run goes (the result
        writers' ``rows``). The API opens the output folder and the writers there, so a
        run refused before that writes nothing.
    blas_threads : int or None
        Threads the BLAS libraries of this process may use during the run
        (threadpoolctl). FMUs that run Python in the host (pythonfmu) share the master's
        numpy; their small matrix products only lose to thread hand-offs, which on a
        loaded machine made such runs many times slower. None leaves the setting alone.
    on_stuck : callable, optional
        Called, from the watchdog's thread, with the :class:`.WatchdogTimeout` of a call
        stuck in native code, after the rows recorded so far have gone to the sinks
        (:mod:`.watchdog`, stage 2); the API writes the manifest there.
    exit_when_stuck : bool
        Then end the process with exit code 3 (the command line); otherwise the run's
        thread stays blocked in the FMU.
    loop : str
        One of :data:`LOOPS`; "auto" unless ``$VES_TICK_LOOP`` says otherwise.
    real_time : float or None
        Pace the run (:mod:`.pacing`) at this factor; default the scenario's
        ``simulation.real_time``.
    """

    def __init__(self, scenario: Scenario, progress: bool = False,
                 sinks: Callable[[Columns], list[Callable]] | None = None, blas_threads: int | None = 1,
                 on_stuck: Callable[[WatchdogTimeout], None] | None = None, exit_when_stuck: bool = False,
                 loop: str | None = None, real_time: float | None = None):
        if loop is None:
            loop = os.environ.get("VES_TICK_LOOP", "").strip().lower() or "auto"
        if loop not in LOOPS:
            raise ValueError(f"loop {loop!r}: choose one of {', '.join(LOOPS)}")
        self.loop = loop
        self.real_time = real_time if real_time is not None else getattr(scenario, "real_time", None)
        self.calls = CallRecord()   #: the FMI call in progress (:mod:`.calls`), for the watchdog
        self.scenario = scenario
        self.progress = progress
        self.sinks = sinks
        self.blas_threads = blas_threads
        self.on_stuck = on_stuck
        self.exit_when_stuck = exit_when_stuck
        self.slots: dict[str, Slot] = {}
        self.grid = TimeGrid(scenario.start, scenario.base_step)
        self._beat = Watch.heartbeat()   #: the watchdog's heartbeat (:mod:`.watchdog`)
        self._recorder: Recorder | None = None
        self._program: tickloop.Program | None = None
        self.pacer: Pacer | None = None     #: the run's pacing (:mod:`.pacing`), if it is paced
        #: what the watchdog and the exit hooks do with a call that does not come back
        self.stuck = StuckCall(self.calls, self._beat, self.grid, scenario, self._flush_rows, on_stuck,
                               exit_when_stuck)
        self._ending: list = [None]   #: (end tick, TerminateRequest) once an FMU asks to terminate

    # -- setup -------------------------------------------------------------------------------
    def _needed(self) -> dict[str, list[str]]:
        """Per instance, the variables others read: connection sources, recorded variables,
        stop conditions and their report."""
        sc = self.scenario
        needed: dict[str, dict[str, None]] = {n: {} for n in sc.instances}   # ordered sets
        refs = ([c.source for c in sc.connections] + list(sc.record)
                + [c.ref for c in sc.stop_conditions] + list(sc.stop_report))
        for ref in refs:
            needed[ref.instance][ref.variable] = None
        return {n: list(v) for n, v in needed.items()}

    def _build_slots(self) -> None:
        sc = self.scenario
        for name, spec in sc.instances.items():
            if spec.isolate:
                from .proxy import ProxyInstance   # not at import: python -m master.proxy runs it
                inst = ProxyInstance(spec.fmu, name, watchdog=sc.watchdog)
            else:
                inst = FmuInstance(spec.fmu, name)
            self.slots[name] = Slot(name, inst, spec.decimation, self.grid, self.calls, hosted=spec.isolate)
            self.slots[name].check_on_publish = not ALGORITHMS[sc.algorithm].uses_newest
            self.slots[name].ending = self._ending

    def _bind(self) -> None:
        sc = self.scenario
        needed = self._needed()
        for name, slot in self.slots.items():
            variables = sc.instances[name].variables
            slot.bind_outputs([variables[v] for v in needed[name]])
        for name, slot in self.slots.items():
            incoming = [c for c in sc.connections if c.target.instance == name]
            if incoming:
                slot.bind_inputs([c.target_var for c in incoming],
                                 [self.slots[c.source.instance].where[c.source.variable] for c in incoming])

    def _initialize(self) -> None:
        sc = self.scenario
        start, stop = float(sc.start), float(sc.stop)
        beat = self._beat       # bumped before every call, so that the watchdog sees each
        note = self._note
        for slot in self.slots.values():
            beat[0] -= 1
            note(slot, "instantiate")
            slot.fmu.instantiate()
        self._bind()
        for name, slot in self.slots.items():
            values = sc.values_to_set(name)
            if values:
                variables = sc.instances[name].variables
                beat[0] -= 1
                note(slot, "set")
                slot.fmu.set([variables[n] for n in values], list(values.values()))
        for slot in self.slots.values():
            beat[0] -= 1
            note(slot, "enter")
            slot.fmu.enter_initialization(start, stop)
        beat[0] -= 1
        self._propagate_initial_values()
        for slot in self.slots.values():
            beat[0] -= 1
            note(slot, "exit")
            slot.fmu.exit_initialization()
        for slot in self.slots.values():
            slot.read(-slot.decimation)   # the values at t_0
            slot.publish(0)

    def _note(self, slot: Slot, what: str) -> None:
        """Record the set-up call about to be made (:mod:`.calls`)."""
        self.calls.now = self.calls.entry(slot.name, fmi_function(slot.fmu.fmu, what), in_loop=False,
                                          hosted=slot.hosted)

    def _propagate_initial_values(self) -> None:
        """Outputs to inputs in dependency order until nothing changes (bounded)."""
        order = self._topological_order()
        for name in order:
            self.slots[name].read(-self.slots[name].decimation)
        previous = None
        for _ in range(len(order) + 1):
            for name in order:
                slot = self.slots[name]
                slot.inputs_from_newest(0)
                slot.read(-slot.decimation)
            snapshot = [self.slots[n].newest() for n in order]
            if snapshot == previous:
                return
            previous = snapshot
        raise SimulationError(", ".join(order), "initial values did not settle: the connections "
                              "form an algebraic loop that does not converge", float(self.scenario.start))

    def _topological_order(self) -> list[str]:
        sc = self.scenario
        deps = {n: {c.source.instance for c in sc.connections if c.target.instance == n}
                for n in sc.instances}
        order: list[str] = []
        visiting: set[str] = set()

        def visit(n: str) -> None:
            if n in order or n in visiting:
                return  # a cycle is broken here; the bounded passes settle it
            visiting.add(n)
            for d in sorted(deps[n]):
                visit(d)
            visiting.discard(n)
            order.append(n)

        for n in sc.instances:
            visit(n)
        return order

    # -- the schedule ----------------------------------------------------------------------
    def _make_recorder(self, sinks: list[Callable]) -> Recorder:
        sc = self.scenario
        by_buffer: dict[int, tuple] = {}
        for col, ref in enumerate(sc.record):
            out, pos = self.slots[ref.instance].where[ref.variable]
            view, positions, columns = by_buffer.setdefault(
                id(out), (np.ctypeslib.as_array(out.published), [], []))
            positions.append(pos)
            columns.append(col)
        recorder = Recorder(list(by_buffer.values()), len(sc.record), self.grid, sinks)
        recorder.cells = [self.slots[ref.instance].where[ref.variable] for ref in sc.record]
        return recorder

    def _stop_conditions(self, recorder: Recorder) -> dict[str, StopConditions]:
        sc = self.scenario

        def at(ref: Ref):
            out, pos = self.slots[ref.instance].where[ref.variable]
            return out.published, pos

        report = [(str(r), *at(r), sc.instances[r.instance].fmu.value_names.get(r.variable, {}))
                  for r in sc.stop_report]

        def record_stop_row(k: int) -> None:
            if recorder.last_tick != k:
                recorder.sample(k)

        by_instance: dict[str, list] = {}
        for cond in sc.stop_conditions:
            by_instance.setdefault(cond.ref.instance, []).append((cond, *at(cond.ref)))
        return {name: StopConditions(checks, report, self.grid, record_stop_row)
                for name, checks in by_instance.items()}

    # -- run ---------------------------------------------------------------------------------
    def run(self) -> RunOutcome:
        """Run the scenario; always returns (a failure is the outcome's ``error``)."""
        if self.blas_threads is None:
            return self._run()
        from threadpoolctl import threadpool_limits
        with threadpool_limits(limits=self.blas_threads, user_api="blas"):
            return self._run()

    def _run(self) -> RunOutcome:
        sc = self.scenario
        in_process = any(not spec.isolate for spec in sc.instances.values())
        with SignalFlag() as flag, Watch(sc.watchdog if in_process else 0.0, self.stuck.locate,
                                         self.stuck.stuck, beat=self._beat) as watch:
            outcome = self._run_until(flag.hit)
            if watch.fired is not None and outcome.error is not None:
                outcome.error = self.stuck.timeout(watch.fired)
            return outcome

    # -- when a call does not come back (:mod:`.watchdog`, :mod:`.process_exit`) ----------------
    def _flush_rows(self) -> None:
        """The rows recorded so far to the sinks, from a run stopped inside an FMU call
        (the watchdog's thread, the exit hooks): the compiled loop's count of rows in the
        block is the one that holds while it runs."""
        recorder = self._recorder
        if recorder is None:
            return
        program = self._program
        if program is not None and program.state.active:
            recorder.n, recorder.last_tick = program.state.rows, program.state.last_tick
        recorder.flush()

    def process_ended(self, status: int | None, frame=None) -> SimulationError:
        """An FMU is ending the process (:mod:`.process_exit`); ``frame`` (the exiting
        thread's) is not needed: the call record names the call."""
        return self.stuck.process_ended(status)

    # -- the loops --------------------------------------------------------------------------------
    def _compiled(self, plan: schedule.Schedule, recorder: Recorder, n_ticks: int):
        """The run's :class:`.tickloop.Program`, or why the Python loop runs (a string)."""
        if self.loop == "python":
            return "python (asked for)"
        lib, why = tickloop.library()
        program = why
        if lib is not None:
            try:
                program = tickloop.Program(lib, plan, list(self.slots.values()), self.grid, n_ticks, recorder,
                                           self._beat, len(recorder.block))
            except tickloop.Unsupported as exc:
                program = str(exc)
        if isinstance(program, str):
            if self.loop == "compiled":
                raise SimulationError("(master)", f"the compiled tick loop cannot run this scenario: {program}",
                                      float(self.scenario.start))
            return f"python (the compiled loop: {program})"
        self.calls.compiled = program.current_call
        self._program = program
        return program

    def _python_loop(self, phase, n_ticks: int, interrupt: list, progress, pacer) -> int:
        """Ticks 0 .. ``n_ticks`` - 1 in Python; returns the tick reached (``self._tick``
        follows it, also when an operation raises)."""
        chunk = max(1, min(n_ticks, 2900))   # progress (and nothing else) between chunks
        beat = self._beat
        ending = self._ending
        k = 0
        try:
            while k < n_ticks:
                end = min(n_ticks, k + chunk)
                for k in range(k, end):
                    beat[0] = k
                    if pacer is not None:
                        pacer.wait(k, interrupt, beat)
                    if not k % RESTORE_EVERY:   # an in-process FMU may have changed them
                        restore_signals()
                    before, steps = phase(k)
                    for op in before:
                        op(k)
                    if interrupt[0]:   # tick k is published and recorded; no step from it
                        raise Interrupted(interrupt[0], self.grid.time(k))
                    for op in steps:
                        op(k)
                    if ending[0] is not None:
                        break
                else:
                    k = end
                    if progress is not None:
                        progress.update(k)
                    continue
                # an FMU asked to terminate in tick k: the ticks up to the end of its
                # step run as they would have (faster instances step on), then the run ends
                n_ticks = min(n_ticks, ending[0][0])
                k += 1
            return k
        finally:
            self._tick = k

    def _run_until(self, interrupt: list) -> RunOutcome:
        sc = self.scenario
        stats = RunStats()
        wall0 = wallclock.perf_counter()
        names = [str(r) for r in sc.record]
        kinds = [sc.variable(r).kind for r in sc.record]
        columns = Columns(tuple(names), tuple(kinds))
        error: Exception | None = None
        k = 0
        spool_dir = tempfile.TemporaryDirectory(prefix="rows_", dir=tempfiles.folder())
        spool = RowSpool(Path(spool_dir.name) / "rows.f64", 1 + len(names))
        recorder = None
        progress = None
        pacer = None
        try:
            self._build_slots()
            try:
                self._initialize()
            except SimulationError as exc:
                raise InitializationError(exc.instance, exc.detail, exc.time, exc.variable) from None
            stats.initialization = wallclock.perf_counter() - wall0
            if interrupt[0]:
                raise Interrupted(interrupt[0], self.grid.time(0))
            sinks = [spool.append] + (self.sinks(columns) if self.sinks is not None else [])
            recorder = self._recorder = self._make_recorder(sinks)
            plan = schedule.build(sc, self.slots, recorder, self._stop_conditions(recorder))
            phase = plan.phase
            n_ticks = sc.n_ticks
            if self.progress:
                progress = Progress(n_ticks, float(sc.stop - sc.start))
            pacer = self.pacer = Pacer(self.real_time, self.grid) if self.real_time else None
            program = self._compiled(plan, recorder, n_ticks)
            stats.loop = program.describe() if isinstance(program, tickloop.Program) else program
            log.info("tick loop: %s", stats.loop)
            if pacer is not None:
                pacer.start()
            try:
                if isinstance(program, tickloop.Program):
                    k = self._tick = 0
                    try:
                        k = program.run(n_ticks, interrupt, self._ending, 2900 if progress is not None else None,
                                        progress.update if progress is not None else None, pacer,
                                        handle_signals=interrupts.ACTIVE is not None and interrupt is
                                        interrupts.ACTIVE.hit and threading.current_thread() is
                                        threading.main_thread())
                    finally:
                        k = program.state.k
                else:
                    try:
                        k = self._python_loop(phase, n_ticks, interrupt, progress, pacer)
                    finally:
                        k = self._tick
                if pacer is not None:
                    pacer.wait(k, interrupt, self._beat)
                for op in phase(k)[0]:      # the last tick publishes and records; no step
                    op(k)
                if self._ending[0] is not None and recorder.last_tick != k:
                    recorder.sample(k)      # the terminated run's last row, whatever the interval
            finally:
                recorder.flush()
        except (SimulationError, StopConditionMet, Interrupted, WatchdogInterrupt, WriteError) as exc:
            error = exc
        except SystemExit as exc:   # an FMU's sys.exit in the master's process: a failure, not an end
            tb = exc.__traceback__
            while tb is not None and tb.tb_next is not None:
                tb = tb.tb_next
            error = self.process_ended(exc.code if isinstance(exc.code, int) else None,
                                       tb.tb_frame if tb is not None else None)
        finally:
            if progress is not None:
                progress.close()
            for slot in self.slots.values():
                self._beat[0] -= 1      # each close gets the watchdog's whole limit
                self._note(slot, "close")
                slot.fmu.close()
            self.calls.now = None
        stats.wall = wallclock.perf_counter() - wall0
        if pacer is not None:
            stats.pacing = pacer.report()
        stats.inside_fmus = {n: s.seconds for n, s in self.slots.items()}
        stats.steps = {n: s.steps for n, s in self.slots.items()}
        data = spool.data()
        if not isinstance(data, np.memmap):
            spool_dir.cleanup()
        else:   # the memory map keeps the file; the folder goes with the outcome
            import weakref
            weakref.finalize(data, spool_dir.cleanup)
        return RunOutcome(names=names, kinds=kinds, data=data, stats=stats, error=error,
                          end_time=self.grid.time(k) if error is None or not len(data) else float(data[-1, 0]),
                          terminated=self._ending[0][1] if self._ending[0] is not None else None)
