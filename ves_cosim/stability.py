"""Will this emulation be stable? The linear model of the whole VES loop
(:mod:`components.stability.ves_loop`) built from a scenario, and its verdict.

**What is predicted.** A scenario whose controller runs in admittance mode closes the loop
controller -> actuators (leg commands) -> robot (platform pose, twist, twist derivative)
-> sensor (wrench) -> controller (A/D counts). Its instances' parameters become the
components' own parameter objects exactly as the FMU adapters build them
(:func:`component_parameters`, the one place that reads scenario values), and the loop is
linearised about rest at the home pose with quantization and noise off, the robot frozen
at instants of its planned motion (``SAMPLES`` over the run; the worst instant is the one
of largest growth rate). The valve's gain switches with the sign of its current (17.4 and
11.3 1/s at Kp 8500); about rest a leg's oscillation swings its current both ways, and the
describing function of that switching is the mean of the two gains
(:data:`components.stability.leg_loop.SWITCHING`): the verdict is the least stable Floquet
mode's growth rate per second with the switching valve (> 0: unstable) and its frequency.
Each gain held alone, as in a leg moving one way for long, is analysed beside it and
printed; where one of those grows and the verdict does not, the prediction says so
(:attr:`Prediction.held_unstable`: a long one-way motion may grow while it lasts). The
margin is the critical payload scale of the verdict's loop: the factor on
the mass properties of everything above the load cells (robot and plates) at which the
loop loses stability, with the mass ratio it corresponds to along that payload's inertia
(scale x max |eig(M^-1 M1)|, E.20's ratio: M the emulated base's mass, M1 the payload's
spatial inertia about the {P} origin as the admittance gets it back through the measured
wrench, less what the compensations add back; with ``compensate.robot`` against the
augmented modal mass).

**Exit codes** (``ves-cosim stability``): 0 stable (or not applicable: no controller in
admittance mode, nothing is emulated, said so), 6 unstable, 7 cannot predict: the loop
has a part the model cannot linearise (an FMU from a file in one of the loop's roles, an
actuators step other than the servo tick, a Gauss-Seidel schedule, a loop wired other
than element by element, ...), the message names it.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

# The loop's model, the robot's and the sensor's parameters and the thread limits are
# imported where a loop is predicted: a scenario without a controller in admittance mode,
# "not applicable", needs none of them (``run`` asks before every run).
from components.actuators.core import ActuatorParams
from components.controller.core import ControllerParams

from .parameters import component_parameters, instance_parameters  # noqa: F401 (component_parameters re-exported)

if TYPE_CHECKING:
    from components.stability.ves_loop import LoopModel, LoopParameters

__all__ = ["EXIT_UNSTABLE", "EXIT_CANNOT_PREDICT", "SAMPLES", "CannotPredict", "Prediction", "DirectionResult",
           "component_parameters", "loop_parameters", "predict", "predict_loop"]

EXIT_UNSTABLE = 6
EXIT_CANNOT_PREDICT = 7
#: Instants of the robot's planned motion at which the loop is linearised.
SAMPLES = 9
#: E.20's ratio below which nothing counts as fed back (rounding of compensated inertias)
NOTHING_FED_BACK = 1e-9


class CannotPredict(Exception):
    """The loop cannot be linearised; the message says why."""


class _NotApplicable(Exception):
    pass


def _source(scenario, instance: str, variable: str):
    for con in scenario.connections:
        if con.target.instance == instance and con.target.variable == variable:
            return con.source
    return None


def _role(scenario, name: str, params, want: type, role: str) -> None:
    """``name`` must be a built-in component whose typed parameters are ``want``."""
    inst = scenario.instances[name]
    if params is None:
        raise CannotPredict(f"instance '{name}' ({role}) is an FMU from a file ({inst.fmu.path}): "
                            "its physics cannot be linearised")
    if not isinstance(params, want):
        raise CannotPredict(f"instance '{name}' ({role}) is a '{inst.component}' component, whose parameters "
                            f"are {type(params).__name__}, not {want.__name__}")


def _wired(scenario, target: str, target_var: str, source_var: str, n: int) -> str:
    """The instance whose ``source_var[i]`` drives ``target.target_var[i]`` for i = 1..n
    (element by element; anything else cannot be predicted)."""
    src = None
    for i in range(1, n + 1):
        s = _source(scenario, target, f"{target_var}[{i}]")
        if s is None:
            raise CannotPredict(f"{target}.{target_var}[{i}] is not connected: the loop is not closed "
                                "the way the model assumes")
        if s.variable != f"{source_var}[{i}]" or (src is not None and s.instance != src):
            raise CannotPredict(f"{target}.{target_var}[{i}] is driven by {s}, not by "
                                f"<one instance>.{source_var}[{i}]: the model assumes the loop wired element by element")
        src = s.instance
    return src


def _consumer(scenario, source: str, source_var: str, target_var: str, n: int) -> str:
    targets = set()
    for i in range(1, n + 1):
        found = [c.target.instance for c in scenario.connections
                 if c.source.instance == source and c.source.variable == f"{source_var}[{i}]"
                 and c.target.variable == f"{target_var}[{i}]"]
        if len(found) != 1:
            raise CannotPredict(f"{source}.{source_var}[{i}] drives {len(found)} {target_var}[{i}] inputs; "
                                "the model needs exactly one")
        targets.update(found)
    if len(targets) != 1:
        raise CannotPredict(f"{source}.{source_var} is split over several instances")
    return targets.pop()


def loop_parameters(scenario) -> tuple[LoopParameters, dict]:
    """The loop's parameter objects and instance names of a loaded scenario.

    Raises
    ------
    CannotPredict
        With the reason.
    """
    try:
        typed = {n: instance_parameters(scenario, n) for n in scenario.instances}
    except (ValueError, TypeError, KeyError, OSError) as exc:
        from components.stability.ves_loop import NotLinearisable
        if isinstance(exc, NotLinearisable):
            raise CannotPredict(str(exc)) from exc
        # the FMU refuses such values at initialization with its own message; the prediction
        # only says it could not build the loop
        raise CannotPredict(f"the loop's parameters cannot be built: {exc}") from exc
    controllers = [n for n, p in typed.items() if isinstance(p, ControllerParams) and p.mode == "admittance"]
    if not controllers:
        raise _NotApplicable("no controller in admittance mode: the scenario emulates nothing")
    from components.robot.core import RobotParams
    from components.sensor.core import SensorParams
    from components.stability.ves_loop import LoopParameters
    if len(controllers) > 1:
        raise CannotPredict(f"{len(controllers)} controllers in admittance mode ({', '.join(controllers)}); "
                            "the model has one loop")
    c = controllers[0]
    if scenario.algorithm != "jacobi":
        raise CannotPredict(f"the {scenario.algorithm} schedule: the model has the Jacobi exchange's delays")
    act = _consumer(scenario, c, "leg.command", "leg.command", 6)
    _role(scenario, act, typed[act], ActuatorParams, "the actuators")
    robot = _consumer(scenario, act, "platform.acceleration", "base.acceleration", 6)
    _role(scenario, robot, typed[robot], RobotParams, "the robot on the sensor")
    for var, inp in (("platform.pose", "base.pose"), ("platform.velocity", "base.velocity")):
        if _wired(scenario, robot, inp, var, 6) != act:
            raise CannotPredict(f"{robot}.{inp} does not come from the actuators '{act}'")
    sensor = _consumer(scenario, robot, "wrench.sensor", "wrench", 6)
    _role(scenario, sensor, typed[sensor], SensorParams, "the force sensor")
    if _wired(scenario, c, "adc", "adc", 6) != sensor:
        raise CannotPredict(f"{c}.adc does not come from the sensor '{sensor}'")
    names = {"controller": c, "actuators": act, "robot": robot, "sensor": sensor}
    insts = {k: scenario.instances[v] for k, v in names.items()}
    actuators = typed[act]
    servo = actuators.servo
    tick = servo.sample_period_s
    ticks = {}
    for role, inst in insts.items():
        d = float(inst.step) / tick
        if abs(d - round(d)) > 1e-9 * d or round(d) < 1:
            raise CannotPredict(f"instance '{names[role]}' steps every {inst.step} s, not a whole number of "
                                f"servo ticks ({tick:g} s)")
        ticks[role] = int(round(d))
    if ticks["actuators"] != 1:
        raise CannotPredict(f"the actuators '{act}' step {ticks['actuators']} servo ticks at once; the model "
                            "has the legs read their command every tick")
    params = LoopParameters(
        servo=servo, geometry=actuators.geometry, controller=typed[c], sensor=typed[sensor], robot=typed[robot],
        controller_ticks=ticks["controller"], robot_ticks=ticks["robot"], sensor_ticks=ticks["sensor"])
    return params, names


@dataclass(frozen=True)
class DirectionResult:
    """The least stable mode with one valve gain analysed (:data:`ANALYSES`: the switching
    valve's, or one held alone), at the worst instant."""

    direction: str
    gain_per_s: float
    growth_per_s: float
    frequency_hz: float
    multiplier: float        #: |multiplier| per period


@dataclass(frozen=True)
class Prediction:
    """The verdict on one scenario (:func:`predict`)."""

    status: str                               #: "stable", "unstable", "cannot predict", "not applicable"
    reason: str = ""
    instances: dict = field(default_factory=dict)
    directions: tuple = ()                    #: DirectionResult per valve gain analysed, at the worst instant
    worst_time_s: float | None = None
    critical_scale: float | None = None
    mass_ratio: float | None = None           #: E.20's ratio of the payload now
    period_s: float | None = None
    wall_s: float = 0.0
    #: with the lead adapted: (extend, retract) lead gains at the identifier's convergence, 1/s
    adapted_gains: tuple | None = None
    adapt_tuning: float | None = None

    @property
    def verdict(self) -> DirectionResult | None:
        """The switching valve's least stable mode: what the status says."""
        from components.stability.leg_loop import SWITCHING
        return next((d for d in self.directions if d.direction == SWITCHING), None)

    @property
    def held(self) -> DirectionResult | None:
        """The worse of the two gains held alone (a leg moving one way for long)."""
        from components.stability.leg_loop import DIRECTIONS
        held = [d for d in self.directions if d.direction in DIRECTIONS]
        return max(held, key=lambda d: d.growth_per_s) if held else None

    @property
    def held_unstable(self) -> bool:
        """Stable with the switching valve but growing with one gain held: a run whose legs
        move one way for long may grow while they do."""
        return self.status == "stable" and self.held is not None and self.held.growth_per_s > 0.0

    @property
    def exit_code(self) -> int:
        return {"unstable": EXIT_UNSTABLE, "cannot predict": EXIT_CANNOT_PREDICT}.get(self.status, 0)

    @property
    def fed_back(self) -> bool:
        """Whether any of the payload's inertia reaches the admittance through the measured
        wrench (not when the compensations add all of it back)."""
        return self.mass_ratio is not None and self.mass_ratio > NOTHING_FED_BACK

    @property
    def critical_mass_ratio(self) -> float | None:
        if self.critical_scale is None or not self.fed_back or math.isinf(self.critical_scale):
            return None
        return self.critical_scale * self.mass_ratio

    def lines(self) -> list[str]:
        if self.status in ("cannot predict", "not applicable"):
            return [f"{self.status}: {self.reason}"]
        i = self.instances
        out = [f"loop: controller '{i['controller']}' -> actuators '{i['actuators']}' -> robot '{i['robot']}' "
               f"-> sensor '{i['sensor']}'; linearised at rest at home, quantization off, period "
               f"{self.period_s * 1e3:.4g} ms"]
        from components.stability.leg_loop import SWITCHING
        for d in self.directions:
            label = "switching" if d.direction == SWITCHING else f"{d.direction} held"
            out.append(f"  valve gain {label:14s} (K_L {d.gain_per_s:.3g} 1/s): least stable mode "
                       f"{d.frequency_hz:.3g} Hz, growth {d.growth_per_s:+.3g} 1/s "
                       f"(|multiplier| {d.multiplier:.5f} per period)")
        if self.adapted_gains is not None:
            out.append(f"  lead adapted (compensate.lead.adapt): analysed where its identification converges, "
                       f"lead gains {self.adapted_gains[0]:.3g} / {self.adapted_gains[1]:.3g} 1/s extending / "
                       f"retracting (the legs' own gains read through the lead's model, times the tuning "
                       f"{self.adapt_tuning:.3g}; the estimate and the prediction at their mean); before it "
                       f"converges they are the leg model's")
        if self.worst_time_s is not None:
            out.append(f"  worst instant of the robot's motion: t = {self.worst_time_s:.3g} s")
        if self.critical_scale is not None:
            scale = "beyond 10^4" if math.isinf(self.critical_scale) else f"{self.critical_scale:.3g}"
            if self.critical_mass_ratio is not None:
                ratio = (f"; critical mass ratio {self.critical_mass_ratio:.3g} along the payload's inertia, "
                         f"now {self.mass_ratio:.3g}")
            elif not self.fed_back:
                ratio = "; none of its inertia is fed back (the compensations add it back)"
            else:
                ratio = ""
            out.append(f"  margin: stable up to {scale} x the payload's mass properties (robot and plates){ratio}")
        w = self.verdict
        out.append(f"verdict: {self.status.upper()} (switching valve: growth {w.growth_per_s:+.3g} 1/s at "
                   f"{w.frequency_hz:.3g} Hz)")
        if self.held_unstable:
            h = self.held
            out.append(f"  caution: with the valves held at the {h.direction} gain the loop grows at "
                       f"{h.growth_per_s:+.3g} 1/s ({h.frequency_hz:.3g} Hz): a motion that moves the legs "
                       "one way for long may grow while it lasts")
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())

    def as_dict(self) -> dict:
        """For the run manifest."""
        w, h = self.verdict, self.held
        return {"status": self.status, "reason": self.reason,
                "growth_per_s": None if w is None else w.growth_per_s,
                "frequency_hz": None if w is None else w.frequency_hz,
                "held_growth_per_s": None if h is None else h.growth_per_s,
                "held_direction": None if h is None else h.direction,
                "worst_time_s": self.worst_time_s, "critical_scale": self.critical_scale,
                "critical_mass_ratio": self.critical_mass_ratio}


