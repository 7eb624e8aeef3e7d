"""The three test tiers (README, "Test tiers"): ``python -m pytest`` leaves out the ``study``
tests, ``-m study`` runs them, ``-m "not slow"`` (the quick tier) leaves out both."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
STUDY = "tests/scenarios/test_srms_error_budget.py::test_the_budget_puts_the_doss_difference_on_the_legs_not_the_filter"


def collected(*args: str) -> list[str]:
    proc = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                           "tests/scenarios/test_srms_error_budget.py", *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return [line for line in proc.stdout.splitlines() if "::" in line]


@pytest.mark.slow
def test_study_tests_run_only_when_asked_for():
    everything = collected()
    assert STUDY not in everything and len(everything) > 1
    studies = collected("-m", "study")
    assert STUDY in studies and not set(studies) & set(everything), studies
    assert STUDY not in collected("-m", "not slow")
