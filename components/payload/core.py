"""Rigid payload on a base that accelerates: the wrench it exerts on the base.

Report appendix E, eq E.3: an added mass ``m1`` rigidly attached to the base pushes on it
with ``-m1 xdd``. For a rigid body of mass m, centre of mass c (from the base reference
point, base axes) and inertia I_c about its centre, moving with the base (linear
acceleration a of the reference point, angular acceleration alpha; velocities small, as
appendix E linearises), the wrench on the base about the reference point is

    W = -M_s (a, alpha),   M_s = [[m 1, -m [c]x], [m [c]x, I_c - m [c]x [c]x]]

(the spatial inertia about the reference point). Gravity is not included: appendix E's
loop is the dynamic part only.

Calling convention (docs/CONVENTIONS.md): the payload has no dynamics of its own, so
:class:`PayloadState` is empty; a step from t to t + h samples the base acceleration at
t (:class:`PayloadInputs`) and outputs the reaction for it (:class:`PayloadOutputs`),
held over the step (the sensor's sample and hold of appendix E). Before the first step
nothing has been sampled: the initial output is zero.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..arrays import read_only
from ..frames import skew

__all__ = ["PayloadParams", "PayloadInputs", "PayloadState", "PayloadOutputs", "inertia_matrix",
           "payload_wrench", "initial_state", "step"]


def inertia_matrix(ixx, iyy, izz, ixy=0.0, ixz=0.0, iyz=0.0) -> np.ndarray:
    """(3, 3) inertia from (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) (DESIGN 5 order), kg m^2."""
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float)


@dataclass(frozen=True)
class PayloadParams:
    """The rigid payload (SI units).

    Attributes
    ----------
    mass_kg : float
        m, kg, >= 0.
    com_m : ndarray, (3,)
        Centre of mass from the base reference point, base axes, m.
    inertia_kg_m2 : ndarray, (3, 3)
        Inertia about the centre of mass, base axes, kg m^2 (symmetric PSD).
    """

    mass_kg: float                                   # report E.2: the added mass m1
    com_m: np.ndarray = field(default_factory=lambda: np.zeros(3))      # assumption: at the reference point
    inertia_kg_m2: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))  # about the com

    def __post_init__(self):
        com = np.asarray(self.com_m, dtype=float).reshape(3)
        inertia = np.asarray(self.inertia_kg_m2, dtype=float).reshape(3, 3)
        if not (np.isfinite(self.mass_kg) and self.mass_kg >= 0):
            raise ValueError(f"payload mass must be finite and >= 0, got {self.mass_kg}")
        if not np.allclose(inertia, inertia.T) or np.min(np.linalg.eigvalsh(inertia)) < -1e-12:
            raise ValueError("payload inertia must be symmetric positive semi-definite")
        object.__setattr__(self, "com_m", com)
        object.__setattr__(self, "inertia_kg_m2", inertia)

    @property
    def spatial_inertia(self) -> np.ndarray:
        """(6, 6) M_s about the reference point (module docstring)."""
        m, cx = self.mass_kg, skew(self.com_m)
        return np.block([[m * np.eye(3), -m * cx], [m * cx, self.inertia_kg_m2 - m * cx @ cx]])


def payload_wrench(params: PayloadParams, acceleration) -> np.ndarray:
    """Wrench the payload exerts on the base (report eq E.3).

    Parameters
    ----------
    params : PayloadParams
    acceleration : array_like, (6,)
        Base acceleration (a, alpha) at the reference point, m/s^2 and rad/s^2.

    Returns
    -------
    ndarray, (6,)
        -M_s (a, alpha): forces, N, then moments about the reference point, N m.
    """
    return -params.spatial_inertia @ np.asarray(acceleration, dtype=float)


class PayloadInputs(NamedTuple):
    """Input of the payload.

    Attributes
    ----------
    acceleration : array_like, (6,)
        Base acceleration (a, alpha) at the reference point, m/s^2 and rad/s^2, sampled
        when a step begins.
    """

    acceleration: np.ndarray


@dataclass(frozen=True)
class PayloadState:
    """The payload has no state (module docstring)."""


class PayloadOutputs(NamedTuple):
    """Output of the payload.

    Attributes
    ----------
    wrench : ndarray, (6,)
        Wrench on the base, N then N m about the reference point.
    """

    wrench: np.ndarray


_ZERO6 = read_only(np.zeros(6))


def initial_state(params: PayloadParams, inputs: PayloadInputs) -> tuple[PayloadState, PayloadOutputs]:
    """Before the first step: nothing sampled, zero wrench.

    A zero initial output also keeps FMI initialization free of the algebraic loop base
    acceleration -> reaction -> base acceleration, which a fixed-point iteration cannot
    settle for mass ratios above one.
    """
    return PayloadState(), PayloadOutputs(_ZERO6)


def step(params: PayloadParams, state: PayloadState, inputs: PayloadInputs,
         h: float) -> tuple[PayloadState, PayloadOutputs]:
    """The reaction to the base acceleration sampled at the step's start, held to t + h."""
    return state, PayloadOutputs(payload_wrench(params, inputs.acceleration))
