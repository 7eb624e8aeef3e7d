"""The report's 4.3 comparison: how closely the VES reproduces the end-effector motion the
direct simulation predicts, for the four SRMS configurations and the two robots.

Per case (``srms_<configuration>_<robot>``) three simulations of the same motion and the
same modes (the modes the VES emulates, :mod:`.emulation`):

- **VES**: ``scenarios/srms_<case>_ves.toml`` (its golden results, or a fresh run with
  ``--run``): the end effector is the robot's flange, computed from the *commanded*
  platform pose (as the report's VES figures show) and, in columns of its own, from the
  actual (simulated) pose; gravity on, as the hardware runs;
- **direct**: the report's split simulation (ch. 3) as a loop of cores
  (``components/srms/direct.py``, what ``srms_<case>_direct.toml`` runs), at the base step
  1/2900 s, and again at 1/290 s for the sampling error;
- **reference**: the exact coupled ODE (``components/srms/coupled.py``), for the split error.

Definitions (fixed here and in the README): displacements are from the start pose, over the
whole run, the translation of the flange point and the rotation vector of its orientation
relative to the start, in the axes of {E} = {P} at home; peaks are per coordinate; the peak
ratio (VES / direct) and the correlation are taken over the coordinates whose direct peak
exceeds 20 % of the largest of its kind (translations among translations, rotations among
rotations), and the worst of those is reported; the RMS difference is over the whole run,
the largest over the coordinates, as a fraction of the largest peak of its kind; peaks,
ratios, correlations and RMS differences are over the first ``PEAK_WINDOW_S`` (15 s: the
motion and 10 s of residual), whatever the run's length. The residual vibration (from
half a second after the motion ends to the run's end) of the coordinate with the largest
direct peak is fitted with a sum of damped sinusoids (:mod:`.damped_fit`, the matrix
pencil); the direct simulation's dominant mode is its component of largest amplitude, and
the VES's and the reference's the component nearest it in frequency among their
significant ones (at least 20 % of their largest): its frequency and damping ratio are the
table's.

**Noise floor** (``--noise-floor``): the same VES scenario run with the robot still (every
joint held; the same seed, so the same sensor noise) gives the motion the noise alone makes;
each case's signal-to-noise ratio is the RMS of that coordinate's displacement in the VES run
over the RMS of the still run's, over the first 15 s and over the residual window; and the
floor's RMS, the largest over the coordinates over the first 15 s as a fraction of the largest
direct peak of its kind (as the RMS difference is): the RMS difference a VES whose only error
were the noise would have, so the RMS difference's distance above it is what is not noise.

**Variants** (``--variant NAME``): the VES scenarios ``srms_<case>_ves_<NAME>.toml`` (e.g.
``compensated``) instead of ``srms_<case>_ves.toml``, against the same direct scenario; the
direct simulation and the reference run as long as the VES run does.

The structure the VES scenario's controller emulates (``modal.configuration`` or
``modal.file``, its ``modal.modes`` and ``modal.max_frequency``, the rule's modes when
``modal.modes`` is -1) and the direct scenario's srms data (the same parameters of the srms
FMU), both read through the components' typed parameters, must describe the same structure: the same frame {E} and, for the modes
the VES keeps, the same frequencies, damping and mode shapes (a mode's sign may differ). A
case where they disagree is refused, naming both files (:func:`case_inputs`), since the
comparison would otherwise compare two different arms.

``ves-cosim srms-compare [--run] [--set INSTANCE.PARAMETER=VALUE ...] [--out DIR] [--cases ...]
[--scenarios DIR] [-q]`` (or ``python -m ves_cosim.srms_comparison`` with the same options,
:mod:`.srms_command`) writes the overlays (``<case>_translation.png``,
``<case>_rotation.png``) and ``comparison.md``; exit 2 when a case's inputs are refused.
``--set`` (repeatable, implies ``--run``) runs the VES scenarios with a parameter changed, e.g.
``--set controller.compensate.robot=true``: the scenario is built from its TOML data with the
value replaced (:func:`ves_scenario`), the file is not touched; the value is read as a TOML
value (``true``, ``3``, ``0.5``, ``"text"``), anything else as a string. The comparison's modes
follow an overridden ``modal.modes`` or ``modal.max_frequency``.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from components.frames import rotation_xyz
from components.manipulator import trajectory as tr
from components.manipulator.model import load_robot
from components.srms import coupled, direct, plant
from components.datafile import DataFileError
from components.modal.data import ModalData
from components.stewart.mounting import load_mounting

from .damped_fit import Component, dominant_component, fit
from .paths import SCENARIO_DIR
from .srms_command import ROBOTS, cases, parser

MOTION_END_S = 5.0
T_END_S = 15.0
SAMPLE_S = 0.01
#: peaks, ratios, correlations and RMS differences are over [0, PEAK_WINDOW_S]
PEAK_WINDOW_S = 15.0
#: the residual window starts this long after the motion ends
RESIDUAL_SETTLE_S = 0.5
#: poles of the residual's fit: two per mode for up to three modes, an offset, two spare
FIT_ORDER = 9
#: the override that holds the robot still (the noise floor's run): every joint held
ROBOT_STILL = (("robot", "joint.motion", "hold"),)


def _split(case: str) -> tuple[str, str]:
    for r in ROBOTS:
        if case.endswith("_" + r):
            return case[:-len(r) - 1], r
    raise ValueError(f"unknown case {case!r}; cases: {', '.join(cases())}")


def sweep(robot: str):
    model = load_robot(robot)
    motions = [tr.hold(0.0)] * model.n
    motions[ROBOTS[robot]] = tr.quintic(0.0, np.radians(30.0), 0.0, MOTION_END_S)
    return model, tr.make_trajectory(model, motions)


def ves_modes(case: str, variant: str = "") -> int:
    """How many modes the case's VES scenario (``variant``: :func:`ves_path`) emulates (its
    controller's selection)."""
    return case_inputs(case, variant=variant).modes.n_modes


