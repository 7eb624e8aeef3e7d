"""VES control software (report 2.3, appendix C): the modes of testPlatform.c.

Modules: :mod:`.trajectory` (report C.8-C.10), :mod:`.safety` (report C, Safety
Checks, one function per check) and :mod:`.limits` (their limits, derived from the leg
loops), :mod:`.legs` (report C.13), :mod:`.force` (force measurement, report C.1),
:mod:`.gravity` (gravity compensation, report appendix B), :mod:`.admittance`
(admittance model, report C.2-C.7 and appendix D, exact ZOH; also the core of the
``admittance`` FMU), :mod:`.calibration` (calibration routine and file, report 2.3),
:mod:`.core` (the control loop, figs 2.12-2.13), :mod:`.params` (its parameters, checked
when built), :mod:`.modes` (where each mode's command comes from: trajectory, admittance,
calibration and collection), :mod:`.measurement` (the wrenches a step measures and what the
compensations add back), :mod:`.emulation` (the emulated structure at {P} and the
compensations' physics), :mod:`.setup` (the parameters from plain values and data files).
"""

from .admittance import (
    AdmittanceInputs,
    AdmittanceModel,
    AdmittanceParams,
    discretize,
    load_admittance_model,
    modal_model,
    physical_model,
)
from .calibration import Calibration, load_calibration, write_calibration
from .core import (
    MODES,
    ControllerInputs,
    ControllerOutputs,
    ControllerParams,
    ControllerState,
    initial_state,
    outputs,
    step,
)
from .force import ForceParams, force_params
from .gravity import GravityParams, static_wrench
from .legs import leg_commands, lengths_from_counts
from .safety import SafetyCode, SafetyLimits
from .trajectory import TrajectoryParams, TrajectorySample

__all__ = [
    "MODES",
    "ControllerInputs",
    "ControllerOutputs",
    "ControllerParams",
    "ControllerState",
    "initial_state",
    "outputs",
    "step",
    "AdmittanceInputs",
    "AdmittanceModel",
    "AdmittanceParams",
    "discretize",
    "load_admittance_model",
    "modal_model",
    "physical_model",
    "Calibration",
    "load_calibration",
    "write_calibration",
    "ForceParams",
    "force_params",
    "GravityParams",
    "static_wrench",
    "leg_commands",
    "lengths_from_counts",
    "SafetyCode",
    "SafetyLimits",
    "TrajectoryParams",
    "TrajectorySample",
]
