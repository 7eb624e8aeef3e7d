"""Resources of many runs in one process: memory, open files and temporary folders.

A long-lived process (a parameter sweep, a notebook, a server) runs scenario after
scenario; each run must give back what it took. Measured over 200 runs of the probe
scenario after 20 warm-up runs (which fill the process's bounded caches: the FMU's
extraction and imported modules, regular expressions, fmpy's and importlib's lookups):

- memory: the Python heap (tracemalloc) may grow by at most 2 KiB per run. What
  remains is pythonfmu 0.7's own, in its native wrapper: at every instantiation it
  keeps the list and the text it makes of a class's MRO and the string it puts on
  ``sys.path`` (about 0.8 KB per instance with the builder's entry module; see
  ves_cosim/builders/pythonfmu.py). An instance that returned fmi2Fatal is abandoned,
  not freed (FMI 2.0 section 2.1.3, master/fmi.py), and keeps its memory by design;
  the probe scenario has none.
- open files: the process's descriptors (/proc/self/fd) are as many after as before.
- temporary folders: nothing new in the temporary folder (the row spools ``ves_rows_*``
  and any fmpy extraction are removed; the FMU's one extraction per process,
  ``ves_fmu_*``, is made during the warm-up and reused).
"""
from __future__ import annotations

import gc
import os
import shutil
import sys
import tempfile
import tracemalloc
from pathlib import Path

import pytest

import master
from ves_cosim import builders

RUNS = 200     # a leak at the bound grows the heap by 400 KiB over them, far above the noise
WARM_UP = 20
MAX_GROWTH_PER_RUN = 2048   # bytes

SCENARIO = """
[simulation]
stop = 0.05

[instances.a]
fmu = "{fmu}"
step = "0.01"
[instances.a.parameters]
slope = 1.0

[record]
variables = ["a.steps", "a.y"]
"""

linux_only = pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="counts /proc/self/fd")


def _open_files() -> int:
    return len(os.listdir("/proc/self/fd"))


def _tree(folder: Path) -> list[str]:
    """Every file and folder under ``folder``, relative (the process's private temporary
    folder, master/tempfiles.py, is made there when this test is the process's first use)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.slow
@linux_only
def test_200_runs_keep_memory_files_and_temporary_folders_flat(tmp_path, monkeypatch):
    fmu = tmp_path / "probe.fmu"     # a copy: a rebuild of fmus/ meanwhile would be a new FMU
    shutil.copyfile(builders.ensure_built("probe", "2.0"), fmu)
    scenario = tmp_path / "probe.toml"
    scenario.write_text(SCENARIO.format(fmu=fmu.as_posix()), encoding="utf-8")
    out = tmp_path / "out"
    scratch = tmp_path / "tmp"        # this process's temporary folder only (others share /tmp)
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))

    def run() -> None:
        result = master.run(scenario, out, plots=False)
        assert len(result.outcome.data) == 6

    for _ in range(WARM_UP):
        run()
    gc.collect()
    files, tree, path_entries = _open_files(), _tree(scratch), len(sys.path)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        for _ in range(RUNS):
            run()
        gc.collect()
        grown = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    per_run = grown / RUNS
    assert per_run <= MAX_GROWTH_PER_RUN, f"the heap grew by {per_run:.0f} B per run"
    assert _open_files() == files
    assert _tree(scratch) == tree
    top = os.listdir(scratch)
    assert all(name.startswith(("ves_fmu_", f"ves_{os.getpid()}_")) for name in top), top
    assert len(sys.path) == path_entries     # the FMU's resources folder is on it once