class ComparisonInputError(ValueError):
    """A case whose VES and direct scenarios do not describe the same structure."""


@dataclass(frozen=True)
class CaseInputs:
    ves_scenario: Path
    direct_scenario: Path
    ves_data: Path        #: the VES controller's admittance modal data file
    direct_data: Path     #: the srms FMU's modal data file
    modes: ModalData      #: the modes the VES emulates (and the comparison's direct simulation uses)


def parse_override(text: str) -> tuple[str, str, object]:
    """``"instance.parameter=value"`` -> (instance, parameter, value); the instance is the name
    before the first dot, the value a TOML value (``true``, ``3``, ``0.5``, ``"x"``) or else the
    text itself (a string)."""
    import tomllib
    target, sep, raw = text.partition("=")
    instance, dot, parameter = target.strip().partition(".")
    if not sep or not dot or not instance or not parameter:
        raise ComparisonInputError(f"--set {text!r}: expected INSTANCE.PARAMETER=VALUE, "
                                   "e.g. controller.compensate.robot=true")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return instance, parameter, value


def _spec(path: Path, overrides=()):
    """The scenario's specification with ``overrides`` ((instance, parameter, value), as
    :func:`parse_override` gives them) applied to the instances' parameters."""
    from master.errors import ScenarioError
    from master.spec import ScenarioSpec
    try:
        spec = ScenarioSpec.from_file(path)
    except ScenarioError as exc:
        raise ComparisonInputError(f"{path}: cannot read the scenario ({exc})") from None
    for instance, parameter, _ in overrides:
        if instance not in spec.instance_names:
            raise ComparisonInputError(f"{path}: --set {instance}.{parameter}: no instance {instance!r} "
                                       f"(instances: {', '.join(spec.instance_names)})")
    return spec.with_overrides({f"instances.{i}.parameters.{p}": v for i, p, v in overrides})


