"""The error budget of the VES emulating the SRMS (report 4.3): the VES-vs-direct difference
split by cause, each cause switched off in turn, everything else as in the scenario.

    python analysis/srms_error_budget.py [--cases unberth_puma560 unberth_doss] [--jobs 2]
                                         [--variant compensated] [--no-plates-table] [--keep DIR]

For each budget case (default: the PUMA 560 and the DOSS on the unberth configuration) the
VES scenario ``scenarios/srms_<case>_ves.toml`` runs as committed (the baseline) and once per
variant below; every run is compared with the direct simulation on the VES's modes by
:func:`ves_cosim.srms_comparison.figures` (its RMS difference over the whole run, the largest
over the coordinates as a fraction of the largest direct peak of the kind; its worst peak
ratio and lowest correlation over the significant coordinates; the dominant frequency and
the damping of the residual vibration). The share of a cause is

    share = (baseline RMS difference - RMS difference with the cause off) / baseline,

per kind (translation, rotation). The RMS differences of the causes do not add (they are
signals that partly cancel), so the shares need not sum to 100 % and one may be negative
(switching that cause off alone makes the VES worse).

Variants (overrides of the committed scenario's specification, master.spec; every override
checks that what it changes is there, the master refuses a parameter name the FMU does not
have; the variants stay in memory, only their data files are written, to a fresh temporary
folder):

1. ``filter``: a copy of components/sensor/sensor.toml with the 20 Hz filter at 1000 Hz, given
   to the sensor and to the controller (its plates' compensation model reads the cut-off);
   the noise density scaled by sqrt(20/1000) so the noise at the samples keeps its variance
   (the filter's lag is switched off, not the noise let through; the noise is cause 5);
2. ``delay``: the controller at the base step, 1/2900 s (its admittance model is
   discretised at its step, its commands take effect one base tick later);
3. ``actuators``: the robot's base driven by the controller's commanded pose, velocity and
   acceleration (the actuators still run, for the leg counts the safety checks read);
4. ``quantization``: Temposonics, D/A and leg-command quantization, the sensor's A/D
   rounding and the controller's command rounding off;
5. ``noise``: the sensor's ground noise off;
6. ``modes``: not a VES run: the direct simulation on the VES's modes against the direct
   simulation on every mode of the modal data file (components/modal/configurations/<configuration>.toml);
7. ``gravity``: gravity off in the robot and in the controller (the compensation's leak: it
   rotates the static wrench with the commanded orientation, the sensor feels the actual);
8. ``plates``: ``compensate.plates = false``: here the variant switches a cause *on*, so the
   row reports what the compensation removes, (RMS without - baseline) / baseline;
9. ``all``: 1-5 and 7 together (what remains: the legs' bandwidth-free, filter-free loop,
   the ZOH at the base step, the plates' compensation model);
10. ``robot``: not a cause but the fidelity gain, ``compensate.robot = true``: the controller
   carries the robot's rigid-body inertia in the admittance's augmented modal mass instead
   of feeding it back through the delayed, filtered measured wrench (its share is the part
   of the baseline difference it removes);
11. ``uncompensated``: only with ``--variant compensated``, where 10 is already on: the
   legs' lag compensation off (``compensate.robot``, ``compensate.lead`` and
   ``compensate.predict`` false, the lead's adaptation with them, docs/compensation.md, and the legs' model back at their
   own gains, which the plates' compensation reads too): the as-built controller, run as long
   as the compensated scenario; like 8 it switches a cause *on*, so the row reports what the
   compensation removes, (RMS without - baseline) / baseline.

**Scenario variants** (``--variant NAME``, as ``ves-cosim srms-compare --variant``): the
budget of ``scenarios/srms_<case>_ves_<NAME>.toml`` instead of the committed as-built
scenarios, e.g. ``compensated`` (the legs' lag compensated, 35 s runs): the same causes
switched off in the same way, the direct simulations as long as the VES run and on the
variant's modes (the compensated DOSS keeps 3 where the as-built keeps 2). A cause the
variant's scenario already has off (the compensated PUMA 560 cases run without sensor noise)
is not run; its row says so. ``--variant compensated --no-plates-table --jobs 1``: 30 runs of
35 s, about 9 minutes of CPU (17 minutes on a shared 2-CPU machine; the controller at the
base step, rows 2 and 9, takes most of it).

Native twins: the scenarios run the actuators and the robot on their C twins (the Python FMUs'
results, tests/native); a run with the sensor's noise off (``noise``, ``all``) runs the sensor
on its twin too, which then gives the Python sensor's A/D counts (with the noise on, the
twin's noise is another realization than the Python sensor's, so those runs keep the Python
sensor).

A second table gives, for all eight cases, the peak ratio, correlation and RMS difference
with the plates compensated (the scenarios) and without. The VES runs go to ``--jobs``
processes (default 2); the whole script takes about 6-8 minutes on a 2-CPU machine.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from ves_cosim import srms_comparison as sc  # noqa: E402
from ves_cosim.paths import SCENARIO_DIR  # noqa: E402

BUDGET_CASES = ("unberth_puma560", "unberth_doss")
SENSOR_FILE = ROOT / "components" / "sensor" / "sensor.toml"
MOUNTING_FILE = ROOT / "components" / "stewart" / "mounting.toml"
FILTER_OFF_HZ = 1000.0
SENSOR_CUTOFF_HZ = 20.0

#: variant -> (row label, what is switched off); ``plates`` switches the uncompensated plates on.
VARIANTS = {
    "baseline": "the scenario (all causes on)",
    "filter": "1. sensor filter (20 Hz -> 1000 Hz, noise at the samples kept)",
    "delay": "2. one-period software delay (controller at 1/2900 s)",
    "actuators": "3. actuator dynamics (robot base driven by the commanded motion)",
    "quantization": "4. quantization (legs, D/A, A/D, commands)",
    "noise": "5. sensor noise",
    "modes": "6. the modes left out (direct on the VES's modes vs direct on all modes)",
    "gravity": "7. gravity-compensation leak (gravity off in robot and controller)",
    "plates": "8. plates' inertia (compensate.plates = false; what the compensation removes)",
    "all": "9. all of 1-5 and 7 off together",
    "no_plates": "8'. no plates (plate masses 0 in robot and controller; what the compensation leaves)",
    "actuators_no_plates": "3'. actuator dynamics, with no plates",
    "all_no_plates": "9'. all of 1-5 and 7, with no plates",
    "robot": "10. gain: the robot carried in the admittance's modal mass (compensate.robot = true)",
    "uncompensated": "11. the legs' lag compensation (compensate.robot, .lead, .predict = false; what it removes)",
}
#: the variants that switch a cause on: their share is what switching it off removes
SWITCHED_ON = ("plates", "uncompensated")
#: the compensations of docs/compensation.md, which ``uncompensated`` switches off
LAG_COMPENSATIONS = ("compensate.robot", "compensate.lead", "compensate.predict")
SINGLE = ("filter", "delay", "actuators", "quantization", "noise", "gravity")


# -- scenario variants, as overrides of the committed specification ---------------------------

def _parameter(spec, instance: str, key: str, value, old=...) -> dict:
    """The override of one parameter; with ``old`` given, the parameter must be there with
    that value (so a variant cannot silently change nothing)."""
    if instance not in spec.instance_names:
        raise AssertionError(f"scenario has no instance {instance!r}")
    params = spec.parameters(instance)
    if old is not ... and params.get(key, ...) != old:
        raise AssertionError(f"{instance}.{key}: expected {old!r}, found {params.get(key, '<absent>')!r}")
    return {f"instances.{instance}.parameters.{key}": value}


def _reconnected(spec, changes: list[tuple[str, str, str]]) -> dict:
    """The override of the connections with each (from, to, new from) rewired."""
    connections = [dict(c) for c in spec.data["connections"]]
    for old_from, to, new_from in changes:
        hits = [c for c in connections if c.get("from") == old_from and c.get("to") == to]
        if len(hits) != 1:
            raise AssertionError(f"expected one connection {old_from} -> {to}, found {len(hits)}")
        hits[0]["from"] = new_from
    return {"connections": connections}


def sensor_variant(folder: Path, cutoff_hz: float = FILTER_OFF_HZ) -> Path:
    """A copy of sensor.toml with the filter at ``cutoff_hz`` and the noise density scaled
    so the noise at the samples keeps its variance (for the exact discretisation it is the
    continuous filter's stationary variance, density^2 x ENBW, and ENBW is proportional to
    the cut-off at a fixed order)."""
    text = SENSOR_FILE.read_text(encoding="utf-8")
    density = tomllib.loads(text)["noise"]["density"]
    scale = math.sqrt(SENSOR_CUTOFF_HZ / cutoff_hz)
    edits = [(f"cutoff_hz = {SENSOR_CUTOFF_HZ}\n", f"cutoff_hz = {cutoff_hz!r}\n"),
             ("density = [" + ", ".join(repr(d) for d in density) + "]",
              "density = [" + ", ".join(repr(d * scale) for d in density) + "]")]
    for old, new in edits:
        if text.count(old) != 1:
            raise AssertionError(f"{SENSOR_FILE} has {text.count(old)} occurrences of {old!r}, expected 1")
        text = text.replace(old, new)
    data = tomllib.loads(text)
    assert data["filter"]["cutoff_hz"] == cutoff_hz
    path = folder / f"sensor_filter_{int(cutoff_hz)}hz.toml"
    path.write_text(text, encoding="utf-8")
    return path


def mounting_variant(folder: Path) -> Path:
    """A copy of the mounting file with both plates massless (same geometry)."""
    text = MOUNTING_FILE.read_text(encoding="utf-8")
    data = tomllib.loads(text)
    for plate in ("top_plate", "adapter_plate"):
        old = f"mass_kg = {data[plate]['mass_kg']!r}"
        if text.count(old) != 1:
            raise AssertionError(f"{MOUNTING_FILE} has {text.count(old)} occurrences of {old!r}, expected 1")
        text = text.replace(old, "mass_kg = 0.0")
    data = tomllib.loads(text)
    assert data["top_plate"]["mass_kg"] == data["adapter_plate"]["mass_kg"] == 0.0
    path = folder / "mounting_no_plates.toml"
    path.write_text(text, encoding="utf-8")
    return path


def overrides(spec, variant: str, folder: Path) -> dict:
    """The overrides that switch ``variant``'s cause off in the scenario ``spec``."""
    o: dict = {}
    if variant == "baseline":
        return o
    if variant == "filter":
        path = {"path": str(sensor_variant(folder))}
        o |= _parameter(spec, "sensor", "sensor.file", path) | _parameter(spec, "controller", "sensor.file", path)
    elif variant == "delay":
        if spec.data["instances"]["controller"].get("step") != "1/100":
            raise AssertionError("controller step is not 1/100")
        o["instances.controller.step"] = "1/2900"
    elif variant == "actuators":
        o |= _reconnected(spec, [(f"actuators.platform.{kind}[1:6]", f"robot.base.{kind}[1:6]",
                                  f"controller.command.{kind}[1:6]") for kind in ("pose", "velocity", "acceleration")])
    elif variant == "quantization":
        for key in ("quantize.transducer", "quantize.da", "quantize.command"):
            o |= _parameter(spec, "actuators", key, False)
        o |= _parameter(spec, "sensor", "quantize", False) | _parameter(spec, "controller", "round_commands", False)
    elif variant == "noise":
        o |= _parameter(spec, "sensor", "noise.enabled", False)
    elif variant == "gravity":
        o |= _parameter(spec, "robot", "gravity", False) | _parameter(spec, "controller", "gravity", False)
    elif variant == "plates":
        o |= _parameter(spec, "controller", "compensate.plates", False, old=True)
    elif variant == "robot":
        o |= _parameter(spec, "controller", "compensate.robot", True)
    elif variant == "uncompensated":
        for key in LAG_COMPENSATIONS:
            o |= _parameter(spec, "controller", key, False, old=True)
        # the plates' compensation reads the same model of the legs: back at the legs' own
        # gains it is the as-built controller's (the mode rule, -1, then settles its modes)
        o |= _parameter(spec, "controller", "compensate.leg_model.gain_scale", 1.0)
        # the lead adapted goes with the lead (the controller refuses one without the other)
        if spec.parameters("controller").get("compensate.lead.adapt", False):
            o |= (_parameter(spec, "controller", "compensate.lead.adapt", False)
                  | _parameter(spec, "controller", "compensate.lead.adapt.tuning", 1.0))
    elif variant == "all":
        for v in SINGLE:
            o |= overrides(spec.with_overrides(o), v, folder)
    elif variant == "no_plates":
        path = {"path": str(mounting_variant(folder))}
        o |= (_parameter(spec, "controller", "compensate.plates", False, old=True)
              | _parameter(spec, "controller", "mounting.file", path) | _parameter(spec, "robot", "mounting.file", path)
              | _parameter(spec, "robot", "top_plate.mass", 0.0) | _parameter(spec, "robot", "adapter_plate.mass", 0.0))
    elif variant.endswith("_no_plates"):
        first = overrides(spec, variant[:-len("_no_plates")], folder)
        o = first | overrides(spec.with_overrides(first), "no_plates", folder)
    else:
        raise ValueError(f"unknown variant {variant!r}")
    return o


