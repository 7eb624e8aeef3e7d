"""The compiled tick loop: the schedule's table executed in C (``master/tickloop.c``).

The execution builds its schedule once before the run (:mod:`.schedule`): per phase of the
period, the tuple of operations of that tick. :class:`Program` translates those operations
into the words ``tickloop.c`` interprets: the copies between port buffers, the FMI calls
through the function pointers fmpy loaded, the non-finite checks of the outputs read, the
stop conditions, the recorder's rows. Anything it cannot translate (an isolated
instance's calls, a string port, an operation of an algorithm it does not know) stays a
Python operation that the C loop hands back; so does every rare event (a failure, an FMU
asking to terminate, a stop condition that holds, a full block of rows, a signal), which
Python then handles with the Python loop's own code on the same buffers. The two loops
give the same bits (``tests/master/test_tick_loop.py`` compares them).

Every in-process instance is called from C, those of Python tools (pythonfmu) too: their
FMI functions are native symbols that take the GIL themselves (``PyGILState_Ensure``), and
the loop runs with the GIL released (a ctypes call), so the watchdog's thread runs on.

The library is compiled on first use with the system C compiler (``$CC``, else ``gcc`` or
``cc``) into ``$VES_CACHE_DIR`` (default ``$XDG_CACHE_HOME/ves-cosim``, else
``~/.cache/ves-cosim``; a folder that cannot be written falls back to the process's
private temporary folder), named by the hash of its source, flags and compiler, so it is
built once per version. Without a compiler, or where the run does not fit it (a time grid
whose integers exceed 2^53, a schedule period too long to tabulate, no instance in the
master's process), the Python loop runs; ``VES_TICK_LOOP=python`` forces it. The
execution logs which loop ran (``ves-cosim -v``) and the manifest says it.
"""
from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from .interrupts import RESTORE_EVERY

SOURCE = Path(__file__).with_name("tickloop.c")
CFLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-Wall", "-Wextra")
LDFLAGS = ("-lm",)
VERSION = 1                  #: TL_VERSION of tickloop.c

log = logging.getLogger("master.execution")

# operations and events (tickloop.c's enums)
OP_END, OP_MID, OP_PUBLISH, OP_RECORD, OP_STOP, OP_INPUTS, OP_STEP, OP_READ, OP_PY = range(9)
(EV_DONE, EV_CHUNK, EV_PY, EV_INTERRUPT, EV_STEP, EV_IO, EV_NONFINITE, EV_NONFINITE_LATER,
 EV_PUBLISH, EV_STOP, EV_FLUSH, EV_RESTORE) = range(12)
CALL_NONE, CALL_SET, CALL_STEP, CALL_GET = range(4)
#: the lifecycle step (:data:`.fmi.FUNCTIONS`) of each call the C loop makes
CALL_STEPS = {CALL_SET: "set", CALL_STEP: "step", CALL_GET: "get"}

_TYPES = {ctypes.c_double: 0, ctypes.c_float: 1, ctypes.c_int8: 2, ctypes.c_uint8: 3, ctypes.c_int16: 4,
          ctypes.c_uint16: 5, ctypes.c_int32: 6, ctypes.c_uint32: 7, ctypes.c_int64: 8, ctypes.c_uint64: 9,
          ctypes.c_bool: 10, ctypes.c_int: 6 if ctypes.sizeof(ctypes.c_int) == 4 else 8}
T_F64, T_F32 = 0, 1
_COMPARISONS = {"==": 0, "!=": 1, "<": 2, "<=": 3, ">": 4, ">=": 5}
#: t_k = (a + k b) / q is computed in doubles: exact only while these integers are
EXACT_INTEGERS = 1 << 53


class Slot(ctypes.Structure):
    _fields_ = [("component", ctypes.c_void_p), ("do_step", ctypes.c_void_p), ("fmi3", ctypes.c_int64),
                ("decimation", ctypes.c_int64), ("terminated", ctypes.c_int64),
                ("nonfinite_pending", ctypes.c_int64), ("check_on_publish", ctypes.c_int64),
                ("steps", ctypes.c_int64), ("seconds", ctypes.c_double), ("time", ctypes.c_double),
                ("status", ctypes.c_int64), ("event", ctypes.c_bool), ("terminate", ctypes.c_bool),
                ("early", ctypes.c_bool), ("last_successful", ctypes.c_double)]