def ves_scenario(path: Path, overrides=(), components=None):
    """The VES scenario at ``path`` with ``overrides`` applied (a variant of its
    specification, master.spec; relative paths resolve from the file's folder as usual),
    its built-in components resolved by ``components`` (default: the registered resolver)."""
    from master.scenario import Scenario
    return Scenario.from_spec(_spec(path, overrides), components)


def _typed(path: Path, spec, kind: type, what: str):
    """The typed parameters of the scenario's one instance whose parameters are a ``kind``
    (the scenario built from ``spec``, so a ``modal.modes = -1`` is settled by the rule)."""
    from master.errors import ScenarioError
    from master.scenario import Scenario

    from .parameters import instance_parameters
    try:
        scenario = Scenario.from_spec(spec)
        found = [p for p in (instance_parameters(scenario, n) for n in scenario.instances) if isinstance(p, kind)]
    except ScenarioError as exc:
        raise ComparisonInputError(str(exc)) from None
    except (ValueError, DataFileError) as exc:
        raise ComparisonInputError(f"{path}: {exc}") from None
    if not found:
        raise ComparisonInputError(f"{path}: no {what}")
    return found[0]


def ves_path(case: str, scenario_dir: Path = SCENARIO_DIR, variant: str = "") -> Path:
    """The VES scenario of a case: ``srms_<case>_ves.toml``, or ``srms_<case>_ves_<variant>.toml``."""
    return scenario_dir / (f"srms_{case}_ves.toml" if not variant else f"srms_{case}_ves_{variant}.toml")


def case_inputs(case: str, scenario_dir: Path = SCENARIO_DIR, overrides=(), variant: str = "") -> CaseInputs:
    """The two scenarios of a case, their modal data files and the VES's modes, checked to
    agree (same frame; the VES's modes equal the srms data's first modes); ``overrides``
    (:func:`parse_override`) apply to the VES scenario (``variant``: :func:`ves_path`). Both are read through the
    components' typed parameters: the controller's emulated structure (its selection, the
    rule's when it asks for it) and the srms plant's.

    Raises
    ------
    ComparisonInputError
        A file is missing or unreadable, or the two data files disagree (both named).
    """
    from components.controller.core import ControllerParams
    ves = ves_path(case, scenario_dir, variant)
    direct_path = scenario_dir / f"srms_{case}_direct.toml"
    controller = _typed(ves, _spec(ves, overrides), ControllerParams, "controller")
    srms = _typed(direct_path, _spec(direct_path), plant.PlantParams, "srms plant")
    if controller.emulated is None:
        raise ComparisonInputError(f"{ves}: the controller emulates no structure (modal.configuration or modal.file)")
    if srms.structure is None:
        raise ComparisonInputError(f"{direct_path}: the srms plant's modes come from no modal data file")
    ves_data, direct_data = Path(controller.emulated.source.path), Path(srms.structure.source.path)
    try:
        a = controller.emulated.selected()
        b = replace(srms.structure.selected(), damping_ratio=np.asarray(srms.zeta))
    except (DataFileError, ValueError) as exc:
        raise ComparisonInputError(f"{case}: {exc}") from None
    problems = disagreements(a, b)
    if problems:
        raise ComparisonInputError(
            f"{case}: the VES's emulated modal data {ves_data} (in {ves.name}) and the srms data "
            f"{direct_data} (in {direct_path.name}) disagree: " + "; ".join(problems))
    return CaseInputs(ves, direct_path, ves_data, direct_data, a)