def native_sensor_when_quiet(spec, changes: dict) -> dict:
    """``changes`` with the sensor on its native twin when its noise is off: without noise the
    twin gives the Python sensor's counts (tests/native), with it another noise realization."""
    from components.registry import TWINS
    twin_of = {python: twin for twin, python in TWINS.items()}
    variant_spec = spec.with_overrides(changes)
    component = variant_spec.data["instances"]["sensor"].get("component")
    if component in twin_of and variant_spec.parameters("sensor").get("noise.enabled") is False:
        return {**changes, "instances.sensor.component": twin_of[component]}
    return changes


def scenario_spec(case: str, ves_variant: str = ""):
    """The committed VES scenario of ``case`` (``ves_variant``: ``srms_<case>_ves_<ves_variant>.toml``,
    :func:`ves_cosim.srms_comparison.ves_path`) as a specification."""
    from master.spec import ScenarioSpec
    return ScenarioSpec.from_file(sc.ves_path(case, SCENARIO_DIR, ves_variant))


class CauseAlreadyOff(AssertionError):
    """A variant that would change nothing: the scenario has its cause off already."""


def variant(case: str, variant_name: str, folder: Path, ves_variant: str = ""):
    """The variant's specification (in memory; its data files, if any, in ``folder``),
    without the plots (simulate draws none)."""
    base = scenario_spec(case, ves_variant)
    changes = overrides(base, variant_name, folder)
    if variant_name != "baseline" and base.with_overrides(changes) == base:
        raise CauseAlreadyOff(f"variant {variant_name!r} changed nothing in {base.name}")
    changes = native_sensor_when_quiet(base, changes)
    suffix = f"_{ves_variant}" if ves_variant else ""
    return base.with_overrides({**changes, "plots": None}, name=f"srms_{case}_ves{suffix}__{variant_name}")


