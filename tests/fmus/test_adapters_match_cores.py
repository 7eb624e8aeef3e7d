"""The FMU adapters only map variables: through FMI, each FMU reproduces its core bit for bit."""
from __future__ import annotations

import fmpy
import numpy as np

from components.actuators import servo
from components.controller import core, legs
from components.controller.trajectory import TrajectoryParams
from components.stewart.geometry import load_geometry
from components.stewart.kinematics import (forward_kinematics, forward_velocity, inverse_kinematics,
                                           pose_solution, twist_dot_from_leg_accels)
from ves_cosim import builders as build
from master.fmi import FmuFile, FmuInstance

GEOM = load_geometry()


def _simulate(component: str, stop: float, step: float, start_values: dict) -> np.ndarray:
    return fmpy.simulate_fmu(str(build.ensure_built(component)), stop_time=stop, step_size=step,
                             start_values=start_values)


def _drive_actuators(start, target, n):
    """Initialize at rest at ``start``, then command ``target`` for n ticks (our FMI layer)."""
    fmu = FmuFile(build.ensure_built("actuators"))
    inst = FmuInstance(fmu, "actuators")
    commands = [fmu.variables[f"leg.command[{i + 1}]"] for i in range(6)]
    outputs = [v for v in fmu.variables.values() if v.causality == "output"]
    rows = []
    try:
        inst.instantiate()
        inst.set(commands, list(start))
        inst.enter_initialization(0.0, n / 2900)
        inst.exit_initialization()
        rows.append(inst.get(outputs))
        inst.set(commands, list(target))
        for k in range(n):
            inst.do_step(k / 2900, 1 / 2900)
            rows.append(inst.get(outputs))
    finally:
        inst.close()
    names = [v.name for v in outputs]
    return {name: np.array([row[j] for row in rows]) for j, name in enumerate(names)}


def test_actuators_fmu_equals_servo_core_and_forward_kinematics():
    home = inverse_kinematics(GEOM, GEOM.home_pose)
    p = servo.ServoParams.from_geometry(GEOM)
    start = np.rint((home - GEOM.leg_offset_m) * p.counts_per_m)
    target = start + np.array([300.0, -200.0, 150.0, 0.0, -50.0, 400.0])
    n = 290
    r = _drive_actuators(start, target, n)
    # the same run on the cores: at rest at the initial command, then the step command
    state = servo.rest_state(p, start)
    pose = forward_kinematics(GEOM, state.length, guess=GEOM.home_pose)  # as at initialization
    for i in range(6):
        assert r[f"platform.pose[{i + 1}]"][0] == pose[i]
    for k in range(1, n + 1):
        state, out = servo.servo_step(p, state, target)
        pose = forward_kinematics(GEOM, out.length, guess=pose)
        twist = forward_velocity(GEOM, pose, out.velocity_fk)
        # the core passes the leg rates the twist was solved from (J^-1 twist to round-off)
        twist_dot = twist_dot_from_leg_accels(pose_solution(GEOM, pose), twist, out.acceleration_fk,
                                              out.velocity_fk)
        for i in range(6):
            assert r[f"leg.length[{i + 1}]"][k] == out.length[i]
            assert r[f"leg.counts[{i + 1}]"][k] == out.counts[i]
            assert r[f"leg.current[{i + 1}]"][k] == out.current_mA[i]
            assert r[f"platform.pose[{i + 1}]"][k] == pose[i]
            assert r[f"platform.velocity[{i + 1}]"][k] == twist[i]
            assert r[f"platform.acceleration[{i + 1}]"][k] == twist_dot[i]
    moved = out.counts - start
    wanted = target - start
    # after 0.1 s (about one loop time constant plus the reference filter) each leg has
    # covered a good part of its step, in the right direction
    assert np.all(np.abs(moved - wanted) <= 0.75 * np.abs(wanted) + 1)
    assert np.all(moved * wanted >= 0)


def test_controller_fmu_equals_controller_core():
    traj = dict(sine_amplitude=[0, 0, 0.2, 0.1, 0, 0], sine_frequency_hz=[0, 0, 0.5, 0.7, 0, 0],
                ramp_displacement=[0.05, 0, 0, 0, 0, 0.1], ramp_start_s=0.2, ramp_duration_s=0.5)
    values = {"trajectory.ramp.start": 0.2, "trajectory.ramp.duration": 0.5}
    for key, name in (("sine_amplitude", "sine.amplitude"), ("sine_frequency_hz", "sine.frequency"),
                      ("ramp_displacement", "ramp.displacement")):
        for i, v in enumerate(traj[key]):
            values[f"trajectory.{name}[{i + 1}]"] = float(v)
    home = legs.leg_commands(GEOM, inverse_kinematics(GEOM, GEOM.home_pose))
    for i in range(6):
        values[f"leg.counts[{i + 1}]"] = float(home[i])
    r = _simulate("controller", 1.0, 0.01, values)
    params = core.ControllerParams(trajectory=TrajectoryParams(**traj))
    inputs = core.ControllerInputs(leg_counts=home, adc_counts=np.zeros(6))
    state, out = core.initial_state(params, inputs)
    for k in range(len(r)):
        if k:
            state, out = core.step(params, state, inputs, 0.01)
        for i in range(6):
            assert r[f"leg.command[{i + 1}]"][k] == out.leg_command[i]
            assert r[f"command.pose[{i + 1}]"][k] == out.command_pose[i]
            assert r[f"command.velocity[{i + 1}]"][k] == out.command_twist[i]
            assert r[f"command.acceleration[{i + 1}]"][k] == out.command_twist_dot[i]
        assert r["safety.ok"][k] == out.safety_ok and r["safety.code"][k] == out.safety_code
    # the legs stay at home while the command moves: the position error check trips
    assert not r["safety.ok"][-1] and r["safety.code"][-1] == 2
