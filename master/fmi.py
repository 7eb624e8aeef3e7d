"""FMU access through fmpy: one place that loads FMUs, checks FMI status and logs.

``FmuFile`` is a co-simulation FMU on disk (model description, checksum, one extraction
shared by every instance); ``FmuInstance`` owns one instantiated slave and exposes the
FMI 2.0 / FMI 3.0 lifecycle with a single vocabulary. Every failing FMI call is turned
into a ``SimulationError`` naming the instance, the call and the last message the FMU
logged, so the master never shows a bare fmpy traceback.
"""
from __future__ import annotations

import ast
import ctypes
import hashlib
import logging
import math
import re
import shutil
from pathlib import Path
from typing import Callable, Protocol

import fmpy
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from . import tempfiles
from .errors import Problem, ScenarioError, SimulationError, TerminateRequest
from .interrupts import restore as restore_signals
from .variables import Variable, VariableTable, read_variables

#: Instances that returned fmi2Fatal: never called again, never freed (see FmuInstance.close).
_ABANDONED: list = []

#: FMI 2.0 instances by name, for routing log messages (see FmuInstance._on_log2).
_FMI2_INSTANCES: dict[str, "FmuInstance"] = {}

#: Python logging level per FMI status. Error and fatal messages are also part of the
#: SimulationError the failing call raises, so they are logged at INFO to say them once.
_FMI_LOG_LEVEL = [logging.DEBUG, logging.WARNING, logging.WARNING, logging.INFO,
                  logging.INFO, logging.DEBUG]

_PY_EXCEPTION = re.compile(r"^Fatal py exception encountered: \[[^\]]*\][^\n]*\n(\w+)\((.*)\)\s*$", re.S)


def readable(message: str) -> str:
    """pythonfmu reports a Python exception as its repr after a C++ context line; turn
    that into 'ExceptionType: message' with real line breaks. Other text is unchanged."""
    m = _PY_EXCEPTION.match(message.strip())
    if not m:
        return message.strip()
    try:
        args = ast.literal_eval(f"({m[2]},)")
    except (ValueError, SyntaxError):
        return message.strip()
    return f"{m[1]}: " + " ".join(str(a) for a in args)