class State(ctypes.Structure):
    _fields_ = [("code", ctypes.c_void_p), ("phase_offset", ctypes.c_void_p), ("period", ctypes.c_int64),
                ("literals", ctypes.c_void_p), ("slots", ctypes.c_void_p),
                ("grid_a", ctypes.c_double), ("grid_b", ctypes.c_double), ("grid_q", ctypes.c_double),
                ("k", ctypes.c_int64), ("n_ticks", ctypes.c_int64), ("stop_at", ctypes.c_int64),
                ("resume", ctypes.c_int64), ("restore_every", ctypes.c_int64), ("heartbeat", ctypes.c_void_p),
                ("block", ctypes.c_void_p), ("block_rows", ctypes.c_int64), ("width", ctypes.c_int64),
                ("rows", ctypes.c_int64), ("last_tick", ctypes.c_int64),
                ("flush_interval", ctypes.c_double), ("last_flush", ctypes.c_double),
                ("rt_factor", ctypes.c_double), ("rt_origin", ctypes.c_double),
                ("rt_largest_lag", ctypes.c_double), ("rt_late", ctypes.c_int64),
                ("handle_signals", ctypes.c_int64), ("signal_pending", ctypes.c_int64),
                ("event", ctypes.c_int64), ("ev_slot", ctypes.c_int64), ("ev_arg", ctypes.c_int64),
                ("ev_status", ctypes.c_int64),
                ("active", ctypes.c_int64), ("call_slot", ctypes.c_int64), ("call_function", ctypes.c_int64)]


# -- building and loading ----------------------------------------------------------------------

_LIBRARY: list = []          #: [(library or None, why not)] once looked up in this process


def compiler() -> str | None:
    cc = os.environ.get("CC")
    if cc:
        return shutil.which(cc)
    return shutil.which("gcc") or shutil.which("cc")


def cache_dir() -> Path:
    explicit = os.environ.get("VES_CACHE_DIR")
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "ves-cosim"


def library_name(cc: str) -> str:
    h = hashlib.sha256(SOURCE.read_bytes())
    h.update(repr((CFLAGS, LDFLAGS, cc, sys.platform)).encode())
    return f"tickloop-{h.hexdigest()[:16]}.so"