def disagreements(ves: ModalData, srms: ModalData, rtol: float = 1e-9) -> list[str]:
    """How the VES's modes differ from the srms data's first modes and frame (empty: none)."""
    out = []
    if not np.allclose(ves.ee_position_m, srms.ee_position_m, rtol=0, atol=1e-9):
        out.append(f"frame {{E}} origin {np.round(ves.ee_position_m, 6).tolist()} m vs "
                   f"{np.round(srms.ee_position_m, 6).tolist()} m")
    if not np.allclose(ves.ee_rotation, srms.ee_rotation, rtol=0, atol=1e-9):
        out.append("frame {E} orientation differs (rotation_orbiter)")
    n = ves.n_modes
    if n > srms.n_modes:
        return out + [f"the VES emulates {n} modes, the srms data has {srms.n_modes}"]
    for i in range(n):
        fa, fb = ves.frequencies_hz[i], srms.frequencies_hz[i]
        if abs(fa - fb) > rtol * abs(fb):
            out.append(f"mode {i + 1} frequency {fa:.6g} Hz vs {fb:.6g} Hz")
            continue
        if abs(ves.damping_ratio[i] - srms.damping_ratio[i]) > 1e-12:
            out.append(f"mode {i + 1} damping {ves.damping_ratio[i]:.6g} vs {srms.damping_ratio[i]:.6g}")
        pa, pb = ves.phi[:, i], srms.phi[:, i]
        scale = max(np.abs(pb).max(), 1e-300)
        if min(np.abs(pa - pb).max(), np.abs(pa + pb).max()) > 1e-9 * scale:
            out.append(f"mode {i + 1} shape at the end effector differs")
    return out


def flange_motion(poses: np.ndarray, mounting=None) -> np.ndarray:
    """(k, 6) displacement and rotation vector of the robot's flange from the start, in the
    axes of {P} at home, from platform poses (k, 6) in {I}."""
    r = (mounting or load_mounting()).flange_origin_P
    R = np.array([rotation_xyz(p[3:6]) for p in poses])
    position = poses[:, :3] + R @ r
    rel = Rotation.from_matrix(R @ R[0].T).as_rotvec()
    return np.hstack([position - position[0], rel])


@dataclass
class Case:
    """The simulations of one case on one time grid (every SAMPLE_S to T_END_S)."""

    name: str
    n_modes: int
    time: np.ndarray
    ves: np.ndarray            #: flange from the commanded pose, (k, 6)
    ves_actual: np.ndarray     #: flange from the actual pose
    direct: np.ndarray
    direct_coarse: np.ndarray  #: the direct simulation at 1/290 s, every 0.1 s (every 10th sample)
    reference: np.ndarray
    floor: np.ndarray | None = None   #: flange from the commanded pose of the VES run with the robot still


#: The runs of a case, in the order :func:`simulate` makes them (one progress step each), and
#: the noise floor's, with ``noise_floor``.
RUNS = ("VES", "direct at 1/2900 s", "direct at 1/290 s", "exact reference")
FLOOR_RUN = "VES, robot still"


