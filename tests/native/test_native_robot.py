"""The native robot FMU (robot_c) against the Python one (components/robot/fmu.py), data chosen
at run time: the built-in robots, a robot file and a mounting file the test writes, every joint
motion, gravity on and off, a moving base; and malformed data files refused at initialization
with the file, the line and the field, in our master and in fmpy.

Metric: |a - b| <= 1e-12 max(|b|, S) per output and sample, S the largest magnitude of that
output's vector over the Python run (the full scale the run exercises: one scale for the six
components of a wrench, one for q[1..7], ...). Both implementations evaluate the same
formulas in the same order on IEEE doubles (the Python core is written out on plain floats;
-ffp-contract=off keeps the C products rounded), and they differ at most where numpy computes
a constant of the model (a dot product, cos of a DH angle) with another last bit than libm;
1e-12 leaves room for that and is far below any physical change: a 1e-10 relative change of
one link mass exceeds it (test_the_metric_sees_a_1e_10_change_of_a_link_mass).
"""
from __future__ import annotations

import math

import fmpy
import numpy as np
import pytest

from components.manipulator.model import ROBOTS_DIR
from components.stewart.mounting import DEFAULT_MOUNTING_FILE
from master.errors import SimulationError
from master.fmi import FmuFile, FmuInstance
from ves_cosim import builders as build
from ves_cosim.builders import native

from native_support import TICK, USER_ROBOT, drive_fmu, group_scales

TOL = 1e-12
N_STEPS = 1500          #: 0.52 s at 2900 Hz: quintics and ramps start and end inside it


@pytest.fixture(scope="module")
def twin():
    return native.build_native("robot_c", "2.0")


@pytest.fixture(scope="module")
def reference():
    return build.ensure_built("robot")


def base_motion(k: int, t: float) -> dict:
    """A moving platform: a pose of a few cm and degrees, velocities and accelerations of the
    size the VES reaches (independent of the pose: the robot's outputs are algebraic in them)."""
    rng = np.random.default_rng(k)
    pose = [0.02 * math.sin(3 * t), 0.03 * math.cos(2 * t), 1.0 + 0.05 * math.sin(t),
            0.1 * math.sin(5 * t), 0.05 * math.cos(4 * t), 0.2 * math.sin(t)]
    values = {f"base.pose[{i + 1}]": pose[i] for i in range(6)}
    values.update({f"base.velocity[{i + 1}]": v for i, v in enumerate(rng.normal(0.0, 0.3, 6))})
    values.update({f"base.acceleration[{i + 1}]": a for i, a in enumerate(rng.normal(0.0, 3.0, 6))})
    return values


def compare(a: dict, b: dict) -> tuple[str, float]:
    scales = group_scales(b)
    dev = {n: float(np.max(np.abs(a[n] - b[n]) / np.maximum(np.abs(b[n]), scales[n]))) for n in b}
    name = max(dev, key=dev.get)
    return name, dev[name]


def run_both(twin, reference, params, n_steps=N_STEPS):
    a = drive_fmu(twin, params, base_motion, n_steps)
    b = drive_fmu(reference, params, base_motion, n_steps)
    assert set(a) == set(b)
    return a, b


EVERY_MOTION = {
    "joint.motion": "quintic, sine, ramp, hold, sine, quintic",
    "joint.final[1]": 0.5, "joint.duration[1]": 0.3, "joint.start[1]": 0.05,
    "joint.initial[2]": -0.2, "joint.amplitude[2]": 0.3, "joint.frequency[2]": 2.0,
    "joint.initial[3]": 0.1, "joint.final[3]": 0.4, "joint.start[3]": 0.1, "joint.duration[3]": 0.2,
    "joint.initial[4]": 0.7,
    "joint.amplitude[5]": 0.2, "joint.frequency[5]": 3.0, "joint.start[5]": 0.02,
    "joint.initial[6]": 1.0, "joint.final[6]": -1.0, "joint.duration[6]": 0.4,
}

CASES = {
    "puma560, every motion": {"robot": "puma560", **EVERY_MOTION},
    "doss, gravity off, other plates": {"robot": "doss", "gravity": False, "joint.motion": "sine",
                                        **{f"joint.amplitude[{i}]": 0.1 * i for i in range(1, 8)},
                                        **{f"joint.frequency[{i}]": 0.5 + 0.3 * i for i in range(1, 8)},
                                        "top_plate.mass": 4.0, "adapter_plate.mass": 30.0},
    "none (plates only)": {"robot": "none"},
    "puma560 on massless plates": {"robot": "puma560", **EVERY_MOTION, "top_plate.mass": 0.0,
                                   "adapter_plate.mass": 0.0},
    "puma560 with a 2.5 kg payload": {"robot": "puma560", **EVERY_MOTION, "payload.mass": 2.5},
    "doss with a 20 kg payload 0.3 m out": {"robot": "doss", "joint.motion": "quintic", "joint.final[3]": 0.5,
                                            "joint.duration[3]": 0.4, "payload.mass": 20.0,
                                            "payload.distance": 0.3},
}


