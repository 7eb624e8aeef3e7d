"""SIGINT and SIGTERM end a run as interrupted: no FMU blamed, every instance freed,
results flushed, the manifest says so, the exit code is 128 + the signal."""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import master
from conftest import probe_pair
from master.interrupts import Interrupted

LONG = probe_pair(stop=2000, record=("a.steps", "b.u_seen"))


def _run_and_signal(write_scenario, tmp_path, signum):
    scenario = write_scenario(LONG)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ves_cosim.cli", "run", str(scenario), "--out", str(out), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    manifest = out / "manifest.json"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not manifest.is_file():
        time.sleep(0.1)
    time.sleep(1.0)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    return proc.returncode, err, out


@pytest.mark.slow
@pytest.mark.parametrize("signum,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_ends_the_run_as_interrupted_with_its_results(write_scenario, tmp_path, signum, code):
    rc, err, out = _run_and_signal(write_scenario, tmp_path, signum)
    assert rc == code, err
    assert "interrupted by " + signal.Signals(signum).name in err and "Traceback" not in err
    assert "instance '" not in err                 # no FMU is blamed
    m = json.loads((out / "manifest.json").read_text())
    assert m["status"] == "interrupted" and m["end_time"] > 0
    rows = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    assert len(rows) == int(round(m["end_time"] / 0.001)) + 1     # every row up to the end
    assert (out / "results.mat").is_file()


def test_through_the_api_an_interrupt_raises_keyboard_interrupt_with_the_results(write_scenario, tmp_path):
    import threading
    import os
    scenario = master.load(write_scenario(LONG))
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt) as info:
        master.run(scenario, tmp_path / "api")
    timer.cancel()
    exc = info.value
    assert isinstance(exc, Interrupted) and exc.exit_code == 130
    assert exc.results is not None and len(exc.results) > 10
    assert signal.getsignal(signal.SIGINT) is before               # the handler is restored
    assert json.loads((tmp_path / "api" / "manifest.json").read_text())["status"] == "interrupted"