def variants_for(ves_variant: str = "") -> list[str]:
    """The budget's variants of a scenario variant: all of :data:`VARIANTS` but the one that
    the variant's scenario has on by construction (``robot`` in the compensated ones) or that
    needs it on (``uncompensated`` only where the compensation is on)."""
    leave_out = "robot" if ves_variant == "compensated" else "uncompensated"
    return [v for v in VARIANTS if v != leave_out]


# -- runs ---------------------------------------------------------------------------------

def run_ves(spec) -> dict:
    """One VES run of a specification: commanded and actual platform poses, or why it stopped."""
    import master
    from master.scenario import Scenario
    t0 = time.process_time()
    try:
        r = master.simulate(Scenario.from_spec(spec))
    except master.StopConditionMet as exc:
        return {"error": str(exc), "seconds": time.process_time() - t0}
    cmd = np.column_stack([r[f"controller.command.pose[{i}]"] for i in range(1, 7)])
    act = np.column_stack([r[f"actuators.platform.pose[{i}]"] for i in range(1, 7)])
    return {"time": np.asarray(r["time"]), "cmd": cmd, "act": act, "seconds": time.process_time() - t0}


def run_direct(case: str, all_modes: bool, ves_variant: str = "", t_end_s: float = sc.T_END_S) -> dict:
    """The direct simulation (loop of cores, 1/2900 s) to ``t_end_s`` on the VES's modes (those
    of the ``ves_variant`` scenario) or on all modes."""
    from components.srms import direct, plant
    from components.modal.structure import BUILT_IN
    t0 = time.process_time()
    configuration, robot = sc._split(case)
    data = BUILT_IN[configuration]
    n = len(data.omega_rad_s) if all_modes else sc.ves_modes(case, ves_variant)
    data = data.truncated(n)
    params = plant.PlantParams(data.omega_rad_s, data.damping_ratio, data.phi)
    model, traj = sc.sweep(robot)
    d = direct.simulate(params, model, traj, t_end_s, 1 / 2900, sample_every=int(round(sc.SAMPLE_S * 2900)))
    return {"time": d.time, "pose": d.pose - d.pose[0], "n": n, "seconds": time.process_time() - t0}


