"""An instance hosted in a process of its own (``isolate = true``), as libcosim's proxy FMUs do.

A co-simulation FMU runs native code (or, for pythonfmu, a Python interpreter) inside
the master's process: one that segfaults, calls ``exit`` or never returns takes the whole
run with it. Hosted in a child process, the same failure is the child's: the master sees
the pipe close (or stay silent past the watchdog's limit), ends the run with one
``SimulationError`` naming the instance, the FMI call and the time, keeps every row
recorded so far, and terminates and frees the other instances as on any failure.

The child is a fresh interpreter (``python -m master.proxy``, so nothing of the master's
state is forked into it, and the user's script is not imported again as multiprocessing's
*spawn* would) talking over a socket pair; it loads the FMU with this package's own :class:`FmuInstance`
and serves one request at a time. Per step there is one round trip: the inputs set since
the last step travel with the step request, and the reply carries the values of every
output port after the step, which the master's ``get`` then reads from the cache (an
FMU's outputs cannot change between its steps). Anything else (initialization, a ``get``
after a ``set``) is one round trip per call. ``python benchmarks/bench_isolation.py``
prints the cost per step.

The child ignores SIGINT and SIGTERM: the master handles interruption (:mod:`.interrupts`)
and closes its instances, the hosted one included. The FMU's log messages (at the level
the master's logger ``ves.fmu.<instance>`` has) travel with each reply and are logged in
the master under that logger, as for an instance in process; those of a call the child
did not survive are lost with it.
"""
from __future__ import annotations

import ctypes
import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time as wallclock
from multiprocessing.connection import Connection
from pathlib import Path

from . import interrupts, tempfiles, test_hooks
from .errors import SimulationError, TerminateRequest, WatchdogTimeout
from .fmi import FmuFile, FmuInstance, Port, Variable, fmi_function

#: the folder the ``master`` package is imported from: the child imports the same one
_PACKAGE_ROOT = str(Path(__file__).resolve().parents[1])
#: s the child may take to start and load the FMU (an interpreter and numpy to import)
START_TIMEOUT_S = 120.0
#: s a closing child may take before it is killed
CLOSE_TIMEOUT_S = 10.0
#: s between two looks at the master's signal flag while a reply is awaited
WAIT_SLICE_S = 0.1


# -- the child -----------------------------------------------------------------------------

def _serve(conn, fmu_path: str, name: str, log_level: int) -> None:
    """The child's loop: one request, one reply, until ``close`` (or the pipe ends)."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    records: list = []
    handler = _Forward(records)
    logger = logging.getLogger(f"ves.fmu.{name}")
    logger.setLevel(log_level)
    logger.addHandler(handler)
    logger.propagate = False
    fmu = FmuFile(Path(fmu_path))
    inst = FmuInstance(fmu, name)
    ports, outputs = [], []
    step = None
    conn.send(("ok", None, []))
    while True:
        try:
            request = conn.recv()
        except EOFError:        # the master is gone
            inst.close()
            return
        op = request[0]
        try:
            reply = None
            if op == "step":
                _, t, h, pending = request
                _put(ports, pending)
                try:
                    step(t, h)
                    terminated = None
                except TerminateRequest as request:
                    terminated = request.last_successful_time
                values = []
                for p in outputs:
                    p.get()
                    values.append(list(p.values))
                reply = (values, terminated)
            elif op == "get":
                _put(ports, request[2])
                port = ports[request[1]]
                port.get()
                reply = list(port.values)
            elif op == "port":
                port = inst.port([fmu.variables[n] for n in request[1]])
                ports.append(port)
                if request[2]:
                    outputs.append(port)
                step = step or inst.stepper()
                reply = len(ports) - 1
            elif op == "set":
                _put(ports, request[3])
                inst.set([fmu.variables[n] for n in request[1]], request[2])
            elif op == "instantiate":
                inst.instantiate()
            elif op == "enter":
                inst.enter_initialization(request[1], request[2])
            elif op == "exit":
                inst.exit_initialization()
            elif op == "close":
                inst.close()
                conn.send(("ok", None, handler.take()))
                return
            conn.send(("ok", reply, handler.take()))
        except SimulationError as exc:
            conn.send(("error", exc.detail, exc.time, exc.variable, handler.take()))


class _Forward(logging.Handler):
    """Keeps the child's log records (level, message) for the next reply."""

    def __init__(self, records: list):
        super().__init__()
        self.records = records

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append((record.levelno, record.getMessage()))

    def take(self) -> list:
        taken, self.records[:] = list(self.records), []
        return taken


