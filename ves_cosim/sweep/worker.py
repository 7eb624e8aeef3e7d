"""The process that runs a sweep's tasks, one after another, and its handle (:class:`Worker`).

A worker is a fresh interpreter (``python -m ves_cosim.sweep.worker FD PARENT``) talking to
the process that started it over a socket pair: it receives a :class:`.task.Task`, runs it
(:func:`.task.run_task`), sends back the record, and waits for the next. The imports, the
FMUs' extraction and their Python modules stay loaded between runs, so a run costs its
stepping and little more.

What a run does to its process stays with the worker: an FMU that crashes (a segfault),
ends the process (``exit``) or hangs in native code past the watchdog (which then writes
the run's manifest and ends the process with exit code 3) ends that worker alone; its
handle reports the run as failed (with what the run's manifest says, if it got that far)
and the caller starts a new worker for the next run.

The worker runs in a session of its own, so a Ctrl-C at the terminal reaches only the
process that dispatches the runs, which forwards one SIGINT to each busy worker
(:meth:`Worker.interrupt`): the run in progress then ends as interrupted with its files
written (:mod:`master.interrupts`). It dies with its parent (Linux's PR_SET_PDEATHSIG, or a
thread watching it) and ends when the socket closes.
"""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
from multiprocessing.connection import Connection
from pathlib import Path

from .task import Task

#: the folder the packages are imported from: the worker imports the same ones
_ROOT = str(Path(__file__).resolve().parents[2])
#: s a new worker may take to import what a run needs before it is given up
START_TIMEOUT_S = 120.0


class WorkerDied(Exception):
    """The worker process ended while (or before) running a task; the message says how."""


class Worker:
    """The handle of one worker process (module doc); ``task`` is the task it runs, if any."""

    def __init__(self, verbose: int = 0):
        ours, theirs = socket.socketpair()
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([_ROOT, *filter(None, [env.get("PYTHONPATH")])])
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        with theirs:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "ves_cosim.sweep.worker", str(theirs.fileno()), str(os.getpid()), str(verbose)],
                pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL, start_new_session=True)
        self.conn = Connection(ours.detach())
        self.task: Task | None = None
        self.ready = False
        self.interrupted = False

    @property
    def pid(self) -> int:
        return self.process.pid

    def fileno(self) -> int:
        return self.conn.fileno()

    def start(self, task: Task) -> None:
        self.task = task
        self.interrupted = False
        try:
            self.conn.send(task)
        except OSError:
            pass        # it has died: the next receive says how

    def receive(self) -> dict | None:
        """What the worker sent: None for its greeting, else the record of its task. Raises
        :class:`WorkerDied` if it ended."""
        try:
            message = self.conn.recv()
        except (EOFError, OSError):
            raise WorkerDied(self._how()) from None
        if message == "ready":
            self.ready = True
            return None
        self.task = None
        return message

    def _how(self) -> str:
        try:
            code = self.process.wait(10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            code = self.process.wait()
        self.conn.close()
        if code < 0:
            return f"killed by {signal.Signals(-code).name}"
        return f"exit code {code}"

    def interrupt(self) -> None:
        """Forward one SIGINT: the run in progress ends as interrupted, its files written."""
        if not self.interrupted and self.process.poll() is None:
            self.interrupted = True
            os.kill(self.process.pid, signal.SIGINT)

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        self.conn.close()

    def close(self) -> None:
        """End an idle worker: the socket's end tells it to exit."""
        self.conn.close()
        try:
            self.process.wait(10)
        except subprocess.TimeoutExpired:
            self.kill()


def died_record(task: Task, how: str) -> dict:
    """The record of a run whose worker ended under it: failed, saying how, and what the
    run's manifest says if the run wrote one (the watchdog and an FMU's ``exit`` do)."""
    from .task import metrics_hash
    message = f"the worker process running it ended ({how}); a new worker took over"
    try:
        manifest = json.loads((Path(task.folder) / "manifest.json").read_text(encoding="utf-8"))
        if manifest.get("status") == "failed":
            message = f"{manifest.get('message')} ({message})"
    except (OSError, ValueError):
        pass
    return {"index": task.index, "key": task.key, "status": "failed", "message": message, "metrics": {},
            "metrics_hash": metrics_hash(task.metrics), "host": socket.gethostname(), "wall_s": float("nan")}


def _serve(conn: Connection) -> None:
    from . import task as tasks
    conn.send("ready")
    while True:
        try:
            item = conn.recv()
        except (EOFError, OSError):
            return
        tasks.STOP["signal"] = 0
        conn.send(tasks.run_task(item))


def _stop(signum, frame):
    from . import task as tasks
    tasks.STOP["signal"] = signum


if __name__ == "__main__":      # python -m ves_cosim.sweep.worker FD PARENT_PID VERBOSE
    from master.proxy import tie_to_master
    tie_to_master(int(sys.argv[2]))
    # between runs a signal only marks the next run as not to start; during a run the
    # master's own handlers take over (master/interrupts.py) and end it as interrupted
    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    import logging
    logging.basicConfig(level=[logging.WARNING, logging.INFO, logging.DEBUG][min(int(sys.argv[3]), 2)],
                        format="%(levelname)s %(name)s: %(message)s")
    if int(sys.argv[3]) == 0:   # a scenario's warnings go into its run's record; the sweep reports them once
        logging.getLogger("master.scenario").setLevel(logging.ERROR)
    from master.process_exit import exit_now, install_native_hook
    install_native_hook()
    _serve(Connection(int(sys.argv[1])))
    exit_now(0)
