"""The error budget's variants (analysis/srms_error_budget.py) switch off what they name
and nothing else the master would refuse: each variant scenario loads (so every parameter
it sets exists in its FMU) and differs from the committed scenario exactly where its
cause lives."""
from __future__ import annotations

import tomllib

import pytest

from master.scenario import Scenario
from conftest import load_analysis

budget = load_analysis("srms_error_budget")


@pytest.mark.parametrize("ves_variant, variant",
                         [(s, v) for s in ("", "compensated") for v in budget.variants_for(s)
                          if v not in ("modes", "baseline")])
def test_every_variant_loads_and_changes_what_it_names(ves_variant, variant, tmp_path):
    spec = budget.variant("unberth_doss", variant, tmp_path, ves_variant)
    scenario = Scenario.from_spec(spec)
    base = budget.scenario_spec("unberth_doss", ves_variant)
    assert spec.to_dict() != {k: v for k, v in base.to_dict().items() if k != "plots"}
    controller = scenario.instances["controller"].parameters
    if variant == "robot":
        assert controller["compensate.robot"] is True
    if variant == "uncompensated":
        assert [controller[k] for k in budget.LAG_COMPENSATIONS] == [False] * 3
    if variant == "plates":
        assert controller["compensate.plates"] is False
    if variant == "delay":
        assert scenario.instances["controller"].step == scenario.instances["robot"].step
    if variant == "noise":
        assert spec.parameters("sensor")["noise.enabled"] is False
    if variant == "filter":
        filtered = tomllib.loads(open(spec.parameters("sensor")["sensor.file"]["path"]).read())
        assert filtered["filter"]["cutoff_hz"] == budget.FILTER_OFF_HZ
    # the sensor runs on its native twin exactly when its noise is off (the twin's noise is
    # another realization; without noise it gives the Python sensor's counts)
    quiet = spec.parameters("sensor").get("noise.enabled") is False
    assert scenario.instances["sensor"].component == ("sensor_c" if quiet else "sensor")
    assert quiet == (variant.removesuffix("_no_plates") in ("noise", "all"))
    assert scenario.instances["robot"].component == "robot_c"


def test_the_filter_variant_keeps_the_noise_variance_at_the_samples(tmp_path):
    """Density^2 times the noise bandwidth, which scales with the cut-off at fixed order."""
    original = tomllib.loads(budget.SENSOR_FILE.read_text())
    changed = tomllib.loads(budget.sensor_variant(tmp_path).read_text())
    ratio = budget.FILTER_OFF_HZ / budget.SENSOR_CUTOFF_HZ
    for d0, d1 in zip(original["noise"]["density"], changed["noise"]["density"]):
        assert d1 ** 2 * ratio == pytest.approx(d0 ** 2, rel=1e-12)


@pytest.mark.study
def test_the_budget_puts_the_doss_difference_on_the_legs_not_the_filter(tmp_path):
    """The README's reading of the error budget (unberth, DOSS): driving the robot's base with
    the commanded motion (the legs' lag out of the loop) removes about three quarters of the
    VES-vs-direct difference and the extra damping with it; the 20 Hz filter, which the report
    blamed, a few per cent at most."""
    case = "unberth_doss"
    jobs = budget.jobs_for([case], [], tmp_path, variants=["filter", "actuators"])
    results = budget.run_all(jobs, workers=2)
    rows = {variant: (figures, share) for variant, figures, share in budget.budget(case, results)}
    legs, filt = rows["actuators"][1], rows["filter"][1]
    assert min(legs) > 0.6 and max(filt) < 0.1, (legs, filt)
    base, no_legs = rows["baseline"][0], rows["actuators"][0]
    assert base.damping > 2.5 * base.direct_damping          # the VES as built damps too much...
    assert abs(no_legs.damping - no_legs.direct_damping) < abs(base.damping - base.direct_damping) / 3


def _controller_defaults() -> dict:
    """The controller FMU's parameters at their declared start values."""
    from components.controller.fmu import Controller
    return {v.name: v.start for v in Controller.VARIABLES if v.causality == "parameter"}