def _put(ports: list, pending: list) -> None:
    for index, values in pending:
        port = ports[index]
        if port.native:
            port.values[:] = values
        else:
            port.values = list(values)
        port.put()


# -- the master's side ------------------------------------------------------------------------

class ProxyInstance:
    """An :class:`.fmi.Instance` whose FMU runs in a child process.

    ``watchdog`` (s, 0: none) bounds every call: a call that has not returned by then ends
    the child (SIGKILL) and raises :class:`WatchdogTimeout`. A child that ends by itself
    (a crash, ``exit``) raises ``SimulationError`` naming the exit code or signal."""

    def __init__(self, fmu: FmuFile, name: str, watchdog: float = 0.0):
        self.fmu = fmu
        self.name = name
        self.watchdog = float(watchdog)
        self.time: float | None = None
        self._process = None
        self._conn = None
        self._ports: list[ProxyPort] = []
        self._outputs: list[ProxyPort] = []
        self._pending: dict[int, list] = {}
        self._fresh = False     #: the output ports' cached values are the FMU's current ones
        self._log = logging.getLogger(f"ves.fmu.{name}")

    # -- the calls -------------------------------------------------------------------------
    def _call(self, request: tuple, function: str, t: float | None, limit: float | None = None):
        conn = self._conn
        if conn is None:
            raise SimulationError(self.name, f"{function}: its process has already ended", t)
        try:
            conn.send(request)
        except (BrokenPipeError, OSError):
            self._ended(function, t)
        limit = self.watchdog if limit is None else limit
        self._wait(conn, function, t, limit)
        try:
            reply = conn.recv()
        except (EOFError, OSError):
            self._ended(function, t)
        for level, message in reply[-1]:
            self._log.log(level, "%s", message)
        if reply[0] == "error":
            raise SimulationError(self.name, reply[1], reply[2], reply[3])
        return reply[1]

    def _wait(self, conn, function: str, t: float | None, limit: float, timeout_error=None) -> None:
        """Wait for the child's reply, at most ``limit`` s (0: no limit), in slices: a signal
        to the master ends the wait within a slice (the child, which may hang, is killed),
        so an interrupted run ends in well under a second."""
        deadline = wallclock.monotonic() + limit if limit > 0 else None
        while not conn.poll(WAIT_SLICE_S):
            signum = interrupts.pending()
            if signum:
                self._kill()
                raise interrupts.Interrupted(signum, t if t is not None else 0.0,
                                             f"while instance '{self.name}' ran {function} in its own process")
            if deadline is not None and wallclock.monotonic() > deadline:
                self._kill()
                if timeout_error is not None:
                    raise timeout_error
                raise WatchdogTimeout(self.name, function, limit, t, abandoned=False)

    def _ended(self, function: str, t: float | None):
        """Raise the error of a child that ended by itself during ``function``."""
        try:
            code = self._process.wait(CLOSE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self._process.kill()
            code = self._process.wait()
        self._conn.close()
        self._conn = None
        if code is not None and code < 0:
            how = f"killed by {signal.Signals(-code).name}"
        else:
            how = f"exit code {code}"
        raise SimulationError(self.name, f"{function} failed: the process hosting the instance ended ({how})", t)

    def _kill(self, grace: float = 0.0) -> None:
        """End the child: after ``grace`` s for it to exit by itself, by SIGKILL."""
        if self._process is not None and self._process.poll() is None:
            try:
                self._process.wait(grace)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    # -- lifecycle -------------------------------------------------------------------------
    def instantiate(self) -> None:
        ours, theirs = socket.socketpair()
        level = self._log.getEffectiveLevel()
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([_PACKAGE_ROOT, *filter(None, [env.get("PYTHONPATH")])])
        env[tempfiles.ENV] = str(tempfiles.folder())     # its files go with the master's
        # started with SIGINT blocked (the mask is inherited through fork and exec): Ctrl-C
        # at the terminal reaches the master alone, which ends the run and then the host
        blocked = threading.current_thread() is threading.main_thread()
        if blocked:
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            with theirs:
                self._process = subprocess.Popen(
                    [sys.executable, "-m", "master.proxy", str(theirs.fileno()), str(self.fmu.path), self.name,
                     str(level), str(os.getpid())], pass_fds=(theirs.fileno(),), env=env,
                    stdin=subprocess.DEVNULL)
        finally:
            if blocked:
                signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        self._conn = parent = Connection(ours.detach())
        test_hooks.reached("host-started")
        self._wait(parent, "starting its host process", None, START_TIMEOUT_S, SimulationError(
            self.name, f"its host process did not start within {START_TIMEOUT_S:g} s"))
        try:
            parent.recv()       # ("ok", None, []): the FMU is loaded
        except EOFError:
            self._ended("loading the FMU", None)
        self._call(("instantiate",), fmi_function(self.fmu, "instantiate"), None)

    def enter_initialization(self, start: float, stop: float) -> None:
        self._call(("enter", start, stop), fmi_function(self.fmu, "enter"), start)
        self.time = start

    def exit_initialization(self) -> None:
        self._call(("exit",), fmi_function(self.fmu, "exit"), self.time)

    def close(self) -> None:
        """End the instance and its process on any path (killed if it does not end)."""
        if self._conn is not None:
            try:
                self._call(("close",), fmi_function(self.fmu, "close"), self.time, CLOSE_TIMEOUT_S)
            except SimulationError as exc:
                self._log.warning("[%s] %s", self.name, exc)
            else:
                self._kill(CLOSE_TIMEOUT_S)     # it has freed the instance and is ending
                return
        self._kill()

    # -- values ----------------------------------------------------------------------------
    def port(self, variables: list[Variable]) -> "ProxyPort":
        is_output = any(v.causality != "input" for v in variables)
        index = self._call(("port", [v.name for v in variables], is_output), "binding variables", self.time)
        port = ProxyPort(self, index, variables)
        self._ports.append(port)
        if is_output:
            self._outputs.append(port)
        return port

    def set(self, variables: list[Variable], values: list) -> None:
        self._call(("set", [v.name for v in variables], list(values), self._take_pending()),
                   fmi_function(self.fmu, "set"), self.time)
        self._fresh = False

    def stepper(self):
        outputs, function = self._outputs, fmi_function(self.fmu, "step")

        def step(t: float, h: float) -> None:
            values, terminated = self._call(("step", t, h, self._take_pending()), function, t)
            for port, v in zip(outputs, values):
                port.cache(v)
            self._fresh = True
            self.time = t + h
            if terminated is not None:
                self.time = terminated
                raise TerminateRequest(self.name, t, t + h, terminated)
        return step

    def _take_pending(self) -> list:
        pending, self._pending = list(self._pending.items()), {}
        return pending


class ProxyPort(Port):
    """A :class:`.fmi.Port` whose values travel to and from the child: the same buffers
    (and ``read``/``write``), with ``put`` and ``get`` going through the proxy."""

    def __init__(self, inst: ProxyInstance, index: int, variables: list[Variable]):
        super().__init__(inst, variables)
        self.index = index
        self._cached: list | None = None

    def bind(self) -> None:
        """Nothing to look up: the child's port holds the function pointers."""

    def cache(self, values: list) -> None:
        self._cached = values

    def put(self) -> None:
        """Send on the next call (the step, as a rule): the child sets them first."""
        self.inst._pending[self.index] = list(self.values)
        self.inst._fresh = False

    def get(self) -> None:
        inst = self.inst
        if inst._fresh and self._cached is not None and not inst._pending:
            values = self._cached
        else:
            values = inst._call(("get", self.index, inst._take_pending()), fmi_function(inst.fmu, "get"),
                                inst.time)
        if self.native:
            self.values[:] = values
        else:
            self.values = list(values)


def tie_to_master(master_pid: int) -> None:
    """End this host when its master ends, whatever it is doing: the kernel kills it
    (Linux's PR_SET_PDEATHSIG), or, elsewhere, a thread that sees the parent change."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)       # PR_SET_PDEATHSIG
    except (AttributeError, OSError):
        pass
    if os.getppid() != master_pid:      # the master died before the tie was made
        os._exit(1)

    def watch():
        while os.getppid() == master_pid:
            wallclock.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, name="master-watch", daemon=True).start()


if __name__ == "__main__":      # the child: python -m master.proxy FD FMU NAME LEVEL MASTER_PID
    tie_to_master(int(sys.argv[5]))
    _serve(Connection(int(sys.argv[1])), sys.argv[2], sys.argv[3], int(sys.argv[4]))
    # End as the command line does (Python's exit handlers, flushed streams, os._exit), not
    # through the C library's exit handlers: there pythonfmu's runtime finalises its
    # interpreter after a C++ static destructor has freed what it reads (valgrind: an
    # invalid read in finalizePythonInterpreter), which now and then corrupts the heap
    # ("corrupted double-linked list" on stderr) once the instance is closed.
    from master.process_exit import exit_now
    exit_now(0)
