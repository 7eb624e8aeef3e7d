"""The limits of the VES safety checks (report appendix C, "Safety Checks") that the
geometry file does not hold, derived from the leg loops' numbers in one place
(:func:`derive_limits`); the checks themselves are :mod:`.safety`'s.

Where the limits come from (report 2.4 and eq (2.7a), DESIGN section 7)
-------------------------------------------------------------------------
* D/A: word = clip(trunc(U / 256), +-32767) at 10 V / 2^15 per digit, so it
  saturates at +-10 V; servo amplifier 4 mA/V, so the valve current saturates at
  +-40 mA.
* Valve/actuator gain K = 1.18 in/s/mA extending, 0.77 in/s/mA retracting (report
  2.4 after eq (2.17)): saturated leg speeds 1.18 * 0.0254 * 40 = 1.199 m/s
  extending and 0.77 * 0.0254 * 40 = 0.782 m/s retracting.
* Velocity limit = 0.782 m/s, the retraction saturation speed, in both directions:
  a command whose legs move faster than the slower saturated direction cannot be
  followed when that leg retracts, and a symmetric limit keeps symmetric motions
  (sines) followable both ways. The report's 4.2.1 tests stay below it: the z
  sine (0.2 m, 0.5 Hz) drives legs at up to 0.52 m/s, the alpha sine (20 deg,
  0.5 Hz) at up to 0.52 m/s.
* Position-error limit: the PD output U = Kp E saturates the D/A when
  E = 32767 * 256 / Kp = 986.9 counts at the report's Kp = 8500, i.e. 986.9 /
  363.6 in = 68.9 mm. Beyond it the loop is saturated: the leg already moves at its
  saturation speed and a larger error can no longer be corrected faster. We trip
  at 2 x that error (137.9 mm), because one saturation error is reached in normal
  following: a leg retracting steadily at the 0.78 m/s speed limit (its saturation
  speed) lags by exactly the saturation error (loop gain Kp/256 x 3.05e-4 V x
  4 mA/V x K x 363.6 counts/in = 11.4 1/s retracting, 17.4 1/s extending), the
  check sees one period's move more (8 mm; the compared command changed at t_n),
  and a 3rd-order 30 rad/s Butterworth on the command path (filters 2-3, if
  placed there) adds 0.067 s of lag (52 mm at 0.78 m/s): 129 mm in all. An error
  beyond twice the saturation error means the leg is not following.
* Flow limit (assumption; the report gives neither bore nor valve rating):
  piston area of a 2.0 in bore, 2.027e-3 m^2; rated flow = the flow the valve
  passes at its rated 40 mA when extending (eq (2.14)-(2.15) without the
  load-pressure term: Q = A_e K i = A_e * 1.199 m/s = 2.43e-3 m^3/s) times 1.1.
  The 10 % covers the measured speed's quantisation (one count per 0.01 s period
  is 0.007 m/s, 0.6 % of 1.199 m/s) and the linearisation of eq (2.12). With these
  numbers the check trips when a measured leg moves faster than 1.32 m/s: faster
  than the valve can drive it (a transducer glitch, a lost pressure, a falling
  leg). The area cancels in that speed; it is kept so that a user with the real
  bore and valve rating can enter both.
* Actuator limits: the geometry file's end stops less a 10 mm margin
  (assumption): when the controller holds a moving leg, a 3rd-order 30 rad/s
  Butterworth on the command overshoots by 4.6 mm per m/s of leg speed (3.6 mm at
  the 0.78 m/s speed limit; 2nd + 2 x 3rd order in series, 7.6 mm per m/s),
  plus half a count of rounding (0.035 mm); 10 mm leaves room over those.
* Motion, joint and collision limits are the geometry file's numbers (report C:
  +-0.305 m, +-30 deg). A floating-point allowance of 1e-9 m / 1e-9 rad lets a
  command exactly at the workspace edge pass (1.0 + 0.305 - 1.0 is
  0.30500000000000005 in binary).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..stewart.servo_params import ServoParams
from ..units import INCH_M

__all__ = [
    "ACTUATOR_MARGIN_M",
    "FLOW_MARGIN",
    "PISTON_BORE_M",
    "POSITION_ERROR_MULTIPLE",
    "SafetyLimits",
    "derive_limits",
    "saturation_error_counts",
    "saturation_speeds_m_s",
]

#: The position-error check trips beyond this multiple of the D/A saturation error
#: (assumption: 2 x, 137.9 mm at Kp 8500; module doc).
POSITION_ERROR_MULTIPLE = 2.0
#: assumption: 2.0 in bore (the report gives no actuator dimensions).
PISTON_BORE_M = 2.0 * INCH_M
#: assumption: the valve's rated flow is 1.1 x the flow at saturated current extending.
FLOW_MARGIN = 1.1
#: assumption: 10 mm stand-off from the end stops (module doc).
ACTUATOR_MARGIN_M = 0.010



def saturation_error_counts(servo: ServoParams) -> float:
    """PD error at which the D/A saturates, counts: 32767 * 256 / Kp (report 2.4).

    Parameters
    ----------
    servo : ServoParams
        The leg loops the controller commands (their Kp, D/A word and prescale).

    Returns
    -------
    float
        986.9 counts at Kp = 8500.
    """
    return servo.da_max_word * servo.da_prescale / servo.kp


def saturation_speeds_m_s(servo: ServoParams) -> tuple[float, float]:
    """Leg speed at the saturated servo current, (extending, retracting), m/s.

    The D/A's largest word times its volts per digit times the servo amplifier gives
    the saturated current (40 mA, report 2.4); the valve gains turn it into a speed
    (1.199 m/s extending, 0.782 m/s retracting).
    """
    i_mA = servo.max_current_mA
    return servo.valve_gain_extend_m_s_per_mA * i_mA, servo.valve_gain_retract_m_s_per_mA * i_mA


@dataclass(frozen=True)
class SafetyLimits:
    """Limits of the safety checks not held in the geometry file (SI units).

    The motion, joint and collision limits and the actuator end stops are read from
    the :class:`~..stewart.geometry.StewartGeometry`; this class holds the rest. Build
    it with :func:`derive_limits` from the leg loops' parameters, so that every limit
    follows the hardware numbers in one place (derivations in the module docstring).

    Attributes
    ----------
    leg_speed_limit_m_s : float
        Largest commanded leg rate, m/s (VELOCITY).
    position_error_limit_m : float
        Largest |commanded - measured| leg length, m (POSITION_ERROR).
    piston_area_m2 : float
        Effective piston area A_e, m^2 (FLOW_LIMITS; report eq (2.15)).
    rated_flow_m3_s : float
        Valve's rated flow, m^3/s (FLOW_LIMITS).
    actuator_margin_m : float
        Stand-off from each end stop, m (ACTUATOR_LIMITS).
    motion_tolerance_m, motion_tolerance_rad : float
        Floating-point allowance of the workspace check.
    """

    leg_speed_limit_m_s: float
    position_error_limit_m: float
    piston_area_m2: float
    rated_flow_m3_s: float
    actuator_margin_m: float = ACTUATOR_MARGIN_M
    # floating-point allowance: home + 0.305 m must pass (module doc).
    motion_tolerance_m: float = 1e-9
    # floating-point allowance, as above.
    motion_tolerance_rad: float = 1e-9

    def __post_init__(self):
        positive = ("leg_speed_limit_m_s", "position_error_limit_m", "piston_area_m2", "rated_flow_m3_s")
        bad = [n for n in positive if not (math.isfinite(getattr(self, n)) and getattr(self, n) > 0)]
        nonneg = ("actuator_margin_m", "motion_tolerance_m", "motion_tolerance_rad")
        bad += [n for n in nonneg if not (math.isfinite(getattr(self, n)) and getattr(self, n) >= 0)]
        if bad:
            raise ValueError(
                "SafetyLimits: "
                + ", ".join(f"{n} = {getattr(self, n)!r}" for n in bad)
                + " must be finite and positive (margins and tolerances >= 0)"
            )

    def actuator_range_m(self, geom) -> tuple[float, float]:
        """Allowed commanded leg range, m: [leg_min + margin, leg_max - margin]."""
        return geom.leg_min_m + self.actuator_margin_m, geom.leg_max_m - self.actuator_margin_m

    @property
    def flow_speed_limit_m_s(self) -> float:
        """Measured leg speed at which FLOW_LIMITS trips, m/s: rated flow / piston area."""
        return self.rated_flow_m3_s / self.piston_area_m2


def derive_limits(servo: ServoParams, *, leg_speed_limit_m_s: float | None = None,
                  position_error_limit_m: float | None = None, piston_area_m2: float | None = None,
                  rated_flow_m3_s: float | None = None,
                  actuator_margin_m: float = ACTUATOR_MARGIN_M) -> SafetyLimits:
    """The safety limits for the leg loops ``servo`` (one place for every derivation).

    Parameters
    ----------
    servo : ServoParams
        The leg loops the controller commands: Kp, D/A, servo amplifier, valve gains
        and the transducer scale (:mod:`..actuators.servo`).
    leg_speed_limit_m_s, position_error_limit_m, piston_area_m2, rated_flow_m3_s : float, optional
        Overrides; None derives the limit (module docstring): the retraction
        saturation speed; 2 x the D/A saturation error at ``servo.kp``; a 2 in bore;
        1.1 x the flow at the extending saturation speed.
    actuator_margin_m : float
        Stand-off from each end stop, m.

    Returns
    -------
    SafetyLimits
        0.782 m/s, 0.1379 m, 2.03e-3 m^2 and 2.67e-3 m^3/s with the defaults at Kp 8500.
    """
    extend, retract = saturation_speeds_m_s(servo)
    area = math.pi / 4.0 * PISTON_BORE_M**2 if piston_area_m2 is None else piston_area_m2
    return SafetyLimits(
        leg_speed_limit_m_s=retract if leg_speed_limit_m_s is None else leg_speed_limit_m_s,
        position_error_limit_m=(POSITION_ERROR_MULTIPLE * saturation_error_counts(servo) / servo.counts_per_m
                                if position_error_limit_m is None else position_error_limit_m),
        piston_area_m2=area,
        rated_flow_m3_s=FLOW_MARGIN * area * extend if rated_flow_m3_s is None else rated_flow_m3_s,
        actuator_margin_m=actuator_margin_m)
