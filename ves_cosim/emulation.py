"""Which modes of a structure the VES can emulate under a robot, and whether it stays
stable doing so (report appendix E), read from a scenario.

**The rule.** A mode is emulated if the platform can reproduce it and the sampled loop can
hold it:

1. its frequency is at most the legs' bandwidth (:func:`leg_bandwidth_hz`: the slower,
   retracting, -3 dB bandwidth of the scenario's own leg loops, their Kp and filters,
   computed from the linear leg model of ``components/stability/leg_loop.py``, which
   ``analysis/leg_bandwidth.py`` measures on the nonlinear servo: 1.91 Hz at Kp 8500 with
   filter 1; a mode above it is attenuated and lagged by the legs, not emulated);
2. its frequency is at most the control rate over :data:`SAMPLING_RATIO` (appendix E: the
   sampled added-mass loop approaches its continuous stability limit, E.14, only for
   fast sampling; at f/F = 25 the critical mass ratio is 1.08, README);
3. appendix E's N-DOF condition (E.20) holds for the modes kept: every eigenvalue of
   ``R = Phi^T M1 Phi`` is at most 1, with M1 the spatial inertia about the flange of what
   the admittance gets fed back through the measured wrench: the robot unless the
   controller compensates it (``compensate.robot``), plus the plates above the load cells
   unless it compensates them (``compensate.plates``), at the worst configuration of the
   robot's motion; while it fails, the highest mode is dropped (:func:`rule_modes`). With
   many modes the end effector's small rotary inertia (large rotational mode shapes)
   breaks it.

A compensated body is not fed back: the controller adds its inertial wrench under the
estimated felt acceleration back and (the robot) carries it in the admittance's augmented
modal mass, where it is implicit (components/controller/emulation.py), so it leaves M1.
With both compensated M1 is empty and E.20 holds for any modes; rules 1 and 2 still limit
them (the platform must reproduce the motion; the loaded modes are no faster than the
structure's, adding mass lowers every frequency). E.20 then says nothing about what the
compensations leave, the estimate's error times the inertia, which the rule assumes small.

E.20 is the bare zero-order-hold limit; the full VES loop low-passes the fed-back
acceleration and stays stable somewhat beyond it (README: a critical mass ratio of 1.5
against E.14's 1 for table 4.1), so the rule is on the safe side. The linear model of the
whole loop (:mod:`.stability`, ``ves-cosim stability``) gives the verdict and the margin;
its verdict is printed beside this rule's, which keeps selecting the modes.

The same modes must then be used by the direct simulation it is compared with.
:func:`verdict` evaluates the rule for an :class:`EmulationCase` (a structure and the modes
asked of it, a robot and its motion, the control rate, the legs' bandwidth);
:func:`scenario_cases` finds the cases of a scenario through its components' typed
parameters (a controller in admittance mode that emulates a structure, the robot and the
actuators connected to it), and the application warns before a run that violates E.20
(refusing belongs to the stability check, ``run --strict``). A scenario may ask for the
rule's modes (``modal.modes = -1``); :func:`settle_rule_modes` writes them into the
specification before the run (``ves-cosim`` does, through its component resolver).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from components.actuators.core import ActuatorParams
from components.controller.core import ControllerParams
from components.controller.emulation import plates_rigid_body
from components.manipulator.model import RobotModel, mass_properties
from components.modal.structure import RULE_MODES, ModalSelection  # noqa: F401 (RULE_MODES: part of the API)
from components.rigid_body import spatial_inertia
from components.stewart.mounting import Mounting, load_mounting
from components.stewart.servo_params import ServoParams

from .parameters import instance_parameters

if TYPE_CHECKING:
    from components.manipulator.trajectory import JointTrajectory

# The robot's parameters, its trajectories and the leg loops' linear model are imported
# where a controller emulates a structure: the rule is checked at every load of a scenario
# with built-in components, most of which emulate nothing.

#: Samples per period of a mode the sampled loop needs (appendix E; README: f/F = 25).
SAMPLING_RATIO = 25.0
#: Configurations of the motion the E.20 check samples.
SAMPLES = 101


@lru_cache(maxsize=32)
def leg_bandwidth_hz(servo: ServoParams) -> float:
    """The legs' bandwidth the rule takes: the lower of the extending and retracting -3 dB
    frequencies of the linear leg loop of ``servo`` (its Kp, valve gains and filters)."""
    from components.stability.leg_loop import DIRECTIONS, bandwidth_hz, leg_loop
    return min(bandwidth_hz(leg_loop(servo, d)) for d in DIRECTIONS)


def frequency_limit_hz(control_rate_hz: float, leg_bandwidth: float) -> float:
    """Rules 1 and 2: the legs' bandwidth and the control rate over :data:`SAMPLING_RATIO`."""
    return min(float(leg_bandwidth), control_rate_hz / SAMPLING_RATIO)


