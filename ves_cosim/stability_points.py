"""Points of the stability plane (mass ratio, frequency ratio, damping) for both loops:
the scenario that realises a point and the growth rate predicted for it.

**(a) The idealised 1-DOF loop** of appendix E (an ``admittance`` and a ``payload`` FMU, the
added mass's reaction sampled and held): :func:`idealised_point` is E.9's growth rate at the
sampling rate (components/stability/acceleration_feedback.py).

**(b) The full VES loop with a rigid mass on the sensor**: :func:`rigid_mass_scenario` writes
a variant of ``scenarios/admittance_msd.toml`` in which

* the emulated base is the decoupled mass-spring-damper with table 4.1's masses scaled to
  ``base_mass`` (translations ``base_mass``, rotations ``base_mass / 2`` kg m^2, table
  4.1's proportion), every coordinate of natural frequency F = f / ``frequency_ratio`` (f
  the control rate) and damping ratio ``zeta`` (or table 4.1 itself with no frequency
  ratio);
* the sensor carries no robot, only the plates: the sensor top plate (10 kg, or the whole
  mass if less) and the adapter plate making up m1 = ``mass_ratio`` x ``base_mass``, both
  uniform boxes of the mounting file's sizes, in a mounting file that the robot and the
  controller read (so the controller's gravity compensation removes their weight);
* gravity on or off in both; with gravity on the base is to be scaled so that the weight
  stays inside the sensor's Fz capacity (4450 N, components/sensor/sensor.toml), which
  :func:`rigid_mass_scenario` checks;
* the model is released from ``offset`` (default 10 mm in z, as analysis/critical_mass.py);
  ``linear`` switches quantization, the sensor's noise and saturation off and sets the
  controller's bias to the sensor's own (the co-simulation then is the linear model's
  system, up to the kinematics' curvature), and ``valve_gain`` sets both valve gains to one
  value (so a direction's linear model is exact).

:func:`full_loop_point` loads such a scenario and returns its prediction
(:func:`.stability.predict`); a sweep runs the same file and classifies its response with
:func:`components.stability.envelope.envelope_growth`.
"""
from __future__ import annotations

import math
import tempfile
from fractions import Fraction
from pathlib import Path

from components.sensor import core as sensor_core
from components.stability import acceleration_feedback as af
from components.stewart.mounting import DEFAULT_MOUNTING_FILE

from .paths import SCENARIO_DIR

__all__ = ["TOP_PLATE_KG", "FZ_CAPACITY_N", "idealised_point", "rigid_mass_scenario", "full_loop_point",
           "base_model_text", "mounting_text", "plate_split", "control_rate_hz"]

BASE = SCENARIO_DIR / "admittance_msd.toml"
TOP_PLATE_KG = 10.0           # components/stewart/mounting.toml's sensor top plate
#: The sensor's Fz capacity, N (components/sensor/sensor.toml)
FZ_CAPACITY_N = float(sensor_core.load_sensor_params().capacity[2])


def idealised_point(mass_ratio: float, frequency_ratio: float, zeta: float, sampling_hz: float = 50.0) -> float:
    """The predicted growth rate per second of the idealised loop (a) at a point."""
    return af.idealised_growth_rate(mass_ratio, frequency_ratio, zeta, sampling_hz)


def base_model_text(frequency_ratio: float, zeta: float, base_mass: float, control_hz: float) -> str:
    """The admittance file of a decoupled base (module doc): F = control_hz / frequency_ratio
    (any real numbers, numpy's too: the file holds their Python floats)."""
    frequency_ratio, zeta, base_mass, control_hz = (float(x) for x in (frequency_ratio, zeta, base_mass, control_hz))
    w = 2.0 * math.pi * control_hz / frequency_ratio
    M = [base_mass] * 3 + [base_mass / 2.0] * 3
    K = [m * w * w for m in M]
    C = [2.0 * zeta * m * w for m in M]
    return (f'description = "decoupled base: F = {control_hz / frequency_ratio:.6g} Hz, zeta = {zeta:g} in every '
            f'coordinate"\n[physical]\nM = {M}\nC = {C}\nK = {K}\n')


def mounting_text(top: float, adapter: float) -> str:
    """The built-in mounting file with the two plates' masses replaced (sizes, and so the
    uniform boxes' inertia per kg, kept)."""
    masses = {"top_plate": top, "adapter_plate": adapter}
    section, out = "", []
    for line in DEFAULT_MOUNTING_FILE.read_text(encoding="utf-8").splitlines():
        stripped = line.split("#")[0].strip()
        if stripped.startswith("[") and stripped.endswith("]"):
            section = stripped.strip("[]")
        elif stripped.startswith("mass_kg") and section in masses:
            line = f"mass_kg = {float(masses.pop(section))!r}"
        out.append(line)
    assert not masses, f"the mounting file has no mass_kg in {sorted(masses)}"
    return "\n".join(out) + "\n"