def _deprecated_aliases(variables: dict[str, Variable]) -> dict[str, str]:
    """Former names kept as aliases: a variable that shares its value reference and type
    with another and whose description starts with "Deprecated" (FMI has no deprecation
    flag; this is how the builders here and many tools mark one) -> the current name."""
    by_ref: dict[tuple, list[Variable]] = {}
    for v in variables.values():
        by_ref.setdefault((v.vr, v.type, v.index), []).append(v)
    out = {}
    for group in by_ref.values():
        if len(group) < 2:
            continue
        current = [v for v in group if not (v.description or "").lower().startswith("deprecated")]
        for v in group:
            if current and v not in current:
                out[v.name] = current[0].name
    return out


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class FmuFile:
    """A co-simulation FMU on disk; raises ``ScenarioError`` if it cannot be used."""

    def __init__(self, path: Path, source: str = "", key: str = ""):
        self.path = Path(path)
        where = dict(source=source or str(self.path), key=key)
        if not self.path.is_file():
            raise ScenarioError(Problem(message=f"FMU file not found: {self.path}", **where))
        try:
            md = read_model_description(str(self.path), validate=False)
        except Exception as exc:  # fmpy raises bare Exceptions for unreadable archives
            reason = str(exc) if not isinstance(exc, (KeyError, IndexError)) else (
                f"its model description refers to a variable that is not there ({type(exc).__name__} {exc})")
            raise ScenarioError(Problem(message=f"cannot read FMU {self.path}: {reason}", **where)) from None
        if md.coSimulation is None:
            kinds = [k for k, v in (("model exchange", md.modelExchange),
                                    ("scheduled execution", getattr(md, "scheduledExecution", None))) if v]
            raise ScenarioError(Problem(
                message=f"{self.path.name} is not a co-simulation FMU (it offers only "
                        f"{', '.join(kinds) or 'no interface'}); the master runs co-simulation FMUs",
                **where))
        if md.fmiVersion not in ("2.0", "3.0") and not md.fmiVersion.startswith("3."):
            raise ScenarioError(Problem(
                message=f"{self.path.name} is FMI {md.fmiVersion}; supported are FMI 2.0 and 3.0", **where))
        self.model_description = md
        self.fmi_version = "2.0" if md.fmiVersion == "2.0" else "3.0"
        self.guid = md.guid if self.fmi_version == "2.0" else md.instantiationToken
        self.model_identifier = md.coSimulation.modelIdentifier
        self.sha256 = sha256_of(self.path)
        self.variables, problems = read_variables(md, self.path.name)
        if problems:
            raise ScenarioError([Problem(message=p, **where) for p in problems])
        self.deprecated = _deprecated_aliases(self.variables)
        experiment = md.defaultExperiment
        #: the DefaultExperiment's stepSize, startTime and stopTime as written (or None)
        self.default_step = experiment.stepSize or None if experiment is not None else None
        self.default_start = experiment.startTime or None if experiment is not None else None
        self.default_stop = experiment.stopTime or None if experiment is not None else None

    @property
    def former_names(self) -> dict[str, str]:
        """Former names of its parameters -> the variables, where the FMU declares them
        (master/annotations.py; an output's former names are FMI aliases, :attr:`deprecated`)."""
        from .annotations import read
        return {old: new for old, new in read(self).former_names.items()
                if new in self.variables and old not in self.variables}

    @property
    def value_names(self) -> dict[str, dict[int, str]]:
        """What the values of its Integer variables mean, where the FMU says (master/annotations.py)."""
        from .annotations import read
        return read(self).value_names

    @property
    def shared_facts(self) -> dict[str, tuple[str, str]]:
        """The facts its parameters state (variable -> (fact, description); master/annotations.py)."""
        from .annotations import read
        return read(self).shared_facts

    @property
    def unzip_dir(self) -> Path:
        """Where the FMU is extracted: once per FMU content and process (see _extracted)."""
        return _extracted(self.path, self.sha256)


#: FMU content hash -> its extraction. An FMU that runs Python code in the host (pythonfmu)
#: leaves its modules imported, and they keep reading their data files from the folder
#: they were imported from; a later run of the same FMU in this process reuses those
#: modules, so that folder must outlive the run. Extractions are therefore kept, shared by
#: every instance and run of the same FMU, and removed when the process exits.
_EXTRACTIONS: dict[str, Path] = {}


def _extracted(path: Path, sha256: str) -> Path:
    """The FMU's extraction in the process's private folder (:mod:`.tempfiles`, removed with
    it); an archive that cannot be extracted (a bad CRC, a member name that leaves the
    folder) raises ``ValueError`` naming the file."""
    folder = _EXTRACTIONS.get(sha256)
    if folder is None or not folder.is_dir():
        target = tempfiles.mkdtemp("fmu_")
        try:
            folder = Path(fmpy.extract(str(path), unzipdir=str(target)))
        except Exception as exc:    # zipfile's BadZipFile (CRC), fmpy's illegal names, OSError
            shutil.rmtree(target, ignore_errors=True)
            raise ValueError(f"cannot extract {path}: {exc}") from None
        _EXTRACTIONS[sha256] = folder
    return folder


#: The FMI functions behind each step of an instance's life, by the name this package
#: gives the step (without the fmi2/fmi3 prefix), as error messages name them.
FUNCTIONS = {"instantiate": "Instantiate", "set": "Set*", "get": "Get*", "enter": "EnterInitializationMode",
             "exit": "ExitInitializationMode", "step": "DoStep", "close": "Terminate/FreeInstance"}