def simulate(case: str, run: bool = False, scenario_dir: Path = SCENARIO_DIR, overrides=(),
             components=None, bar=None, variant: str = "", noise_floor: bool = False) -> Case:
    """The case's simulations (module docstring); ``overrides`` (:func:`parse_override`) run
    the VES scenario with those parameters (a run, whatever ``run`` says), its built-in
    components resolved by ``components``; ``variant`` picks the VES scenario
    (:func:`ves_path`); ``noise_floor`` runs it once more with the robot still. The direct
    simulation and the reference run as long as the VES run. ``bar`` (a tqdm bar, optional)
    is told each run as it begins (``set_postfix_str``) and advanced by one as it ends
    (:data:`RUNS`, then :data:`FLOOR_RUN`)."""
    _, robot = _split(case)
    inputs = case_inputs(case, scenario_dir, overrides, variant)
    data = inputs.modes
    n = data.n_modes
    params = plant.PlantParams(data.omega_rad_s, data.damping_ratio, data.phi)
    model, traj = sweep(robot)
    steps = int(round(SAMPLE_S * 2900))
    out: dict[str, object] = {}

    def t_end():
        return float(np.round(out[RUNS[0]][0][-1] / SAMPLE_S) * SAMPLE_S)

    runs = {
        RUNS[0]: lambda: _ves_poses(inputs.ves_scenario, run, overrides, components),
        RUNS[1]: lambda: direct.simulate(params, model, traj, t_end(), 1 / 2900, sample_every=steps),
        RUNS[2]: lambda: direct.simulate(params, model, traj, t_end(), 1 / 290, sample_every=29),  # every 0.1 s
        RUNS[3]: lambda: coupled.simulate(params, model, traj, t_end(), out[RUNS[1]].time, rtol=1e-9, atol=1e-12),
    }
    if noise_floor:
        runs[FLOOR_RUN] = lambda: _ves_poses(inputs.ves_scenario, True, tuple(overrides) + ROBOT_STILL, components)
    for label, fn in runs.items():
        if bar is not None:
            ran = label == FLOOR_RUN or (label == RUNS[0] and (run or overrides))
            bar.set_postfix_str(f"{case}: {label}" + (" (run)" if ran else ""))
        out[label] = fn()
        if bar is not None:
            bar.update(1)
    (_, cmd, act), d, coarse, ref = (out[r] for r in RUNS)
    floor = flange_motion(out[FLOOR_RUN][1]) if noise_floor else None
    return Case(case, n, d.time, flange_motion(cmd), flange_motion(act), d.pose - d.pose[0],
                coarse.pose - coarse.pose[0], ref.pose - ref.pose[0], floor)


def _ves_poses(scenario: Path, run: bool, overrides=(), components=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time, commanded poses, actual poses) of the VES scenario: its golden, or a run."""
    if run or overrides:
        import master
        sc = ves_scenario(scenario, overrides, components) if overrides else master.load(scenario, components)
        r = master.simulate(sc)
        cols = {n: r[n] for n in r.dtype.names}
    else:
        from master.compare import read_results

        from .regression import golden_path
        res = read_results(golden_path(scenario))
        cols = dict(res.columns, time=np.asarray(res.time))
    cmd = np.column_stack([cols[f"controller.command.pose[{i}]"] for i in range(1, 7)])
    act = np.column_stack([cols[f"actuators.platform.pose[{i}]"] for i in range(1, 7)])
    return np.asarray(cols["time"], dtype=float), cmd, act


# -- figures of merit ---------------------------------------------------------------------

def significant(peaks: np.ndarray) -> np.ndarray:
    """The coordinates whose peak exceeds 20 % of the largest of its kind."""
    out = np.zeros(6, bool)
    for kind in (slice(0, 3), slice(3, 6)):
        out[kind] = peaks[kind] > 0.2 * peaks[kind].max()
    return out


def residual_modes(time, x, after: float = MOTION_END_S, order: int = FIT_ORDER) -> list[Component]:
    """The damped sinusoids of one coordinate's residual vibration, from ``RESIDUAL_SETTLE_S``
    after ``after`` to the record's end, largest first (:func:`.damped_fit.fit`)."""
    w = time > after + RESIDUAL_SETTLE_S
    return fit(time[w], x[w], order)


def dominant(time, x, after: float = MOTION_END_S, near_hz: float | None = None) -> tuple[float, float]:
    """(frequency [Hz], damping ratio) of the residual vibration of one coordinate: its fitted
    component of largest amplitude, or with ``near_hz`` the significant one nearest that
    frequency (:func:`.damped_fit.dominant_component`)."""
    c = dominant_component(residual_modes(time, x, after), near_hz)
    if c is None:
        return math.nan, math.nan
    return c.frequency_hz, c.damping_ratio


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.asarray(x) ** 2)))