def _call(job):
    kind, args = job
    if kind == "already off":
        return {"already_off": args[0], "seconds": 0.0}
    return run_ves(*args) if kind == "ves" else run_direct(*args)


def run_all(jobs: dict, workers: int) -> dict:
    """``jobs``: key -> ("ves", (spec,)), ("direct", (case, all_modes, ves_variant, t_end_s)) or
    ("already off", (why,)) (nothing runs); results by key."""
    keys = list(jobs)
    if workers <= 1:
        return {k: _call(jobs[k]) for k in keys}
    import multiprocessing
    # the slowest first (the controller at the base step), so the pool ends together
    keys.sort(key=lambda k: (0 if k[1] in ("delay", "all", "all_no_plates") else 1 if jobs[k][0] == "ves" else 2))
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {k: pool.submit(_call, jobs[k]) for k in keys}
        return {k: f.result() for k, f in futures.items()}


# -- figures ------------------------------------------------------------------------------

@dataclass
class Figures:
    rms: tuple            #: (translation, rotation) RMS difference / largest direct peak of the kind
    peak_ratio: tuple
    correlation: tuple
    frequency_hz: float   #: dominant frequency of the residual vibration (VES or the compared signal)
    damping: float        #: its damping ratio
    direct_damping: float
    error: str = ""


