"""Exchange at run time: the instances' output buffers, the copiers between port buffers,
and the slot primitives the algorithms combine (:class:`.algorithms.Slot`).

Each instance has its newest outputs (``port.values``, filled by each ``get``) and its
published outputs (copied from the newest when the step that produced them reaches its
end tick). Jacobi copies inputs from published values, Gauss-Seidel from the newest.
Values move between preallocated ctypes buffers with ``memmove`` and raw FMI calls
(:class:`.fmi.Port`); the per-tick path builds no containers. The compiled loop
(:mod:`.tickloop`) works on the same buffers, from the description each copier keeps
(``fast``, ``slow``).
"""
from __future__ import annotations

import ctypes
import math
import time as wallclock
from typing import Callable

from .calls import CallRecord
from .errors import SimulationError, TerminateRequest
from .fmi import Instance, Port, Variable, fmi_function
from .timebase import TimeGrid


class Outputs:
    """The values of one instance's variables of one FMI type that others read.

    ``port.values`` holds the newest values (filled by each ``get``); ``published`` the
    values published at the last boundary the instance reached."""

    def __init__(self, port: Port):
        self.port = port
        self.index = port.position     #: variable -> position in the buffers
        self.real = port.kind == "real"
        if port.native:
            self.published = (port.ctype * port.n)()
            self.nbytes = ctypes.sizeof(self.published)
            self.newest_addr = ctypes.addressof(port.values)
            self.published_addr = ctypes.addressof(self.published)
        else:
            self.published = list(port.values)

    def publish(self) -> None:
        if self.port.native:
            ctypes.memmove(self.published_addr, self.newest_addr, self.nbytes)
        else:
            self.published[:] = self.port.values


def copier(dst: Port, sources: list[tuple[int, Outputs, int]], newest: bool) -> Callable[[], None]:
    """Fill ``dst.values`` from the sources' published (or newest) values, each source
    ``(position in dst, outputs, position there)``: runs of consecutive positions of one
    buffer of the same C type are one ``memmove``; anything else (strings, or FMI 3.0
    Float32 into Float64) is copied element by element. The copier keeps what it does:
    ``fast`` (destination address, source address, bytes) and ``slow`` (destination
    position, outputs, source position, count)."""
    runs: list[list] = []   # [dst_start, outputs, src_start, count]
    for i, out, pos in sources:
        last = runs[-1] if runs else None
        if (last is not None and last[1] is out and last[2] + last[3] == pos
                and last[0] + last[3] == i):
            last[3] += 1
        else:
            runs.append([i, out, pos, 1])
    fast, slow = [], []
    for d0, out, s0, n in runs:
        if dst.native and out.port.native and out.port.ctype is dst.ctype:
            size = ctypes.sizeof(dst.ctype)
            src = out.newest_addr if newest else out.published_addr
            fast.append((ctypes.addressof(dst.values) + d0 * size, src + s0 * size, n * size))
        else:
            slow.append((d0, out, s0, n))
    memmove = ctypes.memmove
    if not slow:
        if len(fast) == 1:
            (d_addr, s_addr, nbytes), = fast
            copy = lambda: memmove(d_addr, s_addr, nbytes)  # noqa: E731
        else:
            def copy():
                for d_addr, s_addr, nbytes in fast:
                    memmove(d_addr, s_addr, nbytes)
    else:
        def copy():
            for d_addr, s_addr, nbytes in fast:
                memmove(d_addr, s_addr, nbytes)
            values = dst.values
            for d0, out, s0, n in slow:
                src = out.port.values if newest else out.published
                for j in range(n):
                    values[d0 + j] = src[s0 + j]
    copy.fast, copy.slow, copy.newest = fast, slow, newest
    return copy