@dataclass
class Row:
    case: str
    n_modes: int
    peaks: dict          #: simulation -> (peak translation [m], peak rotation [rad])
    peak_ratio: tuple    #: worst VES/direct peak ratio (translation, rotation), significant coordinates
    correlation: tuple   #: lowest correlation (translation, rotation)
    rms_difference: tuple  #: largest RMS(VES - direct) / largest direct peak of the kind
    frequency_hz: dict
    damping: dict
    split_error: float   #: max |direct - reference| / largest direct translation peak
    sampling_error: float  #: max |direct at 1/290 - direct at 1/2900| / same
    snr: tuple | None = None   #: (over the first 15 s, over the residual) with a noise floor
    floor_rms: tuple | None = None  #: the floor's largest RMS / largest direct peak (translation, rotation)


#: The fidelity goal of a faithful emulator (README 4.3): the worst peak ratio of the
#: coordinates that count within PEAK_RATIO_GOAL, their lowest correlation at least
#: CORRELATION_GOAL, the residual vibration's frequency within FREQUENCY_GOAL and its damping
#: ratio within DAMPING_GOAL of the direct simulation's (relative errors).
PEAK_RATIO_GOAL = (0.9, 1.1)
CORRELATION_GOAL = 0.95
FREQUENCY_GOAL = 0.02
DAMPING_GOAL = 0.30


def figures(c: Case, motion_end_s: float = MOTION_END_S, peak_window_s: float = PEAK_WINDOW_S) -> Row:
    """The figures of merit of one case (module docstring); ``motion_end_s`` where the
    residual vibration begins, ``peak_window_s`` the end of the peaks' window."""
    w = c.time <= peak_window_s + 1e-9
    peaks = {k: np.abs(getattr(c, k)[w]).max(axis=0) for k in ("ves", "ves_actual", "direct", "reference")}
    sig = significant(peaks["direct"])
    ratio, corr, rms = [], [], []
    ves, dir_ = c.ves[w], c.direct[w]
    for kind in (slice(0, 3), slice(3, 6)):
        s = np.flatnonzero(sig[kind]) + kind.start
        r = peaks["ves"][s] / peaks["direct"][s]
        ratio.append(float(r[np.argmax(np.abs(np.log(r)))]))
        corr.append(float(min(np.corrcoef(ves[:, i], dir_[:, i])[0, 1] for i in s)))
        diff = np.sqrt(np.mean((ves[:, kind] - dir_[:, kind]) ** 2, axis=0))
        rms.append(float(diff.max() / peaks["direct"][kind].max()))
    j = int(np.argmax(peaks["direct"][:3]))
    freq, damp = {}, {}
    freq["direct"], damp["direct"] = dominant(c.time, c.direct[:, j], motion_end_s)
    for k in ("ves", "reference"):
        freq[k], damp[k] = dominant(c.time, getattr(c, k)[:, j], motion_end_s, near_hz=freq["direct"])
    scale = peaks["direct"][:3].max()
    snr = floor_rms = None
    if c.floor is not None:
        res = c.time > motion_end_s + RESIDUAL_SETTLE_S
        snr = (_rms(c.ves[w, j]) / _rms(c.floor[w, j]), _rms(c.ves[res, j]) / _rms(c.floor[res, j]))
        floor_rms = tuple(float(np.sqrt(np.mean(c.floor[w][:, kind] ** 2, axis=0)).max() / peaks["direct"][kind].max())
                          for kind in (slice(0, 3), slice(3, 6)))
    return Row(c.name, c.n_modes,
               {k: (float(v[:3].max()), float(v[3:].max())) for k, v in peaks.items()},
               tuple(ratio), tuple(corr), tuple(rms), freq, damp,
               float(np.abs(c.direct[:, :3] - c.reference[:, :3]).max() / scale),
               float(np.abs(c.direct_coarse[:, :3] - c.direct[::10, :3]).max() / scale), snr, floor_rms)