def _instants(params: LoopParameters, start: float, stop: float, samples: int) -> list[float]:
    """The instants of the robot's motion to linearise at: ``samples`` over the run, each
    robot state (joint angles, rates, accelerations) once (a robot holding still, or the
    rest of a run after the motion, is one state)."""
    from components.manipulator.trajectory import evaluate_floats
    out, seen = [], []
    for t in np.linspace(start, stop, max(1, samples)):
        state = evaluate_floats(params.robot.trajectory, float(t))
        if state not in seen:
            seen.append(state)
            out.append(float(t))
    return out


def _mass_ratio(model: LoopModel, terms: dict, t: float) -> float:
    """max |eig| of E.20's ratio for the inertia fed back (:meth:`LoopModel.fed_back_inertia`):
    M^-1 M1 for a physical model, A^-1 Phi^T M1 Phi for modes (A the modal mass, I unless
    the robot is carried in it)."""
    M1 = model.fed_back_inertia(terms)
    a = model.params.controller.admittance
    if a.form == "physical":
        lam = np.linalg.eigvals(np.linalg.solve(a.model.M, M1))
    else:
        A = model.modal_mass(t)
        R = a.Phi.T @ M1 @ a.Phi
        lam = np.linalg.eigvals(R if A is None else np.linalg.solve(A, R))
    return float(np.max(np.abs(lam)))