def fmi_function(fmu: "FmuFile", what: str) -> str:
    """The FMI function(s) of the step ``what`` (a key of :data:`FUNCTIONS`) for ``fmu``'s
    version, e.g. ``fmi2DoStep``."""
    return ("fmi2" if fmu.fmi_version == "2.0" else "fmi3") + FUNCTIONS[what]


class Instance(Protocol):
    """What the execution uses of an FMU instance, in the master's process
    (:class:`FmuInstance`) or hosted in a process of its own (:class:`.proxy.ProxyInstance`):
    one vocabulary for both. Every call raises ``SimulationError`` on failure."""

    fmu: FmuFile
    name: str
    time: float | None       #: the time its last step ended at (its start before the first)

    def instantiate(self) -> None: ...

    def enter_initialization(self, start: float, stop: float) -> None: ...

    def exit_initialization(self) -> None: ...

    def set(self, variables: list[Variable], values: list) -> None: ...

    def port(self, variables: list[Variable]) -> "Port":
        """A bound buffer for a fixed list of same-typed variables (``get``, ``put``)."""

    def stepper(self) -> Callable[[float, float], None]:
        """``step(t, h)``; raises :class:`.TerminateRequest` when the FMU asks to end."""

    def close(self) -> None:
        """Terminate and free, on any path (safe to call twice)."""


