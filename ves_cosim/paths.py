"""Where the application finds the project's files and keeps built FMUs."""
from __future__ import annotations

import os
from pathlib import Path

import components

COMPONENTS_DIR = Path(components.__file__).resolve().parent
PROJECT_DIR = COMPONENTS_DIR.parent
SCENARIO_DIR = PROJECT_DIR / "scenarios"


def default_fmu_dir() -> Path:
    """``$VES_FMU_DIR`` if set, else ``fmus/`` beside the ``components`` package."""
    env = os.environ.get("VES_FMU_DIR")
    return Path(env) if env else PROJECT_DIR / "fmus"