def _compile(cc: str, target: Path) -> None:
    """Compile into ``target`` through a private name, renamed into place when whole (two
    processes building at once each rename a complete library)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tickloop.", suffix=".so.partial", dir=target.parent)
    os.close(fd)
    try:
        done = subprocess.run([cc, *CFLAGS, "-o", tmp, str(SOURCE), *LDFLAGS], capture_output=True, text=True,
                              timeout=120)
        if done.returncode != 0:
            raise OSError(f"{cc} failed: {done.stderr.strip()[-2000:]}")
        os.chmod(tmp, 0o755)
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def library():
    """``(CDLL, "")``, or ``(None, why not)``; looked up once per process."""
    if _LIBRARY:
        return _LIBRARY[0]
    found = _load()
    _LIBRARY.append(found)
    return found


def _load():
    if os.environ.get("VES_TICK_LOOP", "").strip().lower() == "python":
        return None, "VES_TICK_LOOP=python"
    cc = compiler()
    if cc is None:
        return None, "no C compiler ($CC, gcc or cc) to build it"
    name = library_name(cc)
    from . import tempfiles
    places = [cache_dir()]
    last_error = ""
    for attempt in range(2):
        folder = places[0] if attempt == 0 else tempfiles.folder()
        path = folder / name
        try:
            if not path.is_file():
                _compile(cc, path)
            lib = ctypes.CDLL(str(path))
        except (OSError, subprocess.SubprocessError) as exc:
            last_error = str(exc)
            continue
        lib.tl_run.argtypes = [ctypes.POINTER(State)]
        lib.tl_run.restype = ctypes.c_int
        lib.tl_state_size.restype = lib.tl_slot_size.restype = ctypes.c_size_t
        if (lib.tl_version() != VERSION or lib.tl_state_size() != ctypes.sizeof(State)
                or lib.tl_slot_size() != ctypes.sizeof(Slot)):
            return None, f"{path} does not match master/tickloop.py (a stale build)"
        return lib, ""
    return None, f"it could not be built: {last_error}"


def address(fn) -> int:
    """The C address of a ctypes function object."""
    return ctypes.cast(fn, ctypes.c_void_p).value


def type_code(ctype) -> int | None:
    return _TYPES.get(ctype)


# -- the program: the schedule translated ---------------------------------------------------------

class Unsupported(Exception):
    """The run does not fit the compiled loop (the reason is the message)."""


class Program:
    """The schedule of one run as ``tickloop.c``'s words, and the Python operations it
    hands back. ``slots`` are the run's :class:`.exchange.Slot` s (in any order)."""

    def __init__(self, lib, schedule, slots: list, grid, n_ticks: int, recorder, heartbeat, blocks_rows: int):
        from .exchange import Slot as PySlot
        from .observers import Recorder, StopConditions
        if schedule.table is None:
            raise Unsupported(f"its schedule's period of {schedule.period} ticks is not tabulated")
        last = n_ticks + max(s.decimation for s in slots)     # a step's end may pass the stop
        if max(abs(grid.a), abs(grid.a + last * grid.b), grid.q) >= EXACT_INTEGERS:
            raise Unsupported("its time grid's integers exceed 2^53 (t_k is then computed in Python)")
        self.lib = lib
        self.slots = list(slots)
        self.index = {id(s): i for i, s in enumerate(self.slots)}
        self.compiled = [not s.hosted for s in self.slots]
        if not any(self.compiled):
            raise Unsupported("no instance runs in the master's process")
        self.python_ops: list = []       #: index -> the Python operation (called with the tick)
        self._py_index: dict = {}
        self.ports: list = []            #: port id -> (port, FMI function, what)
        self.literals: list[float] = []
        self.recorder = recorder
        kinds = {PySlot.publish: self._publish, PySlot.inputs_from_published: self._inputs,
                 PySlot.inputs_from_newest: self._inputs, PySlot.step: self._step, PySlot.read: self._read,
                 Recorder.sample: self._record, StopConditions.check: self._stop}
        code: list[int] = []
        offsets: list[int] = []
        seen: dict[tuple, int] = {}
        self.in_c = 0                    #: operations of the table done in C
        self.in_python = 0
        for before, steps in schedule.table:
            key = (before, steps)
            if key not in seen:
                seen[key] = len(code)
                for op in before:
                    code += self._translate(op, kinds)
                code += [OP_MID, -1, -1]
                for op in steps:
                    code += self._translate(op, kinds)
                code += [OP_END, -1, -1]
            offsets.append(seen[key])
        self.code = (ctypes.c_int64 * len(code))(*code)
        self.offsets = (ctypes.c_int64 * len(offsets))(*offsets)
        self.literal_array = (ctypes.c_double * max(1, len(self.literals)))(*self.literals)
        self.cslots = (Slot * len(self.slots))()
        for i, s in enumerate(self.slots):
            c = self.cslots[i]
            c.decimation = s.decimation
            c.check_on_publish = int(s.check_on_publish)
            if self.compiled[i]:
                c.component = s.fmu._slave.component
                c.do_step = s.fmu.step_address()
                c.fmi3 = int(s.fmu.fmu.fmi_version != "2.0")
        st = self.state = State()
        st.code = ctypes.addressof(self.code)
        st.phase_offset = ctypes.addressof(self.offsets)
        st.period = schedule.period
        st.literals = ctypes.addressof(self.literal_array)
        st.slots = ctypes.addressof(self.cslots)
        st.grid_a, st.grid_b, st.grid_q = float(grid.a), float(grid.b), float(grid.q)
        st.heartbeat = ctypes.addressof(heartbeat)
        st.block = recorder.block.ctypes.data
        st.block_rows = blocks_rows
        st.width = recorder.block.shape[1]
        st.flush_interval = recorder.flush_interval_s
        st.resume = -1

    # -- translation of one operation -------------------------------------------------------------
    def _python(self, op) -> int:
        func = getattr(op, "__func__", None)
        key = (id(op.__self__), func) if func is not None else ("callable", id(op))
        if key not in self._py_index:
            self._py_index[key] = len(self.python_ops)
            self.python_ops.append(op)
        return self._py_index[key]

    def _translate(self, op, kinds) -> list[int]:
        words = None
        translate = kinds.get(getattr(op, "__func__", None))
        if translate is not None:
            words = translate(op.__self__, op)
        if words is None:
            self.in_python += 1
            return [OP_PY, -1, self._python(op)]
        self.in_c += 1
        return words

    def _slot(self, slot) -> int | None:
        i = self.index.get(id(slot))
        return i

    def _publish(self, slot, op):
        i = self._slot(slot)
        if i is None or not all(out.port.native for out in slot.outputs):
            return None
        words = [OP_PUBLISH, i, self._python(op), len(slot.outputs)]
        for out in slot.outputs:
            words += [out.published_addr, out.newest_addr, out.nbytes]
        return words

    def _port_id(self, port, function: str, what: str) -> int:
        self.ports.append((port, function, what))
        return len(self.ports) - 1

    def _inputs(self, slot, op):
        i = self._slot(slot)
        if i is None or not self.compiled[i]:
            return None
        newest = op.__func__.__name__ == "inputs_from_newest"
        words = [OP_INPUTS, i, self._python(op), len(slot.inputs)]
        for port, from_published, from_newest in slot.inputs:
            copy = from_newest if newest else from_published
            if not port.native:
                return None
            words.append(len(copy.fast))
            for run in copy.fast:
                words += list(run)
            convs = []
            for d0, out, s0, n in copy.slow:
                dt, st = type_code(port.ctype), type_code(out.port.ctype) if out.port.native else None
                if dt not in (T_F64, T_F32) or st not in (T_F64, T_F32):
                    return None
                src = out.newest_addr if newest else out.published_addr
                convs += [ctypes.addressof(port.values) + d0 * ctypes.sizeof(port.ctype), dt,
                          src + s0 * ctypes.sizeof(out.port.ctype), st, n]
            words += [len(copy.slow)] + convs
            words += [port.set_address, ctypes.addressof(port.vrs), port.nvr if slot.fmu.fmu.fmi_version != "2.0"
                      else port.n, ctypes.addressof(port.values), port.n,
                      self._port_id(port, port._set_name, "set values")]
        return words

    def _step(self, slot, op):
        i = self._slot(slot)
        if i is None or not self.compiled[i]:
            return None
        return [OP_STEP, i, self._python(op)]

    def _read(self, slot, op):
        i = self._slot(slot)
        if i is None or not self.compiled[i] or not all(out.port.native for out in slot.outputs):
            return None
        words = [OP_READ, i, self._python(op), len(slot.outputs)]
        for out in slot.outputs:
            port = out.port
            real = 0 if not out.real else 1 if port.ctype is ctypes.c_double else 2
            words += [port.get_address, ctypes.addressof(port.vrs),
                      port.nvr if slot.fmu.fmu.fmi_version != "2.0" else port.n,
                      ctypes.addressof(port.values), port.n, self._port_id(port, port._get_name, "get values"),
                      real]
        return words

    def _record(self, recorder, op):
        if recorder is not self.recorder or recorder.cells is None:
            return None
        words = [OP_RECORD, -1, self._python(op), len(recorder.cells)]
        for out, pos in recorder.cells:
            if not out.port.native:
                return None
            words += [out.published_addr + pos * ctypes.sizeof(out.port.ctype), type_code(out.port.ctype)]
        return words

    def _stop(self, conditions, op):
        words = [OP_STOP, -1, self._python(op), len(conditions.checks)]
        for cond, buf, pos in conditions.checks:
            if not isinstance(buf, ctypes.Array) or type_code(buf._type_) is None:
                return None
            literal = cond.literal
            if isinstance(literal, bool):
                compare, value = _COMPARISONS[cond.op] + 100, float(literal)
            else:
                if float(literal) != literal:
                    return None      # a literal no double holds: Python compares exactly
                compare, value = _COMPARISONS[cond.op], float(literal)
            self.literals.append(value)
            words += [ctypes.addressof(buf) + pos * ctypes.sizeof(buf._type_), type_code(buf._type_), compare,
                      len(self.literals) - 1]
        return words

    # -- what the watchdog reads ------------------------------------------------------------------
    def current_call(self):
        """The record of the call the C loop is in (:class:`.calls.Call`), or None when it
        is not running (then Python's record holds)."""
        st = self.state
        if not st.active:
            return None
        function = st.call_function
        slot = self.slots[st.call_slot] if 0 <= st.call_slot < len(self.slots) else None
        if function == CALL_NONE or slot is None:
            return None
        return {CALL_SET: slot.call_set, CALL_STEP: slot.call_step, CALL_GET: slot.call_get}[function]

    def describe(self) -> str:
        names = [s.name for s, c in zip(self.slots, self.compiled) if c]
        hosted = [s.name for s, c in zip(self.slots, self.compiled) if not c]
        text = f"compiled (instances called from C: {', '.join(names)}"
        if hosted:
            text += f"; through Python, isolated: {', '.join(hosted)}"
        return text + f"; {self.in_c} of {self.in_c + self.in_python} scheduled operations in C)"

    # -- running ------------------------------------------------------------------------------------
    def run(self, n_ticks: int, interrupt: list, ending: list, chunk: int | None, on_chunk, pacing,
            handle_signals: bool) -> int:
        """Run ticks 0 .. ``n_ticks`` - 1 (fewer if an FMU asks to terminate: ``ending``);
        returns the tick reached, where the loop publishes and records without stepping.
        Raises what the Python loop raises, from the same code. ``chunk``: call
        ``on_chunk(k)`` every so many ticks (the progress bar); ``pacing``: the run's
        :class:`.pacing.Pacer` or None."""
        from .interrupts import Interrupted
        from .interrupts import restore as restore_signals
        st, lib, recorder, cslots, slots = self.state, self.lib, self.recorder, self.cslots, self.slots
        compiled = [(i, s) for i, s in enumerate(slots) if self.compiled[i]]
        for i, s in compiled:
            cslots[i].time = s.fmu.time if s.fmu.time is not None else 0.0
        st.k, st.n_ticks, st.resume = 0, n_ticks, -1
        st.restore_every = RESTORE_EVERY
        st.handle_signals = int(handle_signals)
        st.signal_pending = 0
        if pacing is not None:
            st.rt_factor, st.rt_origin = pacing.factor, pacing.origin
        next_chunk = chunk if chunk else None
        try:
            while True:
                st.stop_at = min(st.n_ticks, next_chunk) if next_chunk is not None else st.n_ticks
                st.rows, st.last_tick, st.last_flush = recorder.n, recorder.last_tick, recorder.last_flush
                if interrupt[0] and not st.signal_pending:
                    st.signal_pending = interrupt[0]     # a signal while Python ran
                event = lib.tl_run(ctypes.byref(st))
                recorder.n, recorder.last_tick = st.rows, st.last_tick
                for i, s in compiled:
                    s.fmu.time = cslots[i].time
                k = st.k
                if event == EV_DONE:
                    return k
                if event == EV_CHUNK:
                    on_chunk(k)
                    next_chunk = k + chunk
                elif event == EV_FLUSH:
                    recorder.flush()
                elif event == EV_PY:
                    self.python_ops[st.ev_arg](k)
                elif event == EV_STEP:
                    i = st.ev_slot
                    c = cslots[i]
                    slots[i].step_outcome(k, c.status, c.terminate, c.early, c.last_successful)
                    if slots[i].terminated:
                        c.terminated = 1
                        st.n_ticks = min(st.n_ticks, ending[0][0])
                    else:
                        c.time = slots[i].fmu.time
                elif event == EV_INTERRUPT:
                    raise Interrupted(interrupt[0] or st.ev_arg, slots[0].grid.time(k))
                elif event == EV_IO:
                    port, function, what = self.ports[st.ev_arg]
                    port.inst.failed(function, st.ev_status, what)
                    raise AssertionError("a failed FMI call returned")   # failed() raises
                elif event in (EV_NONFINITE, EV_NONFINITE_LATER):
                    port = self.ports[st.ev_arg][0]
                    slot = slots[st.ev_slot]
                    out = next(o for o in slot.outputs if o.port is port)
                    slot.nonfinite_read(out, k)
                    if slot._nonfinite is not None:
                        cslots[st.ev_slot].nonfinite_pending = 1
                elif event == EV_PUBLISH:
                    self.python_ops[st.ev_arg](k)        # the slot's publish: raises, or publishes
                    cslots[st.ev_slot].nonfinite_pending = int(slots[st.ev_slot]._nonfinite is not None)
                elif event == EV_STOP:
                    self.python_ops[st.ev_arg](k)        # raises StopConditionMet
                elif event == EV_RESTORE:
                    restore_signals()
                else:
                    raise AssertionError(f"the compiled loop returned event {event}")
        finally:
            for i, s in compiled:
                s.seconds += cslots[i].seconds
                s.steps += cslots[i].steps
                cslots[i].seconds, cslots[i].steps = 0.0, 0
            if pacing is not None:
                pacing.merge(st.rt_largest_lag, st.rt_late)