class FmuInstance:
    """One instantiated co-simulation slave in the master's process (:class:`Instance`).
    All calls raise ``SimulationError`` on failure."""

    def __init__(self, fmu: FmuFile, name: str):
        self.fmu = fmu
        self.name = name
        self.time: float | None = None
        self.log = logging.getLogger(f"ves.fmu.{name}")
        self.last_messages: list[str] = []
        self._slave = None
        self._instantiated = False
        self._initialized = False
        self._failed_status: int | None = None  #: FMI status of the last failed call, if any

    # -- lifecycle -----------------------------------------------------------------------
    def instantiate(self) -> None:
        with self._guard("instantiate"):
            kwargs = dict(guid=self.fmu.guid, unzipDirectory=str(self.fmu.unzip_dir),
                          modelIdentifier=self.fmu.model_identifier, instanceName=self.name)
            if self.fmu.fmi_version == "2.0":
                from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, \
                    fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
                from fmpy import calloc, free
                from fmpy.logging import addLoggerProxy
                self._slave = FMU2Slave(**kwargs)
                callbacks = fmi2CallbackFunctions()
                callbacks.logger = fmi2CallbackLoggerTYPE(self._on_log2)
                callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
                callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
                addLoggerProxy(ctypes.byref(callbacks))
                self._callbacks = callbacks  # keep alive while the FMU may call back
                _FMI2_INSTANCES[self.name] = self
                self._slave.instantiate(callbacks=callbacks, loggingOn=True)
            else:
                from fmpy.fmi3 import FMU3Slave
                self._slave = FMU3Slave(**kwargs)
                self._slave.instantiate(loggingOn=True, logMessage=self._on_log3)
        self._instantiated = True

    def enter_initialization(self, start: float, stop: float) -> None:
        with self._guard("enter initialization mode", start):
            if self.fmu.fmi_version == "2.0":
                self._slave.setupExperiment(startTime=start, stopTime=stop)
                self._slave.enterInitializationMode()
            else:
                self._slave.enterInitializationMode(startTime=start, stopTime=stop)
        self.time = start

    def exit_initialization(self) -> None:
        with self._guard("exit initialization mode", self.time):
            self._slave.exitInitializationMode()
        self._initialized = True

    def do_step(self, t: float, h: float) -> None:
        """One step (tools and tests; the run binds :meth:`stepper` once)."""
        self.stepper()(t, h)

    def close(self) -> None:
        """Terminate (if initialized) and free the instance; safe to call on any path.

        FMI 2.0 section 2.1.3: after fmi2Error only fmi2FreeInstance is allowed, after
        fmi2Fatal nothing is (pythonfmu indeed crashes on either call after a Python
        exception), so a fatally failed instance is abandoned, not freed.
        """
        slave, self._slave = self._slave, None
        if slave is None:
            return
        if self._failed_status == 4:
            _ABANDONED.append(slave)  # keep its callbacks alive: the library stays loaded
            return
        try:
            if self._initialized and self._failed_status is None:
                slave.terminate()
        except Exception as exc:  # a failed terminate must not hide the original error
            self.log.warning("[%s] terminate failed: %s", self.name, exc)
        try:
            if self._instantiated:
                slave.freeInstance()
            else:
                slave.freeLibrary()
        except Exception as exc:
            self.log.warning("[%s] freeInstance failed: %s", self.name, exc)
        restore_signals()

    # -- the per-tick path ---------------------------------------------------------------
    def port(self, variables: list[Variable]) -> "Port":
        """A bound buffer for a fixed list of same-typed variables (after instantiation)."""
        port = Port(self, variables)
        port.bind()
        return port

    def stepper(self):
        """``step(t, h)``: fmi2DoStep / fmi3DoStep through the raw function pointer (after
        instantiation). A status above warning raises ``SimulationError``, but for an FMU
        asking to end the simulation (fmi2Discard with fmi2Terminated true; FMI 3.0's
        terminateSimulation), which raises :class:`.TerminateRequest`. An FMI 3.0 step that
        returns early (``earlyReturn`` before the step's end) without asking to terminate
        is a failure: the instance was created with ``earlyReturnAllowed = false`` (a
        fixed-step master cannot shorten a communication step), so FMI 3.0 forbids it."""
        slave = self._slave
        comp = slave.component
        outcome = self.step_outcome
        if self.fmu.fmi_version == "2.0":
            raw = slave._functions["fmi2DoStep"]

            def step(t: float, h: float) -> None:
                status = raw(comp, t, h, 1)
                if status > 1:
                    outcome(t, h, status)
                self.time = t + h
            return step
        raw = slave._functions["fmi3DoStep"]
        event, terminate, early = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
        last = ctypes.c_double()
        refs = (ctypes.byref(event), ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(last))

        def step3(t: float, h: float) -> None:
            status = raw(comp, t, h, True, *refs)
            if status > 1 or terminate.value or early.value:
                outcome(t, h, status, terminate.value, early.value, last.value)
            self.time = t + h
        return step3

    def step_address(self) -> int:
        """The address of fmi2DoStep / fmi3DoStep (after instantiation; the compiled loop
        calls it and hands what :meth:`step_outcome` judges back)."""
        name = "fmi2DoStep" if self.fmu.fmi_version == "2.0" else "fmi3DoStep"
        return ctypes.cast(self._slave._functions[name], ctypes.c_void_p).value

    def step_outcome(self, t: float, h: float, status: int, terminate: bool = False, early: bool = False,
                     last: float = 0.0) -> None:
        """Judge a step from ``t`` by ``h`` that returned ``status`` (and, FMI 3.0, the flags
        ``terminateSimulation``, ``earlyReturn`` and ``lastSuccessfulTime``); returns for a
        step that succeeded."""
        if self.fmu.fmi_version == "2.0":
            if status > 1:
                if status == 2 and self._fmi2_terminated():
                    self.time = self._fmi2_last_successful_time(t + h)
                    raise TerminateRequest(self.name, t, t + h, self.time)
                self.failed("fmi2DoStep", status, "step", t)
            self.time = t + h
            return
        if terminate and status <= 2:
            self.time = last if math.isfinite(last) and last <= t + h else t + h
            raise TerminateRequest(self.name, t, t + h, self.time)
        if status > 1:
            self.failed("fmi3DoStep", status, "step", t)
        if early and last < t + h - 1e-12 * max(1.0, abs(t + h)):
            raise SimulationError(self.name, f"fmi3DoStep returned early (earlyReturn, last successful "
                                  f"time {last:.9g} s) without asking to terminate; the master "
                                  "instantiated it with earlyReturnAllowed = false, so FMI 3.0 does not "
                                  "allow that", t)
        self.time = t + h

    def _fmi2_terminated(self) -> bool:
        """fmi2GetBooleanStatus(fmi2Terminated), false if the FMU cannot say."""
        from fmpy.fmi2 import fmi2Terminated
        try:
            return bool(self._slave.getBooleanStatus(fmi2Terminated))
        except Exception:   # an FMU without the status function: a plain discard
            return False

    def _fmi2_last_successful_time(self, default: float) -> float:
        from fmpy.fmi2 import fmi2LastSuccessfulTime
        try:
            t = float(self._slave.getRealStatus(fmi2LastSuccessfulTime))
        except Exception:
            return default
        return t if math.isfinite(t) and t <= default else default

    def failed(self, function: str, status: int, what: str, t: float | None = None):
        """Raise the ``SimulationError`` of a failed raw call (as the guard does for fmpy's)."""
        with self._guard(what, self.time if t is None else t, keep_messages=True):
            raise FMICallException(function=function, status=status)

    # -- values (lists; initialization and tools, not the per-tick path) -----------------
    def get(self, variables: list[Variable]) -> list:
        """Values of ``variables`` (any mix of kinds), in order."""
        return _by_kind(variables, lambda group: self.port(group).read())

    def set(self, variables: list[Variable], values: list) -> None:
        """Set ``variables`` (any mix of kinds) to ``values``."""
        lookup = dict(zip((v.name for v in variables), values))
        _by_kind(variables, lambda group: self.port(group).write([lookup[v.name] for v in group]))

    def _typed(self, op: str, variables: list[Variable], values: list | None = None):
        """Get/set through fmpy's typed helpers (getInteger, setBoolean, getInt32, ...)."""
        vrs = [v.vr for v in variables]
        t = variables[0].type
        if self.fmu.fmi_version == "2.0":
            name = {"Enumeration": "Integer"}.get(t, t)
        else:
            name = {"Enumeration": "Int64"}.get(t, t)
        fn = getattr(self._slave, f"{op}{name}")
        if op == "get":
            result = fn(vrs)
            if variables[0].kind == "string":
                return [r.decode() if isinstance(r, bytes) else r for r in result]
            return [float(r) if variables[0].kind != "string" else r for r in result]
        if variables[0].kind == "string":
            values = [str(v) for v in values]
        elif variables[0].kind == "boolean":
            values = [bool(v) for v in values]
        elif variables[0].kind == "integer":
            values = [int(v) for v in values]
        fn(vrs, list(values))
        return None

    # -- errors and logging ----------------------------------------------------------------
    def _guard(self, what: str, t: float | None = None, keep_messages: bool = False):
        return _Guard(self, what, t, keep_messages)

    def _on_log2(self, env, instance_name, status, category, message):
        # fmpy's native logger proxy (it formats the printf arguments) keeps one callback
        # for the whole process, so every FMI 2.0 instance's messages arrive here: route
        # them by the instance name the FMU passes
        name = instance_name.decode("utf-8", "replace") if isinstance(instance_name, bytes) else str(instance_name)
        target = _FMI2_INSTANCES.get(name, self)
        target._record_log(status, category, message)

    def _on_log3(self, env, status, category, message):
        self._record_log(status, category, message)

    def _record_log(self, status, category, message) -> None:
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        cat = category.decode("utf-8", "replace") if isinstance(category, bytes) else str(category or "")
        level = _FMI_LOG_LEVEL[status] if 0 <= status < len(_FMI_LOG_LEVEL) else logging.ERROR
        if status >= 1:
            self.last_messages = (self.last_messages + [readable(text)])[-5:]
        self.log.log(level, "[%s] %s%s", self.name, f"{cat}: " if cat else "", readable(text))


