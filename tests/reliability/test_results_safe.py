"""Results that cannot be lost, mixed or redirected (master/output_folder.py, interrupts.py,
process_exit.py, tempfiles.py): each test reproduces one way the files of a run went wrong
before, by a hostile folder, two runs at once, a signal or a kill at a bad moment, a full
disk, or an FMU that misbehaves."""
from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from scipy.io import loadmat

from conftest import probe_pair
from ves_cosim.cli import main

ROOT = Path(__file__).resolve().parents[2]
PLOT = '[[plots]]\nfile = "y.png"\nsignals = ["a.y"]\n'


def run(capsys, *args):
    capsys.readouterr()
    rc = main(list(map(str, args)))
    out = capsys.readouterr()
    assert "Traceback" not in out.err, out.err
    return rc, out.err


def manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def cli(args, env=None, **kw):
    """The command line in a process of its own (``python -m ves_cosim.cli``)."""
    return subprocess.Popen([sys.executable, "-m", "ves_cosim.cli", *map(str, args)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})}, **kw)


def wait_for(path: Path, timeout=120.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.is_file():
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.05)


# -- writes through links --------------------------------------------------------------------

def test_links_planted_under_result_names_are_never_followed(write_scenario, tmp_path, capsys):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    path = write_scenario(probe_pair(stop="0.05", extra='[output]\ndirectory = "out"\n' + PLOT))
    out = path.parent / "out"
    out.mkdir()
    for name in ("results.csv", "results.mat", "y.png", "manifest.json", ".manifest.json.partial", "previous"):
        (out / name).symlink_to(victim)
    rc, err = run(capsys, "run", path, "-q")
    assert rc == 0, err
    assert victim.read_text() == "precious\n"
    for name in ("results.csv", "results.mat", "y.png", "manifest.json"):
        assert (out / name).is_file() and not (out / name).is_symlink(), name
    assert manifest(out)["status"] == "ok"
    assert loadmat(out / "results.mat")["values"].shape[0] == 51
    assert (out / "previous" / "results.csv").is_symlink()      # moved aside as a link, not followed


# -- inputs are never outputs ------------------------------------------------------------------

def test_a_declared_output_file_may_not_name_the_scenario(tmp_path, capsys):
    path = tmp_path / "cal.toml"
    text = ('[simulation]\nstop = 0.02\n[instances.controller]\ncomponent = "controller"\nstep = 0.01\n'
            '[instances.controller.parameters]\nmode = "calibration"\n'
            '"calibration.output" = { path = "cal.toml" }\n')
    path.write_text(text)
    rc, err = run(capsys, "validate", path)
    assert rc == 2 and "calibration.output" in err and "the scenario" in err, err
    assert path.read_text() == text


def test_a_default_output_folder_that_is_the_working_folder_is_refused(tmp_path, monkeypatch, capsys):
    scenario_dir = tmp_path / "results"       # results/<stem> with the stem ".." is the working folder
    scenario_dir.mkdir()
    path = tmp_path / "...toml"
    path.write_text(probe_pair(stop="0.01"))
    monkeypatch.chdir(tmp_path)
    rc, err = run(capsys, "validate", path)
    assert rc == 2 and "working folder" in err, err
    rc, err = run(capsys, "run", path, "--out", ".", "-q")
    assert rc == 2 and "working folder" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["...toml", "results"]


# -- one writer per folder, nothing mixed ------------------------------------------------------------

@pytest.mark.slow
def test_a_second_run_into_a_claimed_folder_is_refused_at_once(write_scenario, tmp_path):
    path = write_scenario(probe_pair(stop="40", record=("a.steps",)))
    out = tmp_path / "out"
    first = cli(["run", path, "--out", out, "-q"])
    wait_for(out / "manifest.json")
    second = cli(["run", path, "--out", out, "-q"])
    _, err = second.communicate(timeout=60)
    assert second.returncode == 2, err
    assert f"output folder {out} is in use by another run (process {first.pid})" in err, err
    first.send_signal(signal.SIGINT)
    first.communicate(timeout=60)
    lines = (out / "results.csv").read_text().splitlines()
    assert lines[0] == '"time","a.steps"' and sum(line.startswith('"time"') for line in lines) == 1
    steps = [float(line.split(",")[1]) for line in lines[1:]]
    assert steps == list(range(len(steps)))          # one run's rows, in order, none interleaved