def compare(case: str, n_modes: int, ves: np.ndarray, direct: dict, time_: np.ndarray) -> Figures:
    """``figures`` of the flange motion ``ves`` (k, 6) against the direct simulation."""
    if len(ves) != len(direct["pose"]) or not np.allclose(time_, direct["time"], atol=1e-9):
        raise AssertionError(f"{case}: VES and direct time grids differ")
    r = sc.figures_against(direct["time"], ves, direct["pose"], case=case, n_modes=n_modes)
    return Figures(r.rms_difference, r.peak_ratio, r.correlation, r.frequency_hz["ves"], r.damping["ves"],
                   r.damping["direct"])


def ves_figures(case: str, result: dict, direct: dict) -> Figures:
    if "error" in result:
        return Figures((math.nan,) * 2, (math.nan,) * 2, (math.nan,) * 2, math.nan, math.nan, math.nan,
                       result["error"])
    return compare(case, direct["n"], sc.flange_motion(result["cmd"]), direct, result["time"])


def share(baseline: Figures, other: Figures, sign: float = 1.0) -> tuple:
    """(baseline - other) / baseline per kind (times ``sign``)."""
    return tuple(sign * (b - o) / b for b, o in zip(baseline.rms, other.rms))


def budget(case: str, results: dict) -> list[tuple[str, Figures, tuple]]:
    """Rows (variant, figures, share) of one case from the run results."""
    direct = results[(case, "direct")]
    base = ves_figures(case, results[(case, "baseline")], direct)
    rows = [("baseline", base, (math.nan, math.nan))]
    for v in ("filter", "delay", "actuators", "actuators_no_plates", "quantization", "noise", "modes", "gravity",
              "plates", "no_plates", "all", "all_no_plates", "robot", "uncompensated"):
        if (case, "direct_all" if v == "modes" else v) not in results:
            continue
        if "already_off" in results.get((case, v), {}):
            rows.append((v, None, (math.nan, math.nan)))
            continue
        if v == "modes":
            full = results[(case, "direct_all")]
            f = compare(case, direct["n"], direct["pose"], full, direct["time"])
            # the direct simulation on the VES's modes "is the VES" here: its difference from
            # the full-mode one, as a fraction of the baseline difference
            rows.append((v, f, tuple(x / b for x, b in zip(f.rms, base.rms))))
            continue
        f = ves_figures(case, results[(case, v)], direct)
        rows.append((v, f, share(base, f, -1.0 if v in SWITCHED_ON else 1.0)))
    return rows


