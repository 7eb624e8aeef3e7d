"""The same systems in libcosim (libcosimpy), from what we export, against this master.

1. At steps that whole nanoseconds represent (probes at 1/2000 s and 1/100 s, connected
   both ways) libcosim and this master agree bit for bit, step by step, through libcosim's
   own OspSystemStructure.xml and through our SSP archive (so libcosim reads our step
   annotations). Both hand an FMU h = double(t_next) - double(t), so its t + h lands on
   the grid.
2. libcosim keeps time in whole nanoseconds: 1/2900 s becomes 344 827 ns (truncated) and
   1/100 s over that base step becomes 29 steps = 9 999 983 ns.
3. The report's z-sine (scenarios/trajectory_z_sine.toml) at 1/2900 s, compared with ours
   by step index, within bounds derived from that rounding (see the test's docstring),
   through libcosim's OspSystemStructure.xml and through our SSP archive.
4. The SSP archive of every committed scenario loads in libcosim's own SSP loader
   (``CosimExecution.from_ssp_file``) and steps; the parameter values libcosim's instances
   then hold are the scenario's, shared parameters included.
"""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from lxml import etree

import master
from conftest import ROOT
from interop_support import DATA
from master.osp import write_osp

pytest.importorskip("libcosimpy")
from master.libcosim import libcosim_decimation, libcosim_ns, run_libcosim, run_libcosim_each  # noqa: E402

PROBES = """
[simulation]
stop = "0.06"
base_step = "{base}"

[instances.fast]
component = "probe"
step = "{fast}"
[instances.fast.parameters]
slope = 1.0
gain = 0.5
offset = 0.1

[instances.slow]
component = "probe"
step = "1/100"
[instances.slow.parameters]
slope = 100.0
gain = 0.0
offset = -3.0

[[connections]]
from = "fast.y"
to = "slow.u"

[[connections]]
from = "slow.y"
to = "fast.u"
"""


def test_osp_config_is_valid_against_libcosims_schema(write_scenario, tmp_path):
    sc = master.load(write_scenario(PROBES.format(base="1/2000", fast="1/2000")))
    path = write_osp(sc, tmp_path / "osp")
    schema = etree.XMLSchema(etree.parse(str(DATA / "OspSystemStructure.xsd")))
    doc = etree.parse(str(path))
    assert schema.validate(doc), schema.error_log
    assert (tmp_path / "osp" / "probe.fmu").is_file()
    ns = {"o": "http://opensimulationplatform.com/MSMI/OSPSystemStructure"}
    assert doc.findtext("o:BaseStepSize", namespaces=ns) == "0.0005"
    assert [s.get("stepSize") for s in doc.iterfind("o:Simulators/o:Simulator", ns)] == ["0.0005", "0.01"]
    assert len(doc.findall("o:Connections/o:VariableConnection", ns)) == 2