@pytest.mark.parametrize("case", ["unberth_doss", "unberth_puma560"])
def test_the_compensated_budget_switches_the_same_causes_off_in_the_compensated_scenario(case, tmp_path):
    """``--variant compensated``: every variant starts from srms_<case>_ves_compensated.toml
    with the three lag compensations on, but ``uncompensated``, whose controller is the
    as-built scenario's (every parameter the compensated scenario adds at its FMU default);
    the direct simulations run as long as the compensated scenario; a cause the scenario has
    off already (the PUMA 560's noise) is a job that runs nothing."""
    jobs = budget.jobs_for([case], [], tmp_path, ves_variant="compensated")
    compensated = budget.scenario_spec(case, "compensated")
    assert (case, "robot") not in jobs and (case, "uncompensated") in jobs
    for (_, name), (kind, args) in jobs.items():
        if kind != "ves":
            continue
        controller = args[0].parameters("controller")
        on = [controller.get(key, False) for key in budget.LAG_COMPENSATIONS]
        assert on == [name != "uncompensated"] * 3, name
    as_built = budget.scenario_spec(case).parameters("controller")
    uncompensated = jobs[(case, "uncompensated")][1][0].parameters("controller")
    defaults = _controller_defaults()
    assert {k: v for k, v in uncompensated.items() if k not in as_built} == \
        {k: defaults[k] for k in uncompensated if k not in as_built}
    assert {k: uncompensated[k] for k in as_built} == as_built
    stop = compensated.data["simulation"]["stop"]
    assert stop > budget.sc.T_END_S
    assert jobs[(case, "direct")][1] == (case, False, "compensated", stop)
    noisy = compensated.parameters("sensor").get("noise.enabled", True)
    assert (jobs[(case, "noise")][0] == "ves") == noisy


def test_a_compensated_budget_is_tabulated_from_its_runs_with_the_cause_already_off(tmp_path):
    """The tables from stand-in runs of every job of the compensated unberth PUMA 560 (whose
    scenario has the noise off): a VES that is the direct motion scaled per variant, so each
    share is known; the noise row says it did not run, the modes row compares the two direct
    runs, and ``uncompensated`` (a cause switched on) reports what it removes."""
    import numpy as np
    case = "unberth_puma560"
    jobs = budget.jobs_for([case], [], tmp_path, variants=["filter", "noise", "modes", "uncompensated"],
                           ves_variant="compensated")
    time_s = np.arange(0, 35.0 + 1e-9, budget.sc.SAMPLE_S)
    motion = 1e-3 * np.sin(2 * np.pi * 0.47 * time_s) * np.exp(-0.05 * time_s)
    home = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])

    def platform(scale):        # platform poses whose flange moves by about scale x the motion
        poses = np.tile(home, (len(time_s), 1))
        poses[:, 0] += scale * motion
        poses[:, 5] += scale * motion    # 1 mrad about z, nearly linear at the flange
        return poses

    direct_pose = budget.sc.flange_motion(platform(1.0))
    errors = {"baseline": 0.2, "filter": 0.1, "uncompensated": 0.4}
    results = {}
    for (_, name), (kind, args) in jobs.items():
        if kind == "already off":
            results[(case, name)] = budget._call((kind, args))
        elif kind == "direct":
            results[(case, name)] = {"time": time_s, "pose": direct_pose, "n": 11 if args[1] else 3, "seconds": 0}
        else:
            cmd = platform(1.0 + errors.get(name, 0.2))
            results[(case, name)] = {"time": time_s, "cmd": cmd, "act": cmd, "seconds": 0}
    rows = {name: (figures, share) for name, figures, share in budget.budget(case, results)}
    assert rows["noise"][0] is None
    assert rows["filter"][1] == pytest.approx((0.5, 0.5), rel=1e-3)          # (0.2 - 0.1) / 0.2
    assert rows["uncompensated"][1] == pytest.approx((1.0, 1.0), rel=1e-3)   # (0.4 - 0.2) / 0.2, switched on
    assert rows["modes"][1][0] == pytest.approx(0.0, abs=1e-12)
    text = budget.budget_table(case, budget.budget(case, results))
    assert "| 5. sensor noise | (already off in the scenario: not run) |" in text
    assert "+100 %" in text and budget.VARIANTS["uncompensated"] in text


@pytest.mark.study
def test_with_the_compensation_the_legs_are_no_longer_the_cause_and_no_one_cause_remains(tmp_path):
    """The README's reading of the compensated budget (unberth, DOSS): the compensation
    removes most of the as-built VES's difference (switched off, the difference is more than
    three times the compensated one); the legs' lag is no longer a cause (driving the robot's
    base with the commanded motion leaves the compensation's lead with no lag to cancel: it
    does not help, the run may even grow until the leg-speed check trips); and neither the
    filter nor the gravity leak, switched off, removes more than a quarter of what is left."""
    case = "unberth_doss"
    jobs = budget.jobs_for([case], [], tmp_path, variants=["uncompensated", "actuators", "filter", "gravity"],
                           ves_variant="compensated")
    results = budget.run_all(jobs, workers=1)
    rows = {variant: (figures, share) for variant, figures, share in budget.budget(case, results)}
    base = rows["baseline"][0]
    assert min(rows["uncompensated"][0].rms) > 3 * max(base.rms), rows["uncompensated"]
    legs = rows["actuators"][0]
    assert legs.error or min(legs.rms) > max(base.rms), legs
    assert max(rows["filter"][1] + rows["gravity"][1]) < 0.25, (rows["filter"][1], rows["gravity"][1])
