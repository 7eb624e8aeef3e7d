"""Modal dynamics: a structure or an emulated base described by its modes.

``model``: the modal model (natural frequencies omega, damping ratios zeta, mass-normalised
mode shapes Phi), its continuous state space, the modes of a physical M, C, K and the
coupling of an attached body through the augmented modal mass (report 3, eqs 3.11-3.12);
``discrete``: the exact zero-order-hold discretisation (report appendix D) and the
sampled free and forced response.

Shared by the admittance model of the VES controller (report C.2-C.7), the monolithic
robot-on-base reference and the SRMS modal plant (report ch. 3).
"""

from .discrete import held_response, zoh
from .model import (
    MODAL_TOL,
    ModalModel,
    ModalStateSpace,
    accelerations,
    augmented_mass,
    from_physical,
    modal_problems,
    modal_state_space,
    modes_of_physical,
)

__all__ = [
    "MODAL_TOL",
    "ModalModel",
    "ModalStateSpace",
    "accelerations",
    "augmented_mass",
    "from_physical",
    "held_response",
    "modal_problems",
    "modal_state_space",
    "modes_of_physical",
    "zoh",
]