class _Guard:
    """Turns every failure inside an FMI call into one ``SimulationError``."""

    def __init__(self, inst: FmuInstance, what: str, t: float | None, keep_messages: bool = False):
        self.inst, self.what, self.t, self.keep = inst, what, t, keep_messages

    def __enter__(self):
        if not self.keep:   # a raw call already failed: its messages are the ones to show
            self.inst.last_messages = []
        return self

    def __exit__(self, exc_type, exc, tb):
        restore_signals()      # every guarded call is one an FMU might change them in
        if exc is None or isinstance(exc, SimulationError):
            return False
        if isinstance(exc, FMICallException):
            self.inst._failed_status = exc.status
            label = {2: "discard", 3: "error", 4: "fatal"}.get(exc.status, "illegal status")
            reason = f"{exc.function} returned {label}"
        else:
            reason = f"{type(exc).__name__}: {exc}"
        if self.inst.last_messages:
            reason += "; the FMU said: " + " | ".join(self.inst.last_messages)
        raise SimulationError(self.inst.name, f"{self.what} failed ({reason})", self.t) from None


def _whole_arrays(variables: list[Variable], table: VariableTable) -> list[Variable]:
    """``variables`` with every FMI 3.0 array they touch completed, each array's elements
    together in their order, where its first element asked for stands."""
    if all(v.array is None for v in variables):
        return variables
    out, seen = [], set()
    for v in variables:
        if v.array is None:
            out.append(v)
        elif v.array not in seen:
            seen.add(v.array)
            out.extend(table.arrays[v.array])
    return out