class Slot:
    """One instance at run time: its FMU instance, decimation and exchanged buffers.

    Provides the primitives the algorithms combine (:class:`.algorithms.Slot`). Before
    each FMI call it notes the call in the run's :class:`.calls.CallRecord` (the
    watchdog reads it)."""

    def __init__(self, name: str, inst: Instance, decimation: int, grid: TimeGrid, calls: CallRecord,
                 hosted: bool = False):
        self.name = name
        self.fmu = inst
        self.decimation = decimation
        self.grid = grid
        self.hosted = hosted           #: an isolated instance (:mod:`.proxy`): its calls go to its process
        self.outputs: list[Outputs] = []        #: one per FMI type of the variables read
        self.where: dict[str, tuple[Outputs, int]] = {}   #: variable -> (buffer, position)
        self.inputs: list[tuple[Port, Callable, Callable]] = []   #: (port, from published, from newest)
        self._step: Callable[[float, float], None] | None = None
        self.seconds = 0.0
        self.steps = 0
        #: a non-finite output found by ``read`` stops the run when it is published (the
        #: algorithm reads only published values), not before the rows up to then are in
        self.check_on_publish = False
        self._nonfinite: tuple | None = None
        #: ``[(end tick, request)]`` shared by the run's slots: the first FMU that asks to
        #: terminate, and the end tick of that step (:meth:`step`)
        self.ending: list = [None]
        self.terminated = False
        self._calls = calls
        # the records of this instance's calls in the loop, built once
        self.call_set = calls.entry(name, fmi_function(inst.fmu, "set"), hosted=hosted)
        self.call_step = calls.entry(name, fmi_function(inst.fmu, "step"), hosted=hosted)
        self.call_get = calls.entry(name, fmi_function(inst.fmu, "get"), hosted=hosted)

    # -- setup -----------------------------------------------------------------------------
    def bind_outputs(self, variables: list[Variable]) -> None:
        for group in group_by_type(variables):
            out = Outputs(self.fmu.port(group))
            self.outputs.append(out)
            for v in group:
                self.where[v.name] = (out, out.index[v])
        self._step = self.fmu.stepper()

    def bind_inputs(self, targets: list[Variable], sources: list[tuple[Outputs, int]]) -> None:
        by_type: dict[str, list[int]] = {}
        for i, v in enumerate(targets):
            by_type.setdefault(v.type, []).append(i)
        for positions in by_type.values():
            port = self.fmu.port([targets[i] for i in positions])
            src = [(port.position[targets[i]], *sources[i]) for i in positions]
            self.inputs.append((port, copier(port, src, newest=False), copier(port, src, newest=True)))

    # -- the primitives ----------------------------------------------------------------------
    def publish(self, k: int) -> None:
        if self._nonfinite is not None:
            self._check_finite(*self._nonfinite)
            self._nonfinite = None      # an overflowing sum of finite values: nothing to stop for
        for out in self.outputs:
            out.publish()

    def inputs_from_published(self, k: int) -> None:
        self._calls.now = self.call_set
        t0 = wallclock.perf_counter()
        for port, copy, _ in self.inputs:
            copy()
            port.put()
        self.seconds += wallclock.perf_counter() - t0

    def inputs_from_newest(self, k: int) -> None:
        self._calls.now = self.call_set
        t0 = wallclock.perf_counter()
        for port, _, copy in self.inputs:
            copy()
            port.put()
        self.seconds += wallclock.perf_counter() - t0

    def step(self, k: int) -> None:
        grid = self.grid
        t = grid.time(k)
        h = grid.time(k + self.decimation) - t
        self._calls.now = self.call_step
        t0 = wallclock.perf_counter()
        try:
            self._step(t, h)
        except TerminateRequest as request:
            self.terminating(k, request)
        finally:
            self.seconds += wallclock.perf_counter() - t0
        self.steps += 1

    def step_outcome(self, k: int, status: int, terminate: bool = False, early: bool = False,
                     last: float = 0.0) -> None:
        """What :meth:`step` does after the FMI call, for a step the compiled loop made that
        did not plainly succeed: a failure raises, a request to terminate is noted."""
        t = self.grid.time(k)
        h = self.grid.time(k + self.decimation) - t
        try:
            self.fmu.step_outcome(t, h, status, terminate, early, last)
        except TerminateRequest as request:
            self.terminating(k, request)

    def terminating(self, k: int, request: TerminateRequest) -> None:
        """The FMU asked to terminate in its step from tick ``k``: its outputs are the FMU's
        at its last successful time; they are read and published as any step's, and the
        run ends at this step's end tick."""
        end = k + self.decimation
        if self.ending[0] is None or end < self.ending[0][0]:
            self.ending[0] = (end, request)
        self._step = self._after_termination
        self.terminated = True

    def _after_termination(self, t: float, h: float) -> None:
        raise SimulationError(self.name, "stepped after it asked to terminate the simulation (a master bug)", t)

    def read(self, k: int) -> None:
        self._calls.now = self.call_get
        t0 = wallclock.perf_counter()
        for out in self.outputs:
            out.port.get()
        self.seconds += wallclock.perf_counter() - t0
        for out in self.outputs:
            # one sum is finite exactly when every value is (but for an overflow, which
            # the exact check below lets pass)
            if out.real and not math.isfinite(sum(out.port.values)):
                self.nonfinite_read(out, k)

    def nonfinite_read(self, out: Outputs, k: int) -> None:
        """``out``, just read in the step from tick ``k``, holds a value that may not be
        finite: stop now, or note it for the publication (:attr:`check_on_publish`)."""
        if not self.check_on_publish:
            self._check_finite(out, k)
        elif self._nonfinite is None:
            self._nonfinite = (out, k, tuple(out.port.values))

    def _check_finite(self, out: Outputs, k: int, values=None) -> None:
        for v, x in zip(out.port.variables, out.port.values if values is None else values):
            if not math.isfinite(x):
                raise SimulationError(self.name, f"output is {x} (not finite)",
                                      self.grid.time(k + self.decimation), variable=v.name)

    def newest(self) -> tuple:
        return tuple(tuple(out.port.values) for out in self.outputs)


def group_by_type(variables: list[Variable]) -> list[list[Variable]]:
    groups: dict[str, list[Variable]] = {}
    for v in variables:
        groups.setdefault(v.type, []).append(v)
    return list(groups.values())