@pytest.mark.parametrize("case", CASES)
def test_built_in_robots_agree_with_the_python_fmu(twin, reference, case):
    a, b = run_both(twin, reference, CASES[case])
    name, value = compare(a, b)
    print(f"\n[{case}] worst scaled deviation {value:.2e} ({name})")
    assert value <= TOL, f"{name}: {value:.3e}"
    assert np.max(np.abs(b["wrench.sensor[3]"] - b["wrench.sensor[3]"][0])) > 1.0   # the base moves the load




def _user_files(tmp_path):
    robot = tmp_path / "user_arm.toml"
    robot.write_text(USER_ROBOT)
    text = DEFAULT_MOUNTING_FILE.read_text()
    assert "rotation_x_deg = 180.0" in text and "mass_kg = 16.9" in text, "mounting.toml changed: update the test"
    mounting = tmp_path / "mounting.toml"
    mounting.write_text(text.replace("rotation_x_deg = 180.0", "rotation_x_deg = 175.0")
                        .replace("mass_kg = 16.9", "mass_kg = 12.0"))
    return robot, mounting


def test_a_users_robot_file_and_mounting_file_agree_with_the_python_fmu(twin, reference, tmp_path):
    robot, mounting = _user_files(tmp_path)
    params = {"robot": str(robot), "mounting.file": str(mounting), "adapter_plate.mass": 12.0,
              "joint.motion": "quintic, sine, ramp", "joint.final[1]": 1.0, "joint.duration[1]": 0.4,
              "joint.amplitude[2]": 0.5, "joint.frequency[2]": 1.5, "joint.final[3]": -1.2,
              "joint.duration[3]": 0.3, "joint.start[3]": 0.1}
    a, b = run_both(twin, reference, params)
    name, value = compare(a, b)
    print(f"\n[user robot] worst scaled deviation {value:.2e} ({name})")
    assert value <= TOL, f"{name}: {value:.3e}"
    assert np.all(a["q[4]"] == 0.0) and np.all(a["tau[7]"] == 0.0)       # slots beyond the 3 joints
    assert b["mass"][0] == pytest.approx(5.0 + 3.0 + 6.5 + 2.5 + 1.2)


def test_the_metric_sees_a_1e_10_change_of_a_link_mass(twin, reference, tmp_path):
    """The comparison is not blind: a robot whose link 3 is 1e-10 heavier fails it."""
    robot, _ = _user_files(tmp_path)
    heavier = tmp_path / "heavier.toml"
    heavier.write_text(USER_ROBOT.replace("mass_kg = 6.5", f"mass_kg = {6.5 * (1 + 1e-10)!r}"))
    params = {"joint.motion": "sine", "joint.amplitude[2]": 0.5, "joint.frequency[2]": 1.5}
    a = drive_fmu(twin, {"robot": str(heavier), **params}, base_motion, 300)
    b = drive_fmu(reference, {"robot": str(robot), **params}, base_motion, 300)
    assert compare(a, b)[1] > TOL


def test_the_built_in_robots_ship_as_the_python_fmus_data_files(twin):
    import zipfile
    with zipfile.ZipFile(twin) as z:
        for name in ("puma560", "doss", "none"):
            assert z.read(f"resources/robots/{name}.toml") == (ROBOTS_DIR / f"{name}.toml").read_bytes()
        assert z.read("resources/mounting.toml") == DEFAULT_MOUNTING_FILE.read_bytes()


BAD_ROBOT = USER_ROBOT.replace("mass_kg = 3.0", "mass_kg = -3.0") \
    .replace("alpha_deg = 0.0\na_m = 0.35", "alpha_deg = 0.0\nalpha_rad = 0.0\na_m = 0.35") \
    .replace("com_m = [0.12, -0.01, 0.0]", "com_m = [0.12, -0.01]") \
    .replace('name = "forearm"', 'name = "forearm"\ncolour = "red"')


def _line(text: str, needle: str) -> int:
    return next(i + 1 for i, t in enumerate(text.splitlines()) if needle in t)


def _expected_problems(path) -> list[str]:
    return [f"{path}: line {_line(BAD_ROBOT, 'mass_kg = -3.0')}: links[1].mass_kg: must not be negative, got -3.0",
            f"{path}: line {_line(BAD_ROBOT, 'alpha_rad = 0.0')}: joints[3].alpha_rad: give alpha_rad or alpha_deg, "
            "not both",
            f"{path}: line {_line(BAD_ROBOT, 'com_m = [0.12, -0.01]')}: links[3].com_m: must be an array of numbers "
            "of shape (3,), got shape (2,)",
            f"{path}: line {_line(BAD_ROBOT, 'colour')}: links[3].colour: unknown field; expected one of "
            "accept_nonphysical_inertia, com_m, inertia_kgm2, mass_kg, name"]