@dataclass(frozen=True)
class EmulationCase:
    """What the rule needs: the structure and the modes asked of it, the robot and its motion
    over [0, ``t_end_s``], the control rate, the legs' servo, and what the controller feeds
    back through the measured wrench (each False when it compensates that body)."""

    structure: ModalSelection
    robot_model: RobotModel
    trajectory: JointTrajectory
    t_end_s: float
    control_rate_hz: float
    servo: ServoParams
    mounting: Mounting | None = None
    plates_fed_back: bool = True
    robot_fed_back: bool = True

    @property
    def frequency_limit_hz(self) -> float:
        return frequency_limit_hz(self.control_rate_hz, leg_bandwidth_hz(self.servo))


@dataclass(frozen=True)
class Verdict:
    """The rule's outcome for one case."""

    modal_file: str
    n_modes_file: int
    frequency_limit_hz: float     #: min(leg bandwidth, control rate / sampling ratio)
    n_modes: int                  #: modes the rule keeps
    frequencies_hz: tuple         #: of the modes kept
    max_eigenvalue: float         #: largest eigenvalue of Phi^T M1 Phi over the motion (E.20)
    worst_time_s: float
    plates_included: bool         #: the plates are in M1 (not compensated)
    robot_included: bool = True   #: the robot is in M1 (not compensated)
    leg_bandwidth_hz: float = float("nan")   #: rule 1's part of the limit

    @property
    def fed_back(self) -> str:
        """What M1 holds."""
        parts = [name for name, on in (("robot", self.robot_included), ("plates", self.plates_included)) if on]
        return " + ".join(parts) if parts else "nothing: robot and plates compensated"

    @property
    def stable(self) -> bool:
        return self.max_eigenvalue <= 1.0

    @property
    def follows_rule(self) -> bool:
        """Every mode kept is within the frequency limit and E.20 holds."""
        return self.stable and max(self.frequencies_hz) <= self.frequency_limit_hz

    def __str__(self) -> str:
        return (f"{self.n_modes} of {self.n_modes_file} modes at or below {self.frequency_limit_hz:.3g} Hz "
                f"(legs' bandwidth {self.leg_bandwidth_hz:.3g} Hz; "
                f"{', '.join(f'{f:.3g}' for f in self.frequencies_hz)} Hz); E.20: max eig(Phi^T M1 Phi) = "
                f"{self.max_eigenvalue:.3g} at t = {self.worst_time_s:.3g} s "
                f"({self.fed_back}) -> "
                + ("stable" if self.stable else "UNSTABLE (an eigenvalue above 1)"))


