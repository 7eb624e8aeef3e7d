"""What a control step measures (report C.1, appendix B): the wrench in the sensor frame from
the A/D counts, the measured, static and dynamic wrenches about the {P} origin in {I}, and
what the compensations add back to the dynamic wrench (beyond the report, :mod:`.emulation`)
under their estimate of the acceleration the sensor feels.

The frame rotations use the command pose in force during the step (the control software has
no forward kinematics; the core's module doc).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import frames
from ..arrays import freeze, read_only
from . import force as fm
from .emulation import plates_compensation, robot_compensation, robot_rigid_body
from .gravity import static_wrench_floats
from .modes import joint_angles

__all__ = ["sensor_wrench", "wrenches", "felt_at_rest", "felt_after", "predicted_pose", "pose_filter_at",
           "pose_filter_after", "AdaptedResponse", "REBUILD_FRACTION", "adapted_response"]


def sensor_wrench(params, adc_counts: np.ndarray) -> np.ndarray:
    """W_S = C_proc (adc - bias) from the A/D counts sampled at t_n (report C.1): fm.sensor_wrench's
    product without its checks of the counts, which ControllerInputs made a (6,) float array."""
    force = params.force
    return freeze(force.C_proc.dot(adc_counts - force.bias_counts))


def wrenches(params, state, inputs, W_S: np.ndarray) -> dict:
    """Measured, static and dynamic wrench from the inputs sampled at t_n (W_S their
    sensor-frame wrench), rotated with the command pose in force during the step (with
    ``pose_response``, the predicted actual pose at t_n), as state fields (with the gravity
    compensation's cache)."""
    pose = state.command_pose if params.pose_response is None else predicted_pose(params, state)
    # on plain floats, the pose's rotation computed once for both wrenches (every control
    # step; fm.wrench_P_to_I and static_wrench compute these values on the same floats)
    R = frames.rotation_xyz_rows(pose.tolist()[3:6])
    measured_t = frames.rotate_wrench_tuple(R, fm.wrench_S_to_P_tuple(params.force, W_S.tolist()))
    static_t, gravity_cache = static_wrench_floats(params.gravity, inputs.q, R, state.gravity_cache)
    m0, m1, m2, m3, m4, m5 = measured_t
    s0, s1, s2, s3, s4, s5 = static_t
    dynamic = np.array((m0 - s0, m1 - s1, m2 - s2, m3 - s3, m4 - s4, m5 - s5))     # measured - static
    if params.estimates_felt_acceleration:
        # ndarray.dot for @ in the filters: the same BLAS products at half the cost per call
        felt = _felt(params, state).C.dot(state.felt_filter)[0]     # the acceleration felt at t_n
    if params._plates is not None:
        dynamic = dynamic + plates_compensation(params._plates, pose, state.command_twist, felt)
    if params.compensate_robot:
        body = robot_rigid_body(params.gravity.robot, joint_angles(params, inputs.q),
                                params.gravity.mounting.flange_origin_P)
        dynamic = dynamic + robot_compensation(body, pose, felt)
    return {"wrench_measured": freeze(np.array(measured_t)), "wrench_gravity": freeze(np.array(static_t)),
            "wrench_dynamic": freeze(dynamic), "gravity_cache": gravity_cache}


def felt_at_rest(params) -> np.ndarray | None:
    """The felt-acceleration filter at rest: the platform is still when the run starts."""
    if not params.estimates_felt_acceleration:
        return None
    return read_only(np.zeros((params.platform_response.n_states, 6)))


def felt_after(params, state) -> np.ndarray:
    """The felt-acceleration filter at t_{n+1}: the command in force over [t_n, t_{n+1})
    drives the estimate."""
    f = _felt(params, state)
    return read_only(f.A.dot(state.felt_filter) + f.B * state.command_twist_dot)


def predicted_pose(params, state) -> np.ndarray:
    """The predicted actual pose at t_n (``pose_response``'s output: the command's deviation
    from home through the model of the legs and the sensor's filter)."""
    return np.asarray(params.geometry.home_pose, dtype=float) + _pose(params, state).C.dot(state.pose_filter)[0]


def pose_filter_at(params, pose) -> np.ndarray | None:
    """The prediction's filter at rest holding ``pose`` (the run starts at rest)."""
    if params.pose_response is None:
        return None
    f = params.pose_response
    u = np.asarray(pose, dtype=float) - np.asarray(params.geometry.home_pose, dtype=float)
    x = np.linalg.solve(np.eye(f.n_states) - f.A, f.B[:, 0])
    return read_only(np.outer(x, u))


def pose_filter_after(params, state) -> np.ndarray:
    """The prediction's filter at t_{n+1}: the command pose in force over [t_n, t_{n+1}) drives it."""
    f = _pose(params, state)
    u = np.asarray(state.command_pose, dtype=float) - np.asarray(params.geometry.home_pose, dtype=float)
    return read_only(f.A.dot(state.pose_filter) + f.B * u)


#: the identified mean gain's relative move from the one the estimate's and the prediction's
#: filters were built at beyond which they are rebuilt (docs/compensation.md section 6): a
#: matrix exponential each (0.3-0.5 ms for the two), about a hundred times in a 35 s run; half a
#: percent of the gain is under 0.4 % of the lead's lag, a tenth of the identification's own
#: bias (3-5 % of the gain)
REBUILD_FRACTION = 0.005


@dataclass(frozen=True, eq=False)
class AdaptedResponse:
    """The estimate's and the prediction's filters rebuilt at an identified gain (None: the one
    the controller does not use), and that gain, 1/s."""

    gain_per_s: float
    felt: object
    pose: object


def _felt(params, state):
    return params.platform_response if state.response is None else state.response.felt


def _pose(params, state):
    return params.pose_response if state.response is None else state.response.pose


def adapted_response(params, response: AdaptedResponse | None, gains) -> AdaptedResponse | None:
    """The filters for the next step with the lead's gains now ``gains`` (extend, retract; None:
    not adapted): ``response`` (None: the parameters' own, built at the lead's model's gains) until
    the mean gain moves by more than :data:`REBUILD_FRACTION`, then rebuilt there. The filters'
    states carry over as they stand: :class:`.emulation.LegResponse`'s coordinates keep their
    meaning across gains."""
    if params.leg_response is None or gains is None:
        return response
    gain = 0.5 * (gains[0] + gains[1])
    built = (0.5 * (params.lead.gain_extend_per_s + params.lead.gain_retract_per_s) if response is None
             else response.gain_per_s)
    if abs(gain - built) <= REBUILD_FRACTION * built:
        return response
    return AdaptedResponse(gain, *params.leg_response.filters(gain))
