"""The same sweep file on a Dask cluster: the summary table is the local one's but for the
wall times and hosts; a crashing run is recorded once as failed and the cluster goes on."""
from __future__ import annotations

import pytest

from sweep_support import PROBE_GRID, probe_scenario, records, sweep, table, write_sweep

distributed = pytest.importorskip("distributed")
pytestmark = pytest.mark.slow

SWEEP = PROBE_GRID + """
[[metrics]]
name = "y_peak"
kind = "peak"
variable = "a.y"
[[metrics]]
name = "u_rms"
kind = "rms"
variable = "b.u_seen"
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_a_sweep_on_dask_gives_the_local_table(tmp_path, cluster):
    probe_scenario(tmp_path, stop="2")
    path = write_sweep(tmp_path, SWEEP)
    assert sweep(path, tmp_path / "local", "--workers", "2", "-q") == 0
    assert sweep(path, tmp_path / "dask", "--scheduler", cluster.scheduler_address, "-q") == 0
    local, dask = table(tmp_path / "local"), table(tmp_path / "dask")
    assert len(local) == 16 and {r["status"] for r in local} == {"ok"}

    def without(rows):
        return [{k: v for k, v in r.items() if k not in ("wall_s", "host")} for r in rows]
    assert without(dask) == without(local)
    assert all(float(r["wall_s"]) > 0 for r in dask)
    # the Dask workers' own worker processes ran the runs, several each
    assert len({r["pid"] for r in records(tmp_path / "dask").values()}) == 2


def test_a_crash_on_dask_is_one_failed_run(tmp_path, cluster):
    probe_scenario(tmp_path)
    path = write_sweep(tmp_path, SWEEP.replace('values = [0.0, 0.001, 0.002, 0.003]', 'values = [0.0]') + """
[[cases]]
"a.crash_at_step" = 0
[[cases]]
"a.crash_at_step" = 20
""")
    assert sweep(path, tmp_path / "out", "--scheduler", cluster.scheduler_address, "-q") == 3
    rows = table(tmp_path / "out")
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(rows) == 8 and len(failed) == 4
    assert all(r["a.crash_at_step"] == "20" and "SIGSEGV" in r["message"] for r in failed)
    assert len(cluster.scheduler.workers) == 2, "the Dask workers survived"