@pytest.mark.slow
def test_a_kill_while_the_mat_file_is_written_leaves_the_complete_earlier_one(write_scenario, tmp_path):
    path = write_scenario(probe_pair(stop="0.5"))
    out = tmp_path / "out"
    assert cli(["run", path, "--out", out, "-q"]).wait(timeout=120) == 0
    before = (out / "results.mat").read_bytes()
    killed = cli(["run", path, "--out", out, "-q"], env={"VES_TEST_HOOK": "mat:kill"})
    killed.communicate(timeout=120)
    assert killed.returncode == -signal.SIGKILL
    assert (out / "results.mat").read_bytes() == before       # the old one, whole
    assert loadmat(out / "results.mat")["values"].shape[0] == 501
    m = manifest(out)
    assert m["status"] == "running" and "results.mat" not in m["files"]     # not claimed as this run's


def test_a_run_into_another_runs_folder_moves_that_runs_files_aside(write_scenario, tmp_path, capsys):
    out = tmp_path / "out"
    other = write_scenario(probe_pair(stop="0.02", extra=PLOT), name="other")
    assert run(capsys, "run", other, "--out", out, "-q")[0] == 0
    assert set(manifest(out)["files"]) == {"results.csv", "results.mat", "y.png", "manifest.json"}
    (out / "notes.txt").write_text("mine\n")
    ours = write_scenario(probe_pair(stop="0.02", extra='[output]\nformats = ["csv"]\n'), name="ours")
    assert run(capsys, "run", ours, "--out", out, "-q")[0] == 0
    m = manifest(out)
    assert set(m["files"]) == {"results.csv", "manifest.json"}
    assert not (out / "results.mat").exists() and not (out / "y.png").exists()
    assert {p.name for p in (out / "previous").iterdir()} == {"results.mat", "y.png", "results.csv"}
    assert (out / "notes.txt").read_text() == "mine\n"          # not the previous run's: left alone


@pytest.mark.slow
def test_a_full_disk_ends_the_run_with_whole_rows_and_a_final_manifest(write_scenario, tmp_path):
    # long reals (y = 0.001 steps): the CSV, not the binary row spool, reaches the limit first
    path = write_scenario(probe_pair(stop="100", a_parameters="slope = 0.001", record=("a.steps", "a.y", "b.u_seen")))
    out = tmp_path / "out"

    def small_files():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)       # a write past the limit fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, 1_000_000))

    proc = cli(["run", path, "--out", out, "-q"], preexec_fn=small_files)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 3, err
    assert "Traceback" not in err and "results.csv" in err and "File too large" in err, err
    m = manifest(out)
    assert m["status"] == "failed" and "results.csv" in m["message"]
    text = (out / "results.csv").read_bytes()
    assert text.endswith(b"\n") and len(text) <= 1_000_000
    rows = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    assert list(rows[:, 1]) == list(range(len(rows)))       # every row whole, none cut


# -- signals, to the last file --------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("hook, code, plots", [("plot:term", 143, True), ("mat:int2", 130, False)],
                         ids=["sigterm-while-plotting", "two-sigints-while-writing"])
def test_a_signal_while_the_files_are_written_still_ends_with_a_final_manifest(hook, code, plots, write_scenario,
                                                                              tmp_path):
    path = write_scenario(probe_pair(stop="0.2", extra=PLOT))
    out = tmp_path / "out"
    proc = cli(["run", path, "--out", out, "-q"], env={"VES_TEST_HOOK": hook})
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err, err
    m = manifest(out)
    assert m["status"] == "interrupted", m
    assert loadmat(out / "results.mat")["values"].shape[0] == 201
    assert (out / "y.png").is_file() == plots and ("y.png" in m["files"]) == plots
    if not plots:
        assert "plots skipped" in m["message"]


@pytest.mark.slow
def test_sigterm_while_an_isolated_instance_hangs_ends_within_a_second(write_scenario, tmp_path):
    text = probe_pair(stop="10", a_parameters="hang_at_step = 5", extra="").replace(
        "[simulation]\n", "[simulation]\nisolate = true\n")
    out = tmp_path / "out"
    proc = cli(["run", write_scenario(text), "--out", out, "-q"])
    wait_for(out / "manifest.json")
    time.sleep(0.5)                        # inside the hanging step
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - t0 < 1.0 + 0.5, err     # the run ends within a second (and a little exit time)
    assert proc.returncode == 143, err
    assert manifest(out)["status"] == "interrupted"


@pytest.mark.slow
def test_ctrl_c_while_a_host_starts_reaches_only_the_master(write_scenario, tmp_path):
    text = probe_pair(stop="1").replace("[simulation]\n", "[simulation]\nisolate = true\n")
    proc = cli(["run", write_scenario(text), "--out", tmp_path / "out", "-q"],
               env={"VES_TEST_HOOK": "host-started:int"})
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err