def _pct(x: float) -> str:
    return "—" if not np.isfinite(x) else f"{100 * x:.0f} %"


def _num(x: float, fmt: str) -> str:
    return "—" if not np.isfinite(x) else format(x, fmt)


def budget_table(case: str, rows) -> str:
    lines = [f"**{case}** (VES vs direct on the VES's modes; share = (baseline - cause off) / baseline)", "",
             "| cause switched off | RMS diff t, r | share t, r | peak ratio t, r | correlation t, r | "
             "f Hz | damping (direct) |",
             "|---|---|---|---|---|---|---|"]
    for v, f, s in rows:
        label = VARIANTS[v]
        if f is None:
            lines.append(f"| {label} | (already off in the scenario: not run) | | | | | |")
            continue
        if v == "modes":
            cells = f"{_pct(s[0])}, {_pct(s[1])} of baseline"
        elif v in SWITCHED_ON:
            cells = f"+{_pct(s[0])}, +{_pct(s[1])} (removed)" if np.all(np.isfinite(s)) else "—"
        elif v == "baseline":
            cells = ""
        else:
            cells = f"{_pct(s[0])}, {_pct(s[1])}"
        note = f" (stopped: {f.error})" if f.error else ""
        lines.append(f"| {label}{note} | {_pct(f.rms[0])}, {_pct(f.rms[1])} | {cells} | "
                     f"{_num(f.peak_ratio[0], '.2f')}, {_num(f.peak_ratio[1], '.2f')} | "
                     f"{_num(f.correlation[0], '.3f')}, {_num(f.correlation[1], '.3f')} | "
                     f"{_num(f.frequency_hz, '.2f')} | {_num(f.damping, '.3f')} ({_num(f.direct_damping, '.3f')}) |")
    return "\n".join(lines)


def plates_table(cases: list[str], results: dict) -> str:
    lines = ["| case | modes | peak ratio t, r (compensated / not) | correlation t, r (compensated / not) | "
             "RMS diff t, r (compensated / not) | damping VES (compensated / not; direct) |",
             "|---|---|---|---|---|---|"]
    for case in cases:
        direct = results[(case, "direct")]
        a = ves_figures(case, results[(case, "baseline")], direct)
        b = ves_figures(case, results[(case, "plates")], direct)
        lines.append(
            f"| {case} | {direct['n']} | {_num(a.peak_ratio[0], '.2f')}, {_num(a.peak_ratio[1], '.2f')} / "
            f"{_num(b.peak_ratio[0], '.2f')}, {_num(b.peak_ratio[1], '.2f')} | "
            f"{_num(a.correlation[0], '.3f')}, {_num(a.correlation[1], '.3f')} / "
            f"{_num(b.correlation[0], '.3f')}, {_num(b.correlation[1], '.3f')} | "
            f"{_pct(a.rms[0])}, {_pct(a.rms[1])} / {_pct(b.rms[0])}, {_pct(b.rms[1])} | "
            f"{_num(a.damping, '.3f')} / {_num(b.damping, '.3f')}; {_num(a.direct_damping, '.3f')} |")
    return "\n".join(lines)