def _parse_start(v: Variable):
    if v.kind == "boolean":
        return v.start.strip().lower() in ("true", "1")
    return int(v.start) if v.kind == "integer" else float(v.start)


def _by_kind(variables: list[Variable], fn) -> list:
    """Apply ``fn`` to runs of same-typed variables; concatenate what it returns, in order."""
    out: list = []
    i = 0
    while i < len(variables):
        j = i
        while j < len(variables) and variables[j].type == variables[i].type:
            j += 1
        out.extend(fn(variables[i:j]) or [])
        i = j
    return out


#: FMI type -> (ctypes element type, FMI function name suffix), per FMI version. Strings
#: are not here: they go through fmpy's helpers (no buffer of fixed width holds them).
_C_TYPES = {
    "2.0": {"Real": (ctypes.c_double, "Real"), "Integer": (ctypes.c_int, "Integer"),
            "Enumeration": (ctypes.c_int, "Integer"), "Boolean": (ctypes.c_int, "Boolean")},
    "3.0": {"Float64": (ctypes.c_double, "Float64"), "Float32": (ctypes.c_float, "Float32"),
            "Int8": (ctypes.c_int8, "Int8"), "UInt8": (ctypes.c_uint8, "UInt8"),
            "Int16": (ctypes.c_int16, "Int16"), "UInt16": (ctypes.c_uint16, "UInt16"),
            "Int32": (ctypes.c_int32, "Int32"), "UInt32": (ctypes.c_uint32, "UInt32"),
            "Int64": (ctypes.c_int64, "Int64"), "UInt64": (ctypes.c_uint64, "UInt64"),
            "Enumeration": (ctypes.c_int64, "Int64"), "Boolean": (ctypes.c_bool, "Boolean")},
}