@pytest.mark.slow
def test_ctrl_c_works_though_an_in_process_fmu_ignores_sigint(write_scenario, tmp_path):
    path = write_scenario(probe_pair(stop="2000", a_parameters="ignore_sigint = true", record=("a.steps",)))
    out = tmp_path / "out"
    proc = cli(["run", path, "--out", out, "-q"])
    wait_for(out / "manifest.json")
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert manifest(out)["status"] == "interrupted"


# -- an FMU that ends the process ---------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("how", ["exit", "sys.exit"])
def test_an_fmu_calling_exit_in_process_is_a_failed_run(how, write_scenario, tmp_path):
    path = write_scenario(probe_pair(stop="1", a_parameters=f'exit_at_step = 7\nexit_code = 0\nexit_with = "{how}"'))
    out = tmp_path / "out"
    proc = cli(["run", path, "--out", out, "-q"])
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 3, err
    m = manifest(out)
    # the C library's exit() ends the process (the exit hooks write the manifest); pythonfmu
    # catches a SystemExit in the FMU's code as a fatal error of that instance
    said = "ended the master's process" if how == "exit" else "fmi2DoStep returned fatal"
    assert m["status"] == "failed" and said in m["message"] and "instance 'a'" in m["message"], m
    rows = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    assert len(rows) >= 1 and rows[-1, 0] <= 0.007 + 1e-12


# -- hosts tied to the master, no temporary files left ------------------------------------------------------

def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="finds the host through /proc")
def test_a_host_dies_with_its_sigkilled_master_and_the_next_run_removes_the_leftovers(write_scenario, tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    text = probe_pair(stop="10", a_parameters="hang_at_step = 3").replace(
        "[simulation]\n", "[simulation]\nisolate = true\nwatchdog = 0\n")
    out = tmp_path / "out"
    proc = cli(["run", write_scenario(text), "--out", out, "-q"], env={"TMPDIR": str(tmp)})
    wait_for(out / "manifest.json")
    time.sleep(0.5)
    hosts = _children(proc.pid)
    assert hosts, "no host process"
    proc.kill()
    proc.communicate(timeout=30)
    deadline = time.monotonic() + 2.0
    while any(Path(f"/proc/{h}").exists() and "Z" not in Path(f"/proc/{h}/stat").read_text().split()[2]
              for h in hosts if Path(f"/proc/{h}/stat").exists()):
        assert time.monotonic() < deadline, "the host outlived its master by 2 s"
        time.sleep(0.05)
    assert [p.name for p in tmp.iterdir() if p.name.startswith("ves_")]       # the killed master's folder
    ok = cli(["run", write_scenario(probe_pair(stop="0.01"), name="next"), "--out", tmp_path / "o2", "-q"],
             env={"TMPDIR": str(tmp)})
    assert ok.wait(timeout=120) == 0
    assert not [p.name for p in tmp.iterdir() if p.name.startswith("ves_")]


@pytest.mark.slow
@pytest.mark.parametrize("fault", ["crash_at_step = 3", "hang_at_step = 3\nhang_masks_signals = true"],
                         ids=["host-crash", "native-hang-in-process"])
def test_no_temporary_folder_is_left_after_a_crash_or_a_stuck_call(fault, write_scenario, tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    isolate = "crash" in fault
    text = probe_pair(stop="1", a_parameters=fault).replace(
        "[simulation]\n", "[simulation]\n" + ("isolate = true\n" if isolate else "watchdog = 1\n"))
    proc = cli(["run", write_scenario(text), "--out", tmp_path / "out", "-q"], env={"TMPDIR": str(tmp)})
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 3, err
    assert not list(tmp.iterdir()), list(tmp.iterdir())


# -- every I/O and unpacking error is one message ------------------------------------------------------------

@pytest.mark.parametrize("where", ["file", "below-a-file"])
def test_an_output_folder_that_is_a_file_is_one_message(where, write_scenario, tmp_path, capsys):
    path = write_scenario(probe_pair(stop="0.01"))
    target = tmp_path / "f.txt"
    target.write_text("x")
    out = target if where == "file" else target / "sub"
    rc, err = run(capsys, "run", path, "--out", out, "-q")
    assert rc == 2 and str(out if where == "file" else target) in err and "is a file" in err, err


def _readonly_mount(folder: Path) -> bool:
    folder.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(folder)],
                          capture_output=True).returncode == 0


