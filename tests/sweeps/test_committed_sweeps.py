"""Every committed sweep file (sweeps/*.toml) is read and checked as `ves-cosim sweep` checks
it before any run: its base and reference scenarios build, its overrides and metrics name
what they exist for."""
from __future__ import annotations

import pytest

from conftest import ROOT
from ves_cosim.sweep import read_sweep

SWEEPS = sorted((ROOT / "sweeps").glob("*.toml"))


def test_the_committed_sweeps_are_found():
    assert len(SWEEPS) >= 8


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.stem)
def test_a_committed_sweep_file_is_accepted(path):
    sweep = read_sweep(path)
    assert sweep.points() and sweep.metrics