def verdict(case: EmulationCase, modes: int | None = None, max_frequency_hz: float | None = None) -> Verdict:
    """The rule (module docstring) for ``case``: E.20 for the modes ``case.structure`` asks
    for, or, given ``modes`` and ``max_frequency_hz``, for those (``max_frequency_hz`` None:
    the rule's frequency limit), with M1 of what the controller feeds back."""
    from components.manipulator import trajectory as tr
    source = case.structure.source
    data = source.load()
    limit = case.frequency_limit_hz
    if modes is None and not case.structure.asks_for_the_rule:
        modes, max_frequency_hz = case.structure.modes, case.structure.max_frequency_hz
    kept = source.selected(modes or 0, limit if max_frequency_hz is None else max_frequency_hz)
    phi = kept.phi
    mounting = case.mounting or load_mounting()
    plate_M = np.zeros((6, 6))
    if case.plates_fed_back:
        mass, com_P, inertia = plates_rigid_body(mounting)
        plate_M = spatial_inertia(mass, com_P - mounting.flange_origin_P, inertia)
    worst, worst_t = -np.inf, 0.0
    for t in np.linspace(0.0, case.t_end_s, SAMPLES):
        q, _, _ = tr.evaluate(case.trajectory, float(t))
        robot_M = spatial_inertia(*mass_properties(case.robot_model, q)) if case.robot_fed_back else 0.0
        R = phi.T @ (robot_M + plate_M) @ phi
        lam = float(np.max(np.linalg.eigvalsh(0.5 * (R + R.T))))
        if lam > worst:
            worst, worst_t = lam, float(t)
    return Verdict(str(source.path), data.n_modes, limit, kept.n_modes, tuple(map(float, kept.frequencies_hz)),
                   worst, worst_t, case.plates_fed_back, case.robot_fed_back, leg_bandwidth_hz(case.servo))


def rule_modes(case: EmulationCase) -> Verdict:
    """The modes the rule keeps: those within the frequency limit, then fewer from the top
    while E.20 fails (at least one is kept; its verdict then says it fails)."""
    v = verdict(case, modes=0, max_frequency_hz=None)
    while not v.stable and v.n_modes > 1:
        v = verdict(case, modes=v.n_modes - 1, max_frequency_hz=0.0)
    return v


def _connected(scenario, name: str) -> list[str]:
    """The instances connected to ``name`` either way, in the scenario's order."""
    ends = {(c.source.instance, c.target.instance) for c in scenario.connections}
    return [other for other in scenario.instances
            if other != name and ((other, name) in ends or (name, other) in ends)]


def scenario_cases(scenario, typed: dict | None = None) -> dict[str, EmulationCase]:
    """Per controller instance that emulates a structure in admittance mode, with a robot
    connected to it: the rule's case, read through the components' typed parameters. The
    legs' servo is the connected actuators' (their Kp and filters), or, with another tool's
    actuators, the default leg loops of the controller's geometry (Kp 8500). ``typed``: the
    instances' typed parameters when already built (by name)."""
    if typed is None:
        typed = {name: instance_parameters(scenario, name) for name in scenario.instances}
    out = {}
    for name, params in typed.items():
        if not (isinstance(params, ControllerParams) and params.mode == "admittance" and params.emulated):
            continue
        from components.robot.core import RobotParams
        near = [typed[other] for other in _connected(scenario, name)]
        robot = next((p for p in near if isinstance(p, RobotParams)), None)
        if robot is None:
            continue
        actuators = next((p for p in near if isinstance(p, ActuatorParams)), None)
        servo = actuators.servo if actuators else ServoParams.from_geometry(params.geometry)
        out[name] = EmulationCase(
            params.emulated, robot.model, robot.trajectory, float(scenario.stop - scenario.start),
            1.0 / params.period_s, servo, params.gravity.mounting,
            plates_fed_back=not params.compensate_plates, robot_fed_back=not params.compensate_robot)
    return out


def scenario_verdicts(scenario, typed: dict | None = None) -> dict[str, Verdict]:
    """Per emulating controller (:func:`scenario_cases`): the rule's verdict for the modes it
    asks for (the rule's own when ``modal.modes`` is -1)."""
    return {name: rule_modes(case) if case.structure.asks_for_the_rule else verdict(case)
            for name, case in scenario_cases(scenario, typed).items()}


def rule_overrides(scenario, typed: dict | None = None) -> dict[str, object]:
    """The specification overrides that settle every ``modal.modes = -1`` (the rule's modes)
    of the scenario's emulating controllers: their kept modes, no frequency limit."""
    out = {}
    for name, case in scenario_cases(scenario, typed).items():
        if case.structure.asks_for_the_rule:
            v = rule_modes(case)
            out[f"{name}.modal.modes"] = v.n_modes
            out[f"{name}.modal.max_frequency"] = 0.0
    return out