def figures_against(time, ves, direct, motion_end_s: float = MOTION_END_S, peak_window_s: float = PEAK_WINDOW_S,
                    case: str = "", n_modes: int = 0) -> Row:
    """:func:`figures` of a VES flange motion against a direct simulation alone (no exact
    reference nor coarse run: the split and sampling errors read 0)."""
    return figures(Case(case, n_modes, time, ves, ves, direct, direct[::10], direct), motion_end_s, peak_window_s)


def goal_errors(row: Row) -> dict[str, float]:
    """The figures the goal holds (worst peak ratio over both kinds, lowest correlation, the
    residual's relative frequency and damping errors)."""
    ratio = max(row.peak_ratio, key=lambda r: abs(math.log(r)) if r > 0 else math.inf)
    return {"peak_ratio": float(ratio), "correlation": float(min(row.correlation)),
            "frequency_error": row.frequency_hz["ves"] / row.frequency_hz["direct"] - 1.0,
            "damping_error": row.damping["ves"] / row.damping["direct"] - 1.0}


def meets_goal(row: Row) -> bool:
    """Whether the case meets the goal of a faithful emulator (:data:`PEAK_RATIO_GOAL`, ...)."""
    e = goal_errors(row)
    return bool(PEAK_RATIO_GOAL[0] <= e["peak_ratio"] <= PEAK_RATIO_GOAL[1] and e["correlation"] >= CORRELATION_GOAL
                and abs(e["frequency_error"]) <= FREQUENCY_GOAL and abs(e["damping_error"]) <= DAMPING_GOAL)


def table(rows: list[Row]) -> str:
    floor = any(r.snr is not None for r in rows)
    head = ("| case | modes | peak translation mm (VES / VES actual / direct / reference) | peak rotation mdeg "
            "(VES / direct) | peak ratio t, r | correlation t, r | RMS diff t, r | f Hz (VES / direct) | "
            "damping (VES / direct / ref.) | split | sampling |" + (" SNR 0-15 s, residual | floor RMS t, r |" if floor else ""))
    lines = [head, "|" + "---|" * (13 if floor else 11)]
    for r in rows:
        p = r.peaks
        lines.append(
            f"| {r.case} | {r.n_modes} | {1e3 * p['ves'][0]:.2f} / {1e3 * p['ves_actual'][0]:.2f} / "
            f"{1e3 * p['direct'][0]:.2f} / {1e3 * p['reference'][0]:.2f} | "
            f"{np.degrees(p['ves'][1]) * 1e3:.1f} / {np.degrees(p['direct'][1]) * 1e3:.1f} | "
            f"{r.peak_ratio[0]:.2f}, {r.peak_ratio[1]:.2f} | {r.correlation[0]:.3f}, {r.correlation[1]:.3f} | "
            f"{100 * r.rms_difference[0]:.0f} %, {100 * r.rms_difference[1]:.0f} % | "
            f"{r.frequency_hz['ves']:.3f} / {r.frequency_hz['direct']:.3f} | "
            f"{r.damping['ves']:.4f} / {r.damping['direct']:.4f} / {r.damping['reference']:.4f} | "
            f"{100 * r.split_error:.2f} % | {100 * r.sampling_error:.2f} % |"
            + ("" if not floor else " - | - |" if r.snr is None else
               f" {r.snr[0]:.1f}, {r.snr[1]:.1f} | {100 * r.floor_rms[0]:.0f} %, {100 * r.floor_rms[1]:.0f} % |"))
    return "\n".join(lines)