def control_rate_hz(base=None) -> float:
    """The controller's rate in the rigid-mass scenarios' base (``scenarios/admittance_msd.toml``),
    Hz: the f of their frequency ratio f/F."""
    from master.spec import ScenarioSpec
    base = ScenarioSpec.from_file(BASE) if base is None else base
    return 1.0 / float(Fraction(str(base.data["instances"]["controller"]["step"])))


def plate_split(m1: float) -> tuple[float, float]:
    """(sensor top plate, adapter plate) kg making up the mass m1 on the sensor."""
    top = min(TOP_PLATE_KG, m1)
    return top, m1 - top


def rigid_mass_scenario(mass_ratio: float, frequency_ratio: float | None = None, zeta: float | None = None, *,
                        gravity: bool = False, base_mass: float = 500.0, linear: bool = False,
                        valve_gain: float | None = None, offset=(0.0, 0.0, 0.01, 0.0, 0.0, 0.0),
                        stop: float = 8.0, folder: Path | None = None) -> Path:
    """The scenario of point (b) (module doc), written to ``folder`` (a fresh temporary
    folder by default) with its base model and mounting files; returns its path."""
    from master.spec import ScenarioSpec
    if not mass_ratio >= 0.0:
        raise ValueError(f"mass ratio must be >= 0, got {mass_ratio!r}")
    m1 = mass_ratio * base_mass
    if gravity and m1 * 9.81 > FZ_CAPACITY_N:
        raise ValueError(f"{m1:.1f} kg weighs {m1 * 9.81:.0f} N, beyond the sensor's Fz capacity of "
                         f"{FZ_CAPACITY_N:g} N: scale the base down (base_mass)")
    folder = Path(tempfile.mkdtemp(prefix="ves_point_")) if folder is None else Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    base = ScenarioSpec.from_file(BASE)
    top, adapter = plate_split(m1)
    mounting = folder / "mounting.toml"
    mounting.write_text(mounting_text(top, adapter), encoding="utf-8")
    overrides = {
        "simulation.stop": stop,
        "controller.initial.offset[1:6]": [float(v) for v in offset],
        "controller.gravity": bool(gravity),
        "controller.mounting.file": {"path": str(mounting)},
        "robot.gravity": bool(gravity), "robot.mounting.file": {"path": str(mounting)},
        "robot.top_plate.mass": float(top), "robot.adapter_plate.mass": float(adapter),
    }
    control_hz = control_rate_hz(base)
    if frequency_ratio is not None:
        model = folder / "base.toml"
        model.write_text(base_model_text(frequency_ratio, 0.0 if zeta is None else zeta, base_mass, control_hz),
                         encoding="utf-8")
        overrides["controller.admittance.file"] = {"path": str(model)}
    if linear:
        overrides.update({"actuators.quantize.transducer": False, "actuators.quantize.da": False,
                          "actuators.quantize.command": False, "sensor.noise.enabled": False,
                          "sensor.quantize": False, "sensor.saturate": False, "controller.round_commands": False,
                          "controller.calibration.file": None,
                          "controller.calibration.bias[1:6]": [float(v) for v in
                                                               sensor_core.bias_counts(sensor_core.load_sensor_params())]})
    if valve_gain is not None:
        overrides.update({"actuators.valve.gain_extend": float(valve_gain),
                          "actuators.valve.gain_retract": float(valve_gain)})
    label = f"m{mass_ratio:.4g}" + ("" if frequency_ratio is None else f"_f{frequency_ratio:.4g}_z{zeta:.3g}")
    name = f"rigid_mass_{label}{'_g' if gravity else ''}"
    return base.with_overrides(overrides, name=name).write(folder / f"{name}.toml")


def full_loop_point(mass_ratio: float, frequency_ratio: float | None = None, zeta: float | None = None, *,
                    gravity: bool = False, base_mass: float = 500.0, **kw):
    """The prediction (:class:`.stability.Prediction`) for point (b); its ``verdict``'s
    ``growth_per_s`` is the predicted growth rate."""
    import master

    from .stability import predict
    path = rigid_mass_scenario(mass_ratio, frequency_ratio, zeta, gravity=gravity, base_mass=base_mass, **kw)
    return predict(master.load(path))