@pytest.mark.slow
@pytest.mark.parametrize("config", ["osp", "ssp"])
def test_probes_agree_bit_for_bit_at_nanosecond_steps(write_scenario, config):
    path = write_scenario(PROBES.format(base="1/2000", fast="1/2000"))
    ours = master.simulate(path)
    lib = run_libcosim(path, config=config)
    assert lib.base_step_ns == 500_000 and lib.decimation == {"fast": 1, "slow": 20}
    d = lib.data
    k = np.arange(len(ours))
    assert len(d) == len(ours) == 121
    assert np.array_equal(d["step"], k)
    assert np.array_equal(lib.time_ns, k * 500_000)
    assert np.array_equal(d["time"], ours["time"])          # both the correctly rounded k/2000
    for name in ours.dtype.names:
        if name == "time":
            continue
        rows = lib.valid[name]          # Booleans: libcosim shows no value before its first step
        assert np.array_equal(d[name][rows], ours[name][rows]), name
        assert rows[1:].all() and (rows[0] or d.dtype[name].kind == "b"), name
    # the exchange is visible: slow's step j saw fast.y at tick 20 (j - 1), fast saw slow.y
    assert d["slow.u_seen"][40] == ours["fast.y"][20] and d["fast.u_seen"][41] == ours["slow.y"][40]
    # t_end = t + h inside the probe: on the grid in both
    for inst, dec in (("fast", 1), ("slow", 20)):
        grid = np.array([float(Fraction(j, 2000)) for j in (k // dec) * dec])
        assert np.array_equal(d[f"{inst}.t_end"], grid), inst


@pytest.mark.slow
def test_libcosim_time_is_whole_nanoseconds(write_scenario):
    path = write_scenario(PROBES.format(base="1/2900", fast="1/2900"))
    lib = run_libcosim(path)
    base = libcosim_ns(Fraction(1, 2900))
    assert base == 344_827 == lib.base_step_ns                     # truncated, not rounded
    assert libcosim_decimation(Fraction(1, 100), Fraction(1, 2900)) == 29
    d = lib.data
    k = d["step"]
    assert np.array_equal(lib.time_ns, k * 344_827)                # its clock: 0.999 999 83 s after 2900 steps
    assert np.array_equal(d["slow.steps"], k // 29)                # 1/100 s: every 29 base steps
    # the FMUs are handed those nanoseconds as doubles: t + h = 344 827 n ns
    assert np.array_equal(d["fast.t_end"], k * 344_827 / 1e9)
    assert np.array_equal(d["slow.t_end"], (k // 29) * 29 * 344_827 / 1e9)


# -- the z-sine at 1/2900 s ----------------------------------------------------------------

STOP = "1.2"          # s: enough for the first rounding flips (0.79 s, 1.01 s), a few s of wall time


@pytest.fixture(scope="module", params=["osp", "ssp"])
def z_sine_runs(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("zsine")
    text = (ROOT / "scenarios" / "trajectory_z_sine.toml").read_text(encoding="utf-8")
    text = text.replace("\nstop = 3\n", f"\nstop = {STOP}\n")
    assert f"stop = {STOP}" in text
    ours_path = tmp / "z_sine.toml"
    ours_path.write_text(text, encoding="utf-8")
    # the very same scenario and FMUs: the actuators accept libcosim's 344 827 ns as one
    # servo tick, and the controller's unused ramp needs no whole number of periods
    return master.load(ours_path), master.simulate(ours_path), run_libcosim(ours_path, config=request.param)


def _leg_loop_pulse_peak(kp: float, valve_gain_m_s_per_mA: float, tau: float, cutoff: float,
                         counts_per_m: float, width: float) -> float:
    """Largest leg-length response (counts) of the linearized leg loop to a reference pulse
    of one count lasting ``width`` seconds: filter 1 (2nd-order Butterworth) on the
    reference, then the velocity loop K_L / (tau s^2 + s + K_L)."""
    from scipy import signal
    from components.actuators.servo import ServoParams
    d = ServoParams.__dataclass_fields__
    ma_per_count = kp * d["da_volts_per_digit"].default * d["servo_amp_mA_per_V"].default / d["da_prescale"].default
    k_loop = ma_per_count * valve_gain_m_s_per_mA * counts_per_m            # 1/s (README: 17.4 extending)
    b, a = signal.butter(2, cutoff, analog=True)
    t = np.linspace(0.0, 1.0, 100_001)
    _, g = signal.impulse((np.polymul(b, [k_loop]), np.polymul(a, [tau, 1.0, k_loop])), T=t)
    dt = t[1] - t[0]
    c = np.concatenate([[0.0], np.cumsum(g) * dt])
    n = int(round(width / dt))
    return float(np.max(c[n:] - c[:-n]))


@pytest.mark.slow
def test_z_sine_in_libcosim_agrees_within_the_nanosecond_rounding(z_sine_runs):
    """What the 344 827 ns base step changes, and the bounds that follow:

    - the actuators are handed h = 344 827 ns (+- an ulp) and run round(h / T) = 1 servo tick
      of T = 1/2900 s, as with h = 1/2900 s: given the same leg commands they compute
      exactly the same, so they agree bit for bit until the leg commands differ;
    - the controller is handed 29 x 344 827 ns = 0.01 s - delta, delta = 17 ns, takes it as
      its period, and evaluates its trajectory at n (0.01 s - delta) instead of n 0.01 s:
      the commanded pose differs by exactly A (sin(w n h') - sin(w n h)), at most
      A w n delta (3.2 um in z after 3 s), and not at all in the five other coordinates;
    - the leg commands are that pose through inverse kinematics, rounded to counts: a
      shift of at most counts_per_m A w n delta (0.046 count after 3 s; each leg's z
      direction cosine is below 1) flips the rounding by one count where the unrounded
      command is that close to a half count, for one control period;
    - each flip is a one-count, one-period pulse on a leg reference; through filter 1 and
      the leg loop (linearized, the larger extending gain) it moves the leg by at most P
      (0.085 count, computed below from the FMU's parameters); the quantizers (transducer
      rounding, D/A truncation) turn a leg offset into differing samples that are again of
      that size, so a leg's length differs by at most 2 P per flip it has seen;
    - the platform pose is the forward kinematics of the legs: to first order
      |d pose_i| <= sum_j |J^-1_ij| max |d L_j|, J the leg Jacobian at our pose;
    - the servo current is Kp (D/A, amplifier) times the PD error, filtered reference
      minus measured counts: per flip the filtered reference moves by at most one period
      times the peak of filter 1's impulse response, the measured counts by at most one
      count; plus one D/A digit.
    """
    sc, ours, lib = z_sine_runs
    d = lib.data
    n_rows = len(ours)
    assert len(d) == n_rows == round(float(Fraction(STOP)) * 100) + 1
    assert np.array_equal(d["step"], np.arange(n_rows) * 29)
    assert lib.base_step_ns == 344_827 and lib.decimation == {"controller": 29, "actuators": 1}
    h, h_lib = 0.01, 29 * 344_827e-9
    delta = 1e-2 - h_lib
    assert math.isclose(delta, 17e-9, rel_tol=1e-6)
    m = np.arange(n_rows)                  # controller steps taken by row m
    amp, freq = 0.2, 0.5
    w = 2 * math.pi * freq

    # the commanded pose: exactly the shifted sine
    dz = d["controller.command.pose[3]"] - ours["controller.command.pose[3]"]
    predicted = amp * (np.sin(w * m * h_lib) - np.sin(w * m * h))
    assert np.max(np.abs(dz - predicted)) <= 1e-15
    assert np.all(np.abs(dz) <= amp * w * m * delta + 1e-15)
    for i in (1, 2, 4, 5, 6):
        assert np.array_equal(d[f"controller.command.pose[{i}]"], ours[f"controller.command.pose[{i}]"])
    assert np.array_equal(d["controller.safety.code"], ours["controller.safety.code"])
    ok = lib.valid["controller.safety.ok"]
    assert np.array_equal(d["controller.safety.ok"][ok], ours["controller.safety.ok"][ok])

    # the leg commands: the rounding of the shifted pose
    from components.controller.legs import leg_commands
    from components.stewart.fmu_support import DEFAULT_GEOMETRY as geom
    from components.stewart.kinematics import inverse_kinematics
    counts_per_m = geom.counts_per_inch / 0.0254
    pose_cols = [f"controller.command.pose[{i}]" for i in range(1, 7)]
    leg_cols = [f"controller.leg.command[{i}]" for i in range(1, 7)]
    raw = {}
    for name, run in (("ours", ours), ("lib", d)):
        poses = np.column_stack([run[c] for c in pose_cols])
        raw[name] = np.array([leg_commands(geom, inverse_kinematics(geom, p), False) for p in poses])
        assert np.array_equal(np.rint(raw[name]), np.column_stack([run[c] for c in leg_cols])), name
    assert np.all(np.abs(raw["lib"] - raw["ours"]) <= counts_per_m * np.abs(dz)[:, None] + 1e-9)
    flips = np.column_stack([d[c] - ours[c] for c in leg_cols])
    assert set(np.unique(flips)) <= {-1.0, 0.0, 1.0}
    flip_rows = np.nonzero(np.any(flips != 0, axis=1))[0]

    # the actuators: bit for bit until the first flip reaches them (the row after it)
    act_cols = [n for n in ours.dtype.names if n.startswith("actuators.")]
    first = flip_rows[0] + 1 if len(flip_rows) else n_rows
    for name in act_cols:
        assert np.array_equal(d[name][:first], ours[name][:first]), name
    if len(flip_rows) == 0:
        return
    assert any(not np.array_equal(d[n][first], ours[n][first]) for n in act_cols)

    # the legs: at most 2 P per flip a leg has seen (a flip at row r acts from row r + 1)
    a_vars = sc.instances["actuators"].variables
    start = lambda name: float(a_vars[name].start)  # noqa: E731
    kp = float(sc.instances["actuators"].parameters.get("kp", start("kp")))
    gain = max(start("valve.gain_extend"), start("valve.gain_retract"))
    peak = _leg_loop_pulse_peak(kp, gain, start("valve.tau"), start("filter1.cutoff"), counts_per_m, h)
    assert 0.05 < peak < 0.1
    seen = np.vstack([np.zeros((1, 6)), np.cumsum(flips != 0, axis=0)[:-1]])   # flips before each row
    d_legs = np.column_stack([np.abs(d[f"actuators.leg.length[{i}]"] - ours[f"actuators.leg.length[{i}]"])
                              for i in range(1, 7)]) * counts_per_m
    assert np.all(d_legs <= 2 * peak * seen + 1e-9)

    # the platform pose: the legs' bound through the inverse leg Jacobian
    leg_bound = 2 * peak * seen.max(axis=1) / counts_per_m                       # m, any leg
    for row in range(first, n_rows):
        pose = np.array([ours[f"actuators.platform.pose[{i}]"][row] for i in range(1, 7)])
        jac = np.column_stack([(inverse_kinematics(geom, pose + e) - inverse_kinematics(geom, pose - e)) / 2e-7
                               for e in np.eye(6) * 1e-7])
        bound = np.abs(np.linalg.inv(jac)).sum(axis=1) * leg_bound[row] * 1.01 + 1e-12
        dpose = np.abs([d[f"actuators.platform.pose[{i}]"][row] - ours[f"actuators.platform.pose[{i}]"][row]
                        for i in range(1, 7)])
        assert np.all(dpose <= bound), (row, dpose, bound)

    # the servo current (Kd = 0 here, so the PD is proportional)
    assert float(sc.instances["actuators"].parameters.get("kd", start("kd"))) == 0.0
    from scipy import signal
    from components.actuators.servo import ServoParams
    f = ServoParams.__dataclass_fields__
    ma_per_digit = f["da_volts_per_digit"].default * f["servo_amp_mA_per_V"].default
    ma_per_count = kp * ma_per_digit / f["da_prescale"].default
    b, a = signal.butter(2, start("filter1.cutoff"), analog=True)
    _, g = signal.impulse((b, a), T=np.linspace(0.0, 0.5, 50_001))
    ref_pulse = h * np.max(np.abs(g))                                            # count
    d_current = np.column_stack([np.abs(d[f"actuators.leg.current[{i}]"] - ours[f"actuators.leg.current[{i}]"])
                                 for i in range(1, 7)])
    assert np.all(d_current[first:] <= ma_per_count * (seen[first:] * ref_pulse + 1) + ma_per_digit + 1e-12)


LOOP = """
[simulation]
stop = "0.02"

[instances.p]
component = "probe"
step = "0.01"
[instances.p.parameters]
gain = 0.5
offset = 1.0

[instances.q]
component = "probe"
step = "0.01"
[instances.q.parameters]
gain = 0.25
offset = 1.0

[[connections]]
from = "p.y"
to = "q.u"

[[connections]]
from = "q.y"
to = "p.u"
"""


@pytest.mark.slow
def test_initialization_of_an_algebraic_loop_differs(write_scenario):
    # p.y = 1 + u_p / 2 and q.y = 1 + u_q / 4 at t = 0 (the probe's initial outputs depend
    # on its input), connected in a loop: the fixed point (12/7, 10/7) is reached only in
    # the limit. We iterate until nothing changes and refuse; libcosim makes (number of
    # simulators + 1) = 3 Jacobi passes, p: 0 -> 1 -> 1.5 -> 1.625, q: 0 -> 1 -> 1.25 ->
    # 1.375, and runs from there.
    path = write_scenario(LOOP)
    with pytest.raises(master.VesError, match="did not settle"):
        master.simulate(path)
    d = run_libcosim(path).data
    assert (d["p.y"][0], d["q.y"][0], d["p.u_seen"][0], d["q.u_seen"][0]) == (1.625, 1.375, 1.25, 1.5)


# -- every scenario's SSP archive in libcosim's own SSP loader -------------------------------

SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
LIBCOSIM_TICKS = 3
#: Scenarios whose controller refuses libcosim's clock: it takes a ramp only if its start
#: and duration are whole numbers of its period, and libcosim's period at the 1/2900 s
#: base step is 29 x 344 827 ns = 0.009 999 983 s (0.5 s is 50.000 085 of them). libcosim
#: has loaded the archive when this happens: the controller raises in its first doStep.
REFUSED_CLOCK = {"trajectory_ramp": "ramp_start_s", "workspace_limit_hold": "ramp_duration_s"}


@pytest.fixture(scope="module")
def libcosim_ssp_runs():
    """Every scenario exported and loaded by libcosim's SSP loader, a few ticks each (in one
    child process: its start and imports are paid once)."""
    return run_libcosim_each(SCENARIOS, config="ssp", ticks=LIBCOSIM_TICKS)


def test_every_committed_scenario_is_fmi_2_and_some_share_parameters_or_write_files():
    assert len(SCENARIOS) > 20
    loaded = [master.load(path) for path in SCENARIOS]
    for sc in loaded:
        assert {i.fmu.fmi_version for i in sc.instances.values()} == {"2.0"}, sc.name
    # what the loads below check is there to be checked
    assert any(sc.shared for sc in loaded) and any(sc.output_paths() for sc in loaded)


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_ssp_export_loads_in_libcosims_ssp_loader(path, libcosim_ssp_runs):
    run = libcosim_ssp_runs[path]
    if master.load(path).algorithm == "gauss-seidel":
        # libcosim's fixed-step algorithm is Jacobi: such a scenario is refused, saying so
        assert isinstance(run, Exception) and "a gauss-seidel scenario cannot run there" in str(run), run
        return
    if path.stem in REFUSED_CLOCK:
        assert isinstance(run, master.SimulationError), run
        assert "step failed" in str(run) and "controller" in str(run)
        assert f"{REFUSED_CLOCK[path.stem]} = " in str(run) and "control periods (0.009999983 s)" in str(run)
        return
    assert not isinstance(run, Exception), run
    assert run.ticks == LIBCOSIM_TICKS and run.error is None
    sc = master.load(path)
    files = {(f.instance, f.variable): f for f in sc.output_files}
    for name in sc.instances:
        expected = sc.values_to_set(name)
        for var, f in files.items():
            if var[0] == name and var[1] in expected:
                # a file the FMU writes travels as the scenario gives it (relative: relative)
                expected[var[1]] = f.value
        assert run.parameters[name] == expected, name
    for shared in sc.shared:
        assert {run.parameters[r.instance][r.variable] for r in shared.targets} == {shared.value}, shared.name
