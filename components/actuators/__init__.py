"""Leg actuators of the VES Stewart platform (report 2.4, 2.5).

``servo``: the six leg servo loops (building blocks, one tick); ``core``: the actuators
FMU's core, the servo loops with the forward kinematics of the platform they move.
"""

from .core import (  # noqa: F401
    ActuatorInputs,
    ActuatorOutputs,
    ActuatorParams,
    ActuatorState,
    command_counts,
    initial_state,
    step,
)
from .servo import (  # noqa: F401
    FilterSpec,
    ServoOutputs,
    ServoParams,
    ServoState,
    rest_state,
    servo_step,
)