def predict_loop(params: LoopParameters, start: float = 0.0, stop: float = 0.0, samples: int = SAMPLES,
                 instances: dict | None = None) -> Prediction:
    """The verdict for a loop's parameter objects over the robot's motion in [start, stop]."""
    # dense eigenvalue problems of ~150 states: BLAS threads only hand work back and forth
    from threadpoolctl import threadpool_limits
    with threadpool_limits(1):
        return _predict_loop(params, start, stop, samples, instances)


def _predict_loop(params, start, stop, samples, instances) -> Prediction:
    from components.stability.leg_loop import ANALYSES, SWITCHING, loop_gain_per_s
    from components.stability.ves_loop import LoopModel, analysed_lead
    t0 = time.perf_counter()
    model = LoopModel(params)
    times = _instants(params, start, stop, samples)
    # the motion is searched with the verdict's (switching) valve; the held gains are
    # analysed at the instant it finds
    worst_t, worst_terms, worst_loop = None, None, None
    for t in times:
        terms = model.payload_terms(t)
        loop = model.loop(SWITCHING, t, terms=terms)
        if worst_loop is None or loop.growth_rate() > worst_loop.growth_rate():
            worst_t, worst_terms, worst_loop = t, terms, loop
    loops = {d: worst_loop if d == SWITCHING else model.loop(d, worst_t, terms=worst_terms) for d in ANALYSES}
    results = []
    for d in ANALYSES:
        mode = loops[d].least_stable()
        results.append(DirectionResult(d, loop_gain_per_s(params.servo, d), mode.growth_per_s, mode.frequency_hz,
                                       abs(mode.multiplier)))
    w = next(r for r in results if r.direction == SWITCHING)
    scale = model.critical_scale(SWITCHING, worst_t, rel_tol=1e-2, terms=worst_terms,
                                 at_one=worst_loop.spectral_radius())
    ratio = _mass_ratio(model, worst_terms, worst_t)
    status = "unstable" if w.growth_per_s > 0.0 else "stable"
    identify = params.controller.identify
    adapted = None
    if identify is not None:
        lead = analysed_lead(params.controller, params.servo)
        adapted = (lead.gain_extend_per_s, lead.gain_retract_per_s)
    return Prediction(status, "", instances or {}, tuple(results), worst_t if len(times) > 1 else None,
                      scale, ratio, params.period_ticks * params.tick_s, time.perf_counter() - t0,
                      adapted, None if identify is None else identify.tuning)


def predict(scenario, samples: int = SAMPLES) -> Prediction:
    """The verdict on a loaded scenario (module doc); never raises for a loop it cannot
    linearise: the prediction says "cannot predict" and why."""
    t0 = time.perf_counter()
    try:
        params, names = loop_parameters(scenario)
    except _NotApplicable as exc:
        return Prediction("not applicable", str(exc), wall_s=time.perf_counter() - t0)
    except CannotPredict as exc:
        return Prediction("cannot predict", str(exc), wall_s=time.perf_counter() - t0)
    from components.stability.ves_loop import NotLinearisable
    try:
        p = predict_loop(params, float(scenario.start), float(scenario.stop), samples, names)
    except (NotLinearisable, ValueError, np.linalg.LinAlgError) as exc:
        return Prediction("cannot predict", str(exc), wall_s=time.perf_counter() - t0)
    return Prediction(**{**p.__dict__, "wall_s": time.perf_counter() - t0})
