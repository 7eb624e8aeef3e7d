"""Analysis scripts that turn runs into the figures reported in the README."""
from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def variant(name: str, overrides: dict, label: str = "variant"):
    """``scenarios/<name>.toml`` with ``overrides`` (master.spec keys), as a runnable scenario
    named ``<name>_<label>`` (in memory: its relative references resolve from scenarios/)."""
    from master.scenario import Scenario
    from master.spec import ScenarioSpec
    spec = ScenarioSpec.from_file(ROOT / "scenarios" / f"{name}.toml")
    return Scenario.from_spec(spec.with_overrides(overrides, name=f"{name}_{label}"))


def study_arguments(description: str, argv=None):
    """The options of a script that reads sweeps' summaries and draws figures: ``--runs``
    (the folder holding the sweeps' output folders, default results/sweeps) and ``--out``
    (where the figures go, default docs/figures, made if missing)."""
    import argparse
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--runs", type=Path, default=ROOT / "results" / "sweeps",
                    help="the folder holding the sweeps' output folders (default results/sweeps)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures", help="where the figures go")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    return args