def test_a_malformed_robot_file_is_refused_in_our_master_naming_the_file_the_lines_and_the_fields(twin, tmp_path):
    path = tmp_path / "bad_arm.toml"
    path.write_text(BAD_ROBOT)
    fmu = FmuFile(twin)
    inst = FmuInstance(fmu, "robot")
    try:
        inst.instantiate()
        inst.set([fmu.variables["robot"]], [str(path)])
        with pytest.raises(SimulationError) as err:
            inst.enter_initialization(0.0, 1.0)
            inst.exit_initialization()
    finally:
        inst.close()
    text = str(err.value)
    assert f"{path}: invalid robot file (4 problem(s))" in text, text
    for problem in _expected_problems(path):
        assert problem in text, f"{problem!r} not in {text}"
    # the Python FMU names the same fields (its messages carry no line numbers)
    from components.datafile import DataFileError
    from components.manipulator.model import load_robot
    with pytest.raises(DataFileError) as py:
        load_robot(path)
    for problem in py.value.problems:
        assert problem.split(":")[0] in text


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_a_malformed_robot_file_is_refused_in_fmpy_with_the_same_message(tmp_path, fmi):
    path = tmp_path / "bad_arm.toml"
    path.write_text(BAD_ROBOT)
    messages = []
    if fmi == "2.0":
        def logger(env, name, status, category, message):
            messages.append((status, message.decode()))
    else:
        def logger(env, status, category, message):
            messages.append((status, message.decode()))
    with pytest.raises(Exception):
        fmpy.simulate_fmu(str(native.build_native("robot_c", fmi)), stop_time=10 * TICK, step_size=TICK,
                          start_values={"robot": str(path)}, logger=logger)
    errors = [m for s, m in messages if s == 3]
    assert errors and f"{path}: invalid robot file (4 problem(s))" in errors[0]
    for problem in _expected_problems(path):
        assert problem in errors[0]


@pytest.mark.parametrize("params,match", [
    ({"robot": "puma"}, "file not found (built-in robots: doss, none, puma560)"),
    ({"robot": "puma560", "joint.motion": "hold, quintic"}, "joint.motion names 2 motions for a robot with 6 joints"),
    ({"robot": "puma560", "joint.initial[7]": 0.1}, "the robot has 6 joints but joint parameters are set for joint(s) [7]"),
    ({"robot": "puma560", "joint.motion": "wobble"}, "joint 1: unknown motion 'wobble'; choose from hold, quintic, ramp, sine"),
    ({"robot": "puma560", "joint.motion": "quintic", "joint.final[2]": 3.0},
     "puma560: trajectory leaves the joint limits:\n  joint 2 (shoulder): quintic spans [0, 3] rad"),
    ({"robot": "puma560", "joint.motion": "ramp", "joint.duration[1]": 0.0}, "ramp: duration_s must be > 0"),
    ({"robot": "puma560", "top_plate.mass": -1.0}, "top_plate_mass_kg must be finite and >= 0"),
    ({"robot": "puma560", "payload.mass": -1.0}, "payload.mass must be finite and >= 0 kg"),
    ({"mounting.file": "/nowhere/mounting.toml"}, "/nowhere/mounting.toml: invalid mounting file (1 problem(s)):\n"
                                                  "  /nowhere/mounting.toml: file not found"),
])
def test_bad_parameters_are_refused_with_the_python_fmus_reason(twin, params, match):
    fmu = FmuFile(twin)
    inst = FmuInstance(fmu, "robot")
    try:
        inst.instantiate()
        inst.set([fmu.variables[n] for n in params], list(params.values()))
        with pytest.raises(SimulationError) as err:
            inst.enter_initialization(0.0, 1.0)
            inst.exit_initialization()
    finally:
        inst.close()
    assert match in str(err.value), str(err.value)


def test_runs_alone_in_fmpy_simulate_fmu_with_its_defaults(twin, reference):
    """In a tool that knows nothing of the project: defaults (the PUMA 560 held at q = 0 on the
    platform at home) and data given through its parameters (a robot file path)."""
    a = fmpy.simulate_fmu(str(twin), stop_time=20 * TICK, step_size=TICK)
    b = fmpy.simulate_fmu(str(reference), stop_time=20 * TICK, step_size=TICK)
    for name in b.dtype.names:
        assert np.array_equal(a[name], b[name]), name
    assert a["wrench.sensor[3]"][0] > 200.0                 # PUMA, plates: about 60 kg resting on the sensor
    doss = fmpy.simulate_fmu(str(twin), stop_time=5 * TICK, step_size=TICK,
                             start_values={"robot": str(ROBOTS_DIR / "doss.toml")})
    assert doss["mass"][0] == pytest.approx(89.0, abs=1.0)   # table 2.2's links
