"""FMU adapter of the rigid payload (``payload``): base acceleration in, wrench out.

It samples the base acceleration when a step begins and outputs the payload's reaction
for the rest of the step: with its step equal to the admittance model's and placed after
it in a Gauss-Seidel order, this is the sensor sample-and-hold of report appendix E.
Before its first step nothing has been sampled, so its initial output is zero: that also
keeps initialization free of the algebraic loop base acceleration -> reaction -> base
acceleration, which a fixed-point iteration cannot settle for mass ratios above one.
"""
from __future__ import annotations

from ..fmu_adapter import (INERTIA_LABELS, TWIST_DOT_LABELS, TWIST_DOT_UNITS, WRENCH_LABELS, WRENCH_UNITS,
                           XYZ_LABELS, CoreAdapter, Var, vector)
from . import core


class Payload(CoreAdapter):
    MODEL_NAME = "payload"
    DESCRIPTION = "Rigid payload on an accelerating base: the added mass of report appendix E (eq E.3)"
    DEFAULT_STEP = "1/100"
    VARIABLES = [
        Var("mass", "real", "parameter", "Payload mass m1", "kg", 0.0),
        *vector("com", 3, "real", "parameter", "Centre of mass from the base reference point", "m", 0.0,
                XYZ_LABELS),
        *vector("inertia", 6, "real", "parameter", "Inertia about the centre of mass", "kg.m2", 0.0,
                INERTIA_LABELS),
        *vector("acceleration", 6, "real", "input", "Base acceleration (a, alpha) of the reference point, in {I}",
                TWIST_DOT_UNITS, 0.0, TWIST_DOT_LABELS),
        *vector("wrench", 6, "real", "output", "Wrench the payload exerts on the base, about the reference point, in {I}, "
                "from the acceleration sampled when the last step began (zero before the first step)",
                WRENCH_UNITS, labels=WRENCH_LABELS, init_depends_on_inputs=False),
    ]
    CORE = core
    INPUTS = core.PayloadInputs
    INPUT_MAP = {"acceleration": "acceleration"}
    OUTPUT_MAP = {"wrench": "wrench"}

    def parameters(self, period_s: float) -> core.PayloadParams:
        return core.PayloadParams(self.scalar("mass"), self.vec("com", 3),
                                  core.inertia_matrix(*self.vec("inertia", 6)))