def test_a_read_only_output_folder_is_one_message(write_scenario, tmp_path, capsys):
    ro = tmp_path / "ro"
    if os.geteuid() != 0 or not _readonly_mount(ro):
        if not ro.exists():
            ro.mkdir()
        if os.geteuid() == 0:
            pytest.skip("needs a read-only file system (mount) or an unprivileged user")
        ro.chmod(0o500)
    try:
        path = write_scenario(probe_pair(stop="0.01"))
        for out in (ro, ro / "sub"):
            rc, err = run(capsys, "run", path, "--out", out, "-q")
            assert rc == 2 and str(ro) in err, err
            assert "read-only" in err.lower() or "permission denied" in err.lower(), err
    finally:
        subprocess.run(["umount", str(ro)], capture_output=True)


def _probe_archive(tmp_path: Path, change) -> Path:
    from ves_cosim.builders import ensure_built
    src = ensure_built("probe")
    dst = tmp_path / "bad.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            change(zout, info, zin.read(info.filename))
    return dst


def _corrupt_binary(zout, info, data):
    if info.filename.endswith(".so"):
        info.compress_type = zipfile.ZIP_STORED
        zout.writestr(info, data)
        return
    zout.writestr(info, data)


@pytest.mark.parametrize("kind", ["bad-crc", "illegal-name"])
def test_an_fmu_archive_that_cannot_be_unpacked_is_one_message(kind, write_scenario, tmp_path, capsys):
    def change(zout, info, data):
        if kind == "illegal-name" and info.filename == "modelDescription.xml":
            zout.writestr("resources\\\\evil.txt", b"x")     # a backslash: fmpy refuses the name
        zout.writestr(info, data)
    fmu = _probe_archive(tmp_path, change)
    if kind == "bad-crc":             # flip a byte inside a stored (uncompressed) member
        raw = bytearray(fmu.read_bytes())
        with zipfile.ZipFile(fmu) as z:
            info = next(i for i in z.infolist() if i.filename.endswith(".py"))
        offset = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra) + 5
        raw[offset] ^= 0xFF
        fmu.write_bytes(bytes(raw))
    text = f'[simulation]\nstop = 0.01\n[instances.a]\nfmu = "{fmu}"\nstep = 0.005\n'
    rc, err = run(capsys, "run", write_scenario(text), "--out", tmp_path / "out", "-q")
    assert rc == 2, err
    assert "bad.fmu" in err and err.count("ves-cosim:") == 1, err


def test_an_ssp_with_a_symlink_member_is_one_message(tmp_path, capsys):
    ssp = tmp_path / "linked.ssp"
    with zipfile.ZipFile(ssp, "w") as z:
        link = zipfile.ZipInfo("resources")
        link.external_attr = (0o120777 << 16)
        z.writestr(link, "/etc")
        z.writestr("resources/passwd", "x")
        z.writestr("SystemStructure.ssd", "<x/>")
    rc, err = run(capsys, "validate", ssp)
    assert rc == 2 and "symbolic link" in err and "linked.ssp" in err, err


@pytest.mark.parametrize("name, says", [("a\u0000b.png", "NUL"), ("x" * 300 + ".png", "at most 255")])
def test_a_plot_file_name_no_file_system_takes_is_refused_at_load(name, says, write_scenario, capsys):
    escaped = name.replace("\0", "\\u0000")          # TOML's escape of a NUL byte
    text = probe_pair(stop="0.01") + f'[[plots]]\nfile = "{escaped}"\nsignals = ["a.y"]\n'
    rc, err = run(capsys, "validate", write_scenario(text))
    assert rc == 2 and "plots[0].file" in err and says in err, err


def test_a_nul_byte_in_a_declared_output_file_is_refused_at_load(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text('[simulation]\nstop = 0.02\n[instances.controller]\ncomponent = "controller"\nstep = 0.01\n'
                    '[instances.controller.parameters]\n"calibration.output" = "a\\u0000b.toml"\n')
    rc, err = run(capsys, "validate", path)
    assert rc == 2 and "NUL byte" in err and "calibration.output" in err, err


@pytest.mark.parametrize("args, code, stream, text", [
    (["--help"], 0, "stdout", "usage: ves-cosim"),
    (["run", "--help"], 0, "stdout", "usage: ves-cosim run"),
    (["no-such-command"], 2, "stderr", "invalid choice: 'no-such-command'"),
])
def test_the_commands_own_help_and_usage_errors_end_with_their_exit_code(args, code, stream, text):
    """argparse ends them with SystemExit; the command still ends through exit_now (with the
    native exit hook in place the C library's exit called into a finalised Python: exit 139)."""
    proc = cli(args)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, (proc.returncode, err)
    assert text in (out if stream == "stdout" else err)
