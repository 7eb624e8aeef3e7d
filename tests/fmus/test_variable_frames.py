"""Every wrench, pose and twist variable of every built-in FMU states its frame, and every
wrench its moment point (one name, one meaning: a reader of a result file must never
guess which frame a number is in)."""
from __future__ import annotations

import re

import pytest

from components.registry import COMPONENTS
from ves_cosim.builders.pythonfmu import adapter_class

FRAME = re.compile(r"\{[A-Z]\}")
TWIST_UNITS = {"m/s", "rad/s", "m/s2", "rad/s2"}


def _kind(v) -> str | None:
    name = v.name.split("[")[0]
    if v.unit in ("N", "N.m") and "wrench" in name:
        return "wrench"
    if name.endswith("pose") or ".pose" in name:
        return "pose"
    if v.unit in TWIST_UNITS and name.rsplit(".", 1)[-1] in ("velocity", "acceleration") and not name.startswith("leg."):
        return "twist"
    return None


@pytest.mark.parametrize("component", sorted(COMPONENTS))
def test_wrench_pose_and_twist_variables_state_their_frame(component):
    bad = []
    for v in adapter_class(component).VARIABLES:
        kind = _kind(v)
        if kind is None:
            continue
        if not FRAME.search(v.description):
            bad.append(f"{v.name}: no frame ({{I}}, {{P}}, {{S}}, {{E}}, {{F}}) in {v.description!r}")
        if kind == "wrench" and not re.search(r"\babout\b", v.description):
            bad.append(f"{v.name}: a wrench needs its moment point ('about ...') in {v.description!r}")
    assert not bad, "\n".join(bad)


def test_the_frame_check_can_fail():
    from components.fmu_adapter import Var
    v = Var("wrench.x[1]", "real", "output", "A wrench", "N")
    assert _kind(v) == "wrench" and not FRAME.search(v.description)