def jobs_for(budget_cases, plate_cases, folder: Path, variants=None, ves_variant: str = "") -> dict:
    """The runs the tables need: for a budget case its baseline, every variant of
    ``variants`` (default: all of :func:`variants_for`) and the direct simulations; for a
    plates case the baseline, ``plates`` and the direct simulation on the VES's modes; the
    scenarios those of ``ves_variant`` (:func:`scenario_spec`), the direct simulations as
    long as they run. A variant whose cause the scenario has off already is a job that runs
    nothing (:class:`CauseAlreadyOff`)."""
    variants = variants_for(ves_variant) if variants is None else ["baseline", *variants]
    jobs = {}
    for case in dict.fromkeys([*budget_cases, *plate_cases]):
        wanted = [v for v in variants if v != "modes"] if case in budget_cases else []
        if case in plate_cases:
            wanted += ["baseline", "plates"]
        for v in dict.fromkeys(wanted):
            try:
                jobs[(case, v)] = ("ves", (variant(case, v, folder, ves_variant),))
            except CauseAlreadyOff as exc:
                jobs[(case, v)] = ("already off", (str(exc),))
        t_end_s = float(scenario_spec(case, ves_variant).data["simulation"]["stop"])
        jobs[(case, "direct")] = ("direct", (case, False, ves_variant, t_end_s))
        if case in budget_cases and "modes" in variants:
            jobs[(case, "direct_all")] = ("direct", (case, True, ves_variant, t_end_s))
    return jobs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/srms_error_budget.py", description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", default=list(BUDGET_CASES), help="budget cases (default: %(default)s)")
    ap.add_argument("--variant", default="", metavar="NAME",
                    help="the budget of the VES scenarios srms_<case>_ves_NAME.toml (e.g. compensated) "
                         "instead of srms_<case>_ves.toml")
    ap.add_argument("--no-plates-table", action="store_true", help="skip the eight cases' plates table")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default: %(default)s)")
    ap.add_argument("-v", "--verbose", action="store_true", help="print each run's CPU time")
    ap.add_argument("--keep", type=Path, default=None,
                    help="write the variants' data files here (default: a temporary folder)")
    args = ap.parse_args(argv)
    plate_cases = [] if args.no_plates_table else sc.cases()
    folder = args.keep or Path(tempfile.mkdtemp(prefix="ves_srms_budget_"))
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    jobs = jobs_for(args.cases, plate_cases, folder, ves_variant=args.variant)
    from master.scenario import Scenario
    Scenario.from_spec(jobs[(args.cases[0] if args.cases else plate_cases[0], "baseline")][1][0])  # builds FMUs once
    results = run_all(jobs, args.jobs)
    out = [f"VES scenarios srms_<case>_ves_{args.variant}.toml", ""] if args.variant else []
    for case in args.cases:
        out += [budget_table(case, budget(case, results)), ""]
    if plate_cases:
        out += ["**Plates' compensation**, all cases (VES vs direct on the VES's modes)", "",
                plates_table(plate_cases, results), ""]
    print("\n".join(out))
    cpu = sum(r["seconds"] for r in results.values())
    if args.verbose:
        for k, r in results.items():
            print(f"  {k[0]} {k[1]}: {r['seconds']:.1f} s CPU", file=sys.stderr)
    print(f"{len(jobs)} runs, {cpu:.0f} s CPU, {time.perf_counter() - t0:.0f} s wall with {args.jobs} job(s); "
          f"the variants' data files in {folder}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