class Port:
    """A fixed list of same-typed variables of one instance, bound once to a buffer.

    ``values`` is a ctypes array the master reads and writes in place; ``get()`` fills it
    from the FMU and ``put()`` sends it, each one raw FMI call through the function
    pointer fmpy loaded (fmpy's Python wrappers cost more than the call at 2900 steps per
    simulated second). Strings, which no fixed-width buffer holds, go through fmpy's
    typed helpers and live in a Python list. A status above warning raises the
    instance's ``SimulationError`` (with the FMU's last log messages).
    """

    def __init__(self, inst: "FmuInstance", variables: list[Variable]):
        if not variables or any(v.type != variables[0].type for v in variables):
            raise ValueError("a Port needs one or more variables of one type")
        self.inst = inst
        #: the variables asked for; ``variables`` adds the other elements of their FMI 3.0
        #: arrays, since FMI gets and sets an array only whole
        self.requested = list(variables)
        self.variables = _whole_arrays(self.requested, inst.fmu.variables)
        self.n = len(self.variables)
        self.position = {v: i for i, v in enumerate(self.variables)}   #: variable -> index in values
        self.kind = self.variables[0].kind
        ctype_and_name = _C_TYPES[inst.fmu.fmi_version].get(self.variables[0].type)
        self.native = ctype_and_name is not None
        if self.native:
            self.ctype, suffix = ctype_and_name
            self.values = (self.ctype * self.n)()
            refs = [v.vr for v in self.variables if v.array is None or v.index == 0]
            self.nvr = len(refs)
            self.vrs = (ctypes.c_uint * self.nvr)(*refs)
            for i, v in enumerate(self.variables):
                if v.array is not None and v.start is not None:   # the elements nobody sets
                    self.values[i] = _parse_start(v)
            prefix = "fmi2" if inst.fmu.fmi_version == "2.0" else "fmi3"
            self._get_name, self._set_name = f"{prefix}Get{suffix}", f"{prefix}Set{suffix}"
        else:
            self.ctype = None
            self.values = [""] * self.n

    def bind(self) -> None:
        """Look up the raw functions (after instantiation) and build the bound calls."""
        if not self.native:
            return
        inst, n, nvr, vrs, values = self.inst, self.n, self.nvr, self.vrs, self.values
        slave = inst._slave
        comp = slave.component
        raw_get, raw_set = slave._functions[self._get_name], slave._functions[self._set_name]
        #: the C addresses of the get and set functions (the compiled loop calls them)
        self.get_address = ctypes.cast(raw_get, ctypes.c_void_p).value
        self.set_address = ctypes.cast(raw_set, ctypes.c_void_p).value
        get_name, set_name = self._get_name, self._set_name
        if inst.fmu.fmi_version == "2.0":
            def get():
                status = raw_get(comp, vrs, n, values)
                if status > 1:
                    inst.failed(get_name, status, "get values")

            def put():
                status = raw_set(comp, vrs, n, values)
                if status > 1:
                    inst.failed(set_name, status, "set values")
        else:
            def get():
                status = raw_get(comp, vrs, nvr, values, n)
                if status > 1:
                    inst.failed(get_name, status, "get values")

            def put():
                status = raw_set(comp, vrs, nvr, values, n)
                if status > 1:
                    inst.failed(set_name, status, "set values")
        self.get, self.put = get, put

    def get(self) -> None:
        with self.inst._guard("get values", self.inst.time):
            self.values = self.inst._typed("get", self.variables)

    def put(self) -> None:
        with self.inst._guard("set values", self.inst.time):
            self.inst._typed("set", self.variables, self.values)

    # -- list access (initialization, tests; not the per-tick path) --------------------------
    def read(self) -> list:
        """Get and return the values of the variables asked for, as Python numbers (floats
        for numeric kinds)."""
        self.get()
        if not self.native:
            return list(self.values)
        if self.n == len(self.requested):
            return [float(v) for v in self.values]
        return [float(self.values[self.position[v]]) for v in self.requested]

    def write(self, values) -> None:
        """Set the variables asked for to ``values`` (converted to the FMI type); the other
        elements of their arrays keep the values the buffer holds."""
        if self.native:
            convert = {"boolean": bool, "integer": int}.get(self.kind, float)
            if self.n == len(self.requested):
                self.values[:] = [convert(v) for v in values]
            else:
                for v, x in zip(self.requested, values):
                    self.values[self.position[v]] = convert(x)
        else:
            self.values = [str(v) for v in values]
        self.put()
