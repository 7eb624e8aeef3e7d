"""Force measurement of the VES control software (report appendix C, C.1; 2.2, 2.3).

The software reads the six A/D channels (counts, ADU), subtracts the calibration bias
(report 2.3, counts; :mod:`.calibration`) and multiplies by C_proc = S_proc^-1
(report C.1):

    W_S = C_proc (V_R - bias)                                        (report C.1)

W_S is the wrench on the sensor in the sensor frame {S}: forces (N), then moments
(N m) about the {S} origin, components in {S}. It is then moved to the platform frame
and rotated to the inertial frame (report C, Force Measurement):

    F_P = R_PS F_S,    M_P = R_PS M_S + o_S x F_P      (o_S: {S} origin in {P})
    F_I = R F_P,       M_I = R M_P                     (R = R_IP of the platform pose)

i.e. a change of axes R_PS, a change of moment point from the {S} origin to the {P}
origin, and a change of axes R (:func:`~..frames.rotate_wrench`,
:func:`~..frames.shift_wrench`).

Frame convention of ``wrench.measured`` and ``wrench.dynamic`` (and of
:mod:`.gravity`): **forces and moments about the {P} origin, components in {I}**.
The wrench is the one the robot and the plates exert on the sensor's top plate
(DESIGN 5, ``wrench.sensor``), so a mass m resting on the sensor reads
F_I = (0, 0, -m g): the weight, as report B.4 writes it (F = m g with g the gravity
vector).

Where the numbers come from: R_PS and o_S from the mounting file
(``components/stewart/mounting.toml``, loaded by
:func:`~..stewart.mounting.load_mounting`); S_proc (or C_proc) is a 6 x 6 array in
counts per N / N m (counts per SI unit; C_proc is its inverse). The FMU adapter
loads S_proc from the same ``components/sensor/sensor.toml`` the sensor FMU uses
(DESIGN 9: one source), so the controller inverts exactly the matrix the sensor
applies; this core takes the array and does not read that file.

The rotation R needs the platform orientation. The controller has no forward
kinematics (report fig 2.12: it never computes the actual pose), so the core passes
the command pose in force during the sampled period (the previous step's command),
see :mod:`.core`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import frames
from ..arrays import read_only

__all__ = ["ForceParams", "force_params", "sensor_wrench", "wrench_S_to_P", "wrench_S_to_P_tuple", "wrench_P_to_I",
           "measure"]

#: Largest accepted condition number of S_proc / C_proc: beyond it the inverse keeps
#: fewer than 4 significant digits at double precision (a malformed matrix, not a sensor).
_MAX_COND = 1e12


@dataclass(frozen=True)
class ForceParams:
    """Parameters of the force measurement (SI units; build with :func:`force_params`).

    Attributes
    ----------
    C_proc : ndarray, (6, 6)
        N and N m per count (report C.1: the inverse of S_proc, report eq (2.6)).
    bias_counts : ndarray, (6,)
        Calibration bias per channel, counts (report 2.3; :mod:`.calibration`).
    R_PS : ndarray, (3, 3)
        Rotation {S} -> {P} (report C: 180 deg about x_P; mounting file).
    sensor_origin_P : ndarray, (3,)
        Origin of {S} in {P}, m (mounting file).
    """

    # report C.1: C_proc = S_proc^-1; S_proc from components/sensor/sensor.toml (FMU adapter)
    C_proc: np.ndarray
    # report 2.3: the calibration routine's mean per channel (calibration file)
    bias_counts: np.ndarray
    # report C Force Measurement: {S} is {P} rotated 180 deg about x_P (mounting.toml)
    R_PS: np.ndarray
    # report C Force Measurement: "a translation in all coordinates" (mounting.toml)
    sensor_origin_P: np.ndarray
    #: R_PS as 3 rows of 3 floats and sensor_origin_P as 3 floats (the tuple forms take
    #: floats, every control step; derived, not given)
    _R_PS_rows: list = field(default=None, init=False, repr=False, compare=False)
    _sensor_origin_floats: list = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        for name, shape in (("C_proc", (6, 6)), ("bias_counts", (6,)), ("R_PS", (3, 3)),
                            ("sensor_origin_P", (3,))):
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != shape or not np.all(np.isfinite(a)):
                raise ValueError(f"ForceParams.{name} must be {shape} finite numbers, got shape {a.shape}")
            object.__setattr__(self, name, read_only(a))
        R = self.R_PS
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-12) or np.linalg.det(R) < 0:
            raise ValueError("ForceParams.R_PS must be a rotation matrix")
        object.__setattr__(self, "_R_PS_rows", R.tolist())
        object.__setattr__(self, "_sensor_origin_floats", self.sensor_origin_P.tolist())


def _check_invertible(name: str, A: np.ndarray) -> None:
    cond = np.linalg.cond(A)
    if not (np.isfinite(cond) and cond < _MAX_COND):
        raise ValueError(f"{name} is singular or near-singular (condition number {cond:.3g}); "
                         "it cannot be inverted into the wrench")


def force_params(*, mounting, bias_counts, C_proc=None, S_proc=None) -> ForceParams:
    """Force-measurement parameters from the sensor matrix, the bias and the mounting.

    Parameters
    ----------
    mounting : Mounting
        From :func:`~..stewart.mounting.load_mounting` (R_PS, sensor origin).
    bias_counts : array_like, (6,)
        Calibration bias, counts (:func:`.calibration.load_calibration`).
    C_proc : array_like (6, 6), optional
        N and N m per count (report C.1).
    S_proc : array_like (6, 6), optional
        Counts per N and N m (report eq (2.6)); inverted here. Give exactly one of
        C_proc and S_proc.

    Returns
    -------
    ForceParams
    """
    if (C_proc is None) == (S_proc is None):
        raise ValueError("give exactly one of C_proc and S_proc")
    if S_proc is not None:
        S = np.array(S_proc, dtype=float)
        if S.shape != (6, 6) or not np.all(np.isfinite(S)):
            raise ValueError(f"S_proc must be 6 x 6 finite numbers, got shape {S.shape}")
        _check_invertible("S_proc", S)
        C = np.linalg.inv(S)
    else:
        C = np.array(C_proc, dtype=float)
        if C.shape != (6, 6) or not np.all(np.isfinite(C)):
            raise ValueError(f"C_proc must be 6 x 6 finite numbers, got shape {C.shape}")
        _check_invertible("C_proc", C)
    return ForceParams(C_proc=C, bias_counts=bias_counts, R_PS=mounting.R_PS,
                       sensor_origin_P=mounting.sensor_origin_P)


def sensor_wrench(params: ForceParams, counts) -> np.ndarray:
    """Wrench in {S} from the A/D counts (report C.1).

    Parameters
    ----------
    params : ForceParams
    counts : array_like, (6,)
        A/D channels 1-6, counts.

    Returns
    -------
    W_S : ndarray, (6,)
        N, N m about the {S} origin, in {S}.
    """
    c = np.asarray(counts, dtype=float).reshape(-1)
    if c.shape != (6,):
        raise ValueError(f"adc counts must have 6 entries, got shape {c.shape}")
    # ndarray.dot: @'s BLAS product at half its cost per call (every control step)
    return params.C_proc.dot(c - params.bias_counts)


def wrench_S_to_P(params: ForceParams, W_S) -> np.ndarray:
    """Wrench about the {S} origin in {S} -> about the {P} origin in {P}.

    Parameters
    ----------
    params : ForceParams
    W_S : array_like, (6,)

    Returns
    -------
    W_P : ndarray, (6,)
    """
    return np.array(wrench_S_to_P_tuple(params, np.asarray(W_S, dtype=float).tolist()))


def wrench_S_to_P_tuple(params: ForceParams, W_S) -> tuple:
    """:func:`wrench_S_to_P` on plain floats: W_S a sequence of 6 floats, a tuple returned."""
    # on plain floats (frames' tuple forms): the controller does this every step, and
    # numpy's cost per call on 3-vectors is many times the arithmetic
    W = frames.rotate_wrench_tuple(params._R_PS_rows, W_S)
    return frames.shift_wrench_tuple(W, params._sensor_origin_floats)


def wrench_P_to_I(W_P, pose) -> np.ndarray:
    """Rotate a wrench from {P} components to {I} components (same reference point).

    Parameters
    ----------
    W_P : array_like, (6,)
    pose : array_like, (6,)
        Platform pose; only the angles (alpha, beta, gamma) enter.

    Returns
    -------
    W_I : ndarray, (6,)
    """
    R = frames.rotation_xyz_rows(np.asarray(pose, dtype=float)[3:6])
    # on plain floats, as in wrench_S_to_P
    return np.array(frames.rotate_wrench_tuple(R, np.asarray(W_P, dtype=float).tolist()))


def measure(params: ForceParams, counts, pose) -> np.ndarray:
    """Measured wrench: counts -> about the {P} origin, in {I} (report C, C.1).

    Parameters
    ----------
    params : ForceParams
    counts : array_like, (6,)
        A/D channels, counts.
    pose : array_like, (6,)
        Platform pose used for the rotation to {I}, m and rad.

    Returns
    -------
    W : ndarray, (6,)
        N then N m.
    """
    return wrench_P_to_I(wrench_S_to_P(params, sensor_wrench(params, counts)), pose)