def plot(c: Case, out: Path, suffix: str = "") -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    written = []
    for kind, (cols, unit, scale) in {"translation": ((0, 1, 2), "mm", 1e3),
                                      "rotation": ((3, 4, 5), "mdeg", np.degrees(1) * 1e3)}.items():
        fig, axes = plt.subplots(3, 1, figsize=(7.5, 7), sharex=True, layout="constrained")
        for ax, i in zip(axes, cols):
            ax.plot(c.time, scale * c.direct[:, i], label="direct", lw=1.6)
            ax.plot(c.time, scale * c.ves[:, i], label="VES (commanded)", lw=1.0)
            ax.plot(c.time, scale * c.ves_actual[:, i], label="VES (actual)", lw=0.8, alpha=0.7)
            ax.plot(c.time, scale * c.reference[:, i], "k:", label="exact reference", lw=0.8)
            if c.floor is not None:
                ax.plot(c.time, scale * c.floor[:, i], color="0.6", label="VES, robot still (noise floor)", lw=0.6)
            ax.set_ylabel(f"{'xyz'[i % 3]} [{unit}]")
            ax.grid(True, alpha=0.3)
        axes[0].set_title(f"SRMS end effector, {c.name.replace('_', ' ')}: {kind} (report 4.3)")
        axes[0].legend(fontsize="small", ncol=2)
        axes[-1].set_xlabel("time [s]")
        path = out / f"{c.name}_{kind}{suffix}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def compare_cases(args, components=None, progress: bool = False) -> int:
    """The command (options of :func:`.srms_command.add_arguments`): check every case's
    inputs, then run the cases, writing the overlays and ``comparison.md`` into
    ``args.out``; returns the exit code. ``progress``: a progress bar on stderr over every
    run of every case, with the time left; else (unless ``args.quiet``) a line per case."""
    import master
    from master.errors import ScenarioError, VesError

    from .regression import golden_path
    names = args.cases or cases()
    try:
        overrides = tuple(parse_override(o) for o in args.overrides)
        for name in names:
            _split(name)
            inputs = case_inputs(name, args.scenarios, overrides, args.variant)
            # refused here, before anything runs: a VES scenario that does not load, a missing golden
            if overrides:
                ves_scenario(inputs.ves_scenario, overrides, components)
            elif args.run:
                master.load(inputs.ves_scenario, components)
            elif not golden_path(inputs.ves_scenario).is_file():
                raise ComparisonInputError(f"{inputs.ves_scenario}: no golden results "
                                           f"({golden_path(inputs.ves_scenario)}); give --run, or write them "
                                           f"with ves-cosim regress --update {inputs.ves_scenario}")
    except (ComparisonInputError, ValueError, ScenarioError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    if not args.quiet:
        print(f"writing to {args.out}/", file=sys.stderr)
    from tqdm import tqdm
    bar = tqdm(total=len(names) * (len(RUNS) + bool(args.noise_floor)), unit="run", file=sys.stderr, dynamic_ncols=True,
               desc="srms-compare") if progress else None
    rows, written, t0 = [], [], time.perf_counter()
    try:
        for i, name in enumerate(names):
            try:
                c = simulate(name, args.run, args.scenarios, overrides, components, bar, args.variant,
                             args.noise_floor)
            except VesError as exc:
                if bar is not None:
                    bar.close()
                print(f"error: {name}: {exc}", file=sys.stderr)
                return int(exc.exit_code)
            written += plot(c, args.out, f"_{args.variant}" if args.variant else "")
            rows.append(figures(c))
            if bar is None and not args.quiet:
                spent = time.perf_counter() - t0
                print(f"{name}: done ({i + 1} of {len(names)}, {spent:.0f} s, about "
                      f"{spent / (i + 1) * (len(names) - i - 1):.0f} s left)", file=sys.stderr)
    finally:
        if bar is not None:
            bar.close()
    text = table(rows)
    if args.variant:
        text = f"VES scenarios srms_<case>_ves_{args.variant}.toml\n\n" + text
    if overrides:
        text = ("VES scenarios run with " + ", ".join(f"{i}.{p} = {v!r}" for i, p, v in overrides)
                + "\n\n" + text)
    (args.out / "comparison.md").write_text(text + "\n")
    print(text)
    if not args.quiet:
        print(f"wrote comparison.md and {len(written)} plots to {args.out}/", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    return compare_cases(args, progress=not args.quiet and sys.stderr.isatty())


if __name__ == "__main__":
    sys.exit(main())
