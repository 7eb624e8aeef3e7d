"""FMU adapter of the admittance model alone (``admittance``): wrench in, motion out.

The VES software's admittance model (report C.2-C.7, appendix D) without the platform:
an ideal emulated base. It samples the wrench when a step begins, holds it over the step
(zero-order hold) and outputs the displacement, rate and acceleration at the end of the
step, the acceleration still under the held wrench (report appendix E: that is what a
sensor sampling a rigid added mass sees). With the ``payload`` FMU this is appendix E's
idealised loop. The model's period is the FMU's step (rebuilt at the first doStep).
"""
from __future__ import annotations

from ..fmu_adapter import (POSE_ACCEL_UNITS, POSE_LABELS, POSE_RATE_UNITS, POSE_UNITS, WRENCH_LABELS,
                           WRENCH_UNITS, CoreAdapter, Var, vector)
from . import admittance


class Admittance(CoreAdapter):
    MODEL_NAME = "admittance"
    DESCRIPTION = ("Admittance model M xdd + C xd + K x = W in the six platform coordinates, exact ZOH "
                   "(report C.2-C.7, appendix D): an ideal emulated base")
    DEFAULT_STEP = "1/100"
    VARIABLES = [
        Var("admittance.file", "string", "parameter",
            "Admittance model file (TOML: [physical] M, C, K or [modal] omega, zeta, Phi); empty: report "
            "table 4.1", start=""),
        Var("admittance.form", "string", "parameter", "State space: auto, modal or physical", start="auto"),
        *vector("initial.displacement", 6, "real", "parameter", "Initial displacement of the base (reference point and small angles) in {I}", POSE_UNITS, 0.0,
                POSE_LABELS),
        *vector("initial.velocity", 6, "real", "parameter", "Initial rate of the base coordinates, in {I}", POSE_RATE_UNITS, 0.0, POSE_LABELS),
        *vector("wrench", 6, "real", "input", "Wrench on the base, about its reference point, in {I}, sampled when a step begins", WRENCH_UNITS,
                0.0, WRENCH_LABELS),
        *vector("displacement", 6, "real", "output", "Displacement x of the base (reference point and small angles) in {I}", POSE_UNITS, labels=POSE_LABELS,
                init_depends_on_inputs=False),
        *vector("velocity", 6, "real", "output", "Rate xd of the base coordinates, in {I}", POSE_RATE_UNITS, labels=POSE_LABELS,
                init_depends_on_inputs=False),
        *vector("acceleration", 6, "real", "output", "Acceleration xdd of the base coordinates under the held wrench, in {I}", POSE_ACCEL_UNITS,
                labels=POSE_LABELS),
    ]

    CORE = admittance
    INPUTS = admittance.AdmittanceInputs
    INPUT_MAP = {"wrench": "wrench"}
    OUTPUT_MAP = {"x": "displacement", "xd": "velocity", "xdd": "acceleration"}
    PERIOD_DEPENDENT = True

    def parameters(self, period_s: float) -> admittance.AdmittanceParams:
        path = self.string("admittance.file")
        model = admittance.load_admittance_model(path) if path else admittance.DEFAULT_MODEL
        return admittance.discretize(model, period_s, self.string("admittance.form"),
                                     x0=self.vec("initial.displacement", 6), xd0=self.vec("initial.velocity", 6))
