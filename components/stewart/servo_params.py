"""The VES leg servos' hardware, as numbers: gains, D/A, servo-amplifier, valve and actuator,
filters 1-3, and what derives from them (report 2.4, eqs 2.7 and 2.17; DESIGN 7).

:class:`ServoParams` describes the six legs' loops; the leg dynamics that run on it are the
actuators' (:mod:`components.actuators.servo`). It lives with the platform because the
control software and the analyses derive from the same numbers: the controller its safety
limits (the D/A saturation error, the saturated leg speeds) and the platform's response it
compensates, the stability model its linear leg loops.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import filters as _flt
from ..units import INCH_M

__all__ = ["DEFAULT_FILTERS", "FILTER_LOCATIONS", "N_LEGS", "FilterSpec", "ServoParams", "actuator_discretization",
           "loop_gain_per_s"]


N_LEGS = 6
FILTER_LOCATIONS = ("reference", "velocity", "acceleration", "none")


@dataclass(frozen=True)
class FilterSpec:
    """One Butterworth low-pass in the leg loop.

    Parameters
    ----------
    location : str
        One of ``"reference"``, ``"velocity"``, ``"acceleration"``, ``"none"``.
    order : int
        Butterworth order.
    cutoff_rad_s : float
        Cut-off [rad/s].
    """

    location: str
    order: int
    cutoff_rad_s: float

    def __post_init__(self) -> None:
        if self.location not in FILTER_LOCATIONS:
            raise ValueError(f"filter location {self.location!r} not one of {FILTER_LOCATIONS}")
        _flt.FilterDesign(self.order, self.cutoff_rad_s)  # validates order and cut-off


DEFAULT_FILTERS = (
    FilterSpec("reference", 2, 30.0),  # filter 1: report 2.4, 2nd-order Butterworth 30 rad/s
    FilterSpec("velocity", 3, 30.0),  # filter 2: report 2.4, 3rd-order Butterworth 30 rad/s
    FilterSpec("acceleration", 3, 30.0),  # filter 3: report 2.4, 3rd-order Butterworth 30 rad/s
)


@dataclass(frozen=True, eq=False)
class _Derived:
    """Numbers precomputed from :class:`ServoParams` (kept out of the per-tick path)."""

    counts_per_m: float
    Ad: np.ndarray  # (2, 2) actuator transition over one tick
    Bd: np.ndarray  # (2,) actuator input column, input = commanded speed K i [m/s]
    mA_per_U: float  # servo current per unit of PD output U (no quantization)
    ref: object  # DiscreteFilter of the cascade on the reference, or None
    vel: object  # ... on the velocity
    acc: object  # ... on the acceleration
    bank: object = field(init=False)  # _FilterBank of the three locations, or None
    # Ad = [[1, a01], [0, a11]] exactly (the ZOH of dL/dt = v always gives it): the tick
    # then skips the products with 1 and 0, which leaves every value unchanged
    unit_Ad: bool = field(init=False)

    ab: tuple = field(init=False)  # (Ad[0, 1], Ad[1, 1], Bd[0], Bd[1]) as floats

    def __post_init__(self) -> None:
        object.__setattr__(self, "bank", _FilterBank.of(self.ref, self.vel, self.acc))
        object.__setattr__(self, "unit_Ad", bool(self.Ad[0, 0] == 1.0 and self.Ad[1, 0] == 0.0))
        object.__setattr__(self, "ab", (float(self.Ad[0, 1]), float(self.Ad[1, 1]), float(self.Bd[0]),
                                        float(self.Bd[1])))


@dataclass(frozen=True, eq=False)
class _FilterBank:
    """The filters of the three locations as one block-diagonal system.

    State ``X`` (n, 6): the states of the reference, velocity and acceleration cascades
    stacked in that order (absent ones take no rows). Every filter's output at t_n is
    ``(C @ X)[row]`` and one tick is ``X' = M @ [X; U]``, ``U`` (k, 6) the inputs of the
    k present filters in the same order: two matrix products per tick for all of them.
    """

    C: np.ndarray  # (k, n) output rows
    M: np.ndarray  # (n, n + k): [blockdiag(A), blockdiag(B)]
    n: int
    rows: dict  # location -> (output / input row, slice of the state)

    @staticmethod
    def of(*filters) -> "_FilterBank | None":
        present = [(loc, f) for loc, f in zip(("reference", "velocity", "acceleration"), filters)
                   if f is not None]
        if not present:
            return None
        n = sum(f.n_states for _, f in present)
        k = len(present)
        C = np.zeros((k, n))
        M = np.zeros((n, n + k))
        rows, i = {}, 0
        for j, (loc, f) in enumerate(present):
            if f.D[0, 0] != 0.0:
                raise ValueError(f"the {loc} filter has a feedthrough D = {f.D[0, 0]}; the leg loop's "
                                 "filters are strictly proper low-passes")
            m = f.n_states
            C[j, i:i + m] = f.C[0]
            M[i:i + m, i:i + m] = f.A
            M[i:i + m, n + j] = f.B[:, 0]
            rows[loc] = (j, slice(i, i + m))
            i += m
        C.setflags(write=False)
        M.setflags(write=False)
        return _FilterBank(C, M, n, rows)


@dataclass(frozen=True)
class ServoParams:
    """Parameters of the six leg loops, SI units unless the name says otherwise.

    The four geometry fields have no defaults: the caller reads them from the shared
    Stewart geometry file (CONVENTIONS: one source for shared numbers).
    """

    leg_offset_m: float  # report C.13 LegOffset: leg length at zero counts (geometry file)
    counts_per_inch: float  # report eq 2.7b K_T = 363.6 counts/in (geometry file)
    leg_min_m: float  # physical end stop, retracted (geometry file)
    leg_max_m: float  # physical end stop, extended (geometry file)
    kp: float = 8500.0  # report 4.2.1: Kp = 8500
    kd: float = 0.0  # report 4.2.1: Kd = 0
    sample_period_s: float = 1.0 / 2900.0  # report 2.1/2.4: 2900 Hz Temposonics; DESIGN 7
    samples_per_update: int = 3  # report 2.4: PD uses two samples, ignores the third
    samples_averaged: int = 2  # report 2.4: X(k) is the mean of two successive samples
    derivative_lag: int = 4  # report 2.4: U(k) uses X(k) - X(k-4)
    da_prescale: float = 256.0  # report eq 2.7a: 16-to-15-bit scaling, applied once (DESIGN 7)
    da_max_word: int = 32767  # report 2.4: sign bit plus 15 bits
    da_volts_per_digit: float = 10.0 / 2**15  # report eq 2.7a: 3.05e-4 V/digit, +-10 V
    servo_amp_mA_per_V: float = 4.0  # report 2.4: servo-amplifier 4 mA/V
    valve_gain_extend_m_s_per_mA: float = 1.18 * INCH_M  # report eq 2.17 text: 1.18 in/s/mA
    valve_gain_retract_m_s_per_mA: float = 0.77 * INCH_M  # report eq 2.17 text: 0.77 in/s/mA
    valve_tau_s: float = 0.0064  # report eq 2.17 text: tau = 0.0064 s
    counter_bits: int = 14  # report 2.4: fourteen-bit 40 MHz Temposonics counter
    quantize_transducer: bool = True  # report eq 2.7b: integer counts; off -> real counts
    quantize_da: bool = True  # report eq 2.7a: integer D/A word; off -> real word
    quantize_command: bool = True  # assumption: integer LegSlave command (see module doc)
    filters: tuple[FilterSpec, ...] = DEFAULT_FILTERS  # report 2.4 filters 1-3; placement ours
    _derived: _Derived = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        if not self.leg_min_m < self.leg_max_m:
            raise ValueError(f"leg_min_m {self.leg_min_m} must be < leg_max_m {self.leg_max_m}")
        if not self.counts_per_inch > 0.0:
            raise ValueError("counts_per_inch must be positive")
        if not self.sample_period_s > 0.0:
            raise ValueError("sample_period_s must be positive")
        if not 1 <= self.samples_averaged <= self.samples_per_update:
            raise ValueError("need 1 <= samples_averaged <= samples_per_update")
        if self.derivative_lag < 1:
            raise ValueError("derivative_lag must be >= 1")
        if not (self.valve_tau_s > 0.0 and self.valve_gain_extend_m_s_per_mA > 0.0
                and self.valve_gain_retract_m_s_per_mA > 0.0):
            raise ValueError("valve gains and tau must be positive")
        filters = tuple(self.filters)
        if not all(isinstance(f, FilterSpec) for f in filters):
            raise TypeError("filters must be FilterSpec instances")
        object.__setattr__(self, "filters", filters)
        cpm = self.counts_per_inch / INCH_M
        # The counter must hold the whole stroke: counts in [0, 2^bits - 1].
        lo = (self.leg_min_m - self.leg_offset_m) * cpm
        hi = (self.leg_max_m - self.leg_offset_m) * cpm
        if lo < -0.5 or hi > 2**self.counter_bits - 1:
            raise ValueError(
                f"leg stroke [{self.leg_min_m}, {self.leg_max_m}] m with leg_offset_m "
                f"{self.leg_offset_m} gives counts [{lo:.1f}, {hi:.1f}], outside the "
                f"{self.counter_bits}-bit counter range [0, {2**self.counter_bits - 1}]"
            )
        Ad, Bd = actuator_discretization(self.valve_tau_s, self.sample_period_s)

        def cascade(loc):
            designs = [_flt.FilterDesign(f.order, f.cutoff_rad_s) for f in filters if f.location == loc]
            return _flt.discretize_cascade(designs, self.sample_period_s) if designs else None

        mA_per_U = self.da_volts_per_digit * self.servo_amp_mA_per_V / self.da_prescale
        derived = _Derived(cpm, Ad, Bd, mA_per_U, cascade("reference"), cascade("velocity"),
                           cascade("acceleration"))
        object.__setattr__(self, "_derived", derived)

    @classmethod
    def from_geometry(cls, geometry, **overrides) -> "ServoParams":
        """Parameters with the leg numbers of a Stewart geometry.

        Parameters
        ----------
        geometry : object
            Anything with ``leg_offset_m``, ``counts_per_inch``, ``leg_min_m``,
            ``leg_max_m`` (and optionally ``counter_bits``) attributes, e.g. the
            ``StewartGeometry`` of ``components/stewart/geometry.toml``.
        **overrides
            Any other ServoParams field.
        """
        kw = dict(
            leg_offset_m=float(geometry.leg_offset_m),
            counts_per_inch=float(geometry.counts_per_inch),
            leg_min_m=float(geometry.leg_min_m),
            leg_max_m=float(geometry.leg_max_m),
        )
        if hasattr(geometry, "counter_bits"):
            kw["counter_bits"] = int(geometry.counter_bits)
        kw.update(overrides)
        return cls(**kw)

    @property
    def counts_per_m(self) -> float:
        """Transducer gain [counts/m] (report eq 2.7b converted once)."""
        return self._derived.counts_per_m

    def filter_state(self, state, location: str) -> np.ndarray | None:
        """The state (n_states, 6) of the filter cascade at ``location`` in a leg state
        (``components.actuators.servo.ServoState``: a view of its ``filters``), or None
        where there is no filter."""
        bank = self._derived.bank
        if bank is None or location not in bank.rows:
            return None
        return state.filters[bank.rows[location][1]]

    @property
    def max_current_mA(self) -> float:
        """Servo current at full D/A word [mA] (about 40 mA)."""
        return self.da_max_word * self.da_volts_per_digit * self.servo_amp_mA_per_V


def loop_gain_per_s(params: ServoParams, direction: str = "extend") -> float:
    """Velocity-loop gain K_L [1/s] of the linearized loop (no quantization).

    ``K_L = Kp / 256 * V_per_digit * mA_per_V * K * counts_per_m``: the leg speed per
    count of error divided by one count in metres.
    """
    K = _valve_gain(params, direction)
    return params.kp * params._derived.mA_per_U * K * params.counts_per_m


def _valve_gain(params: ServoParams, direction: str) -> float:
    if direction == "extend":
        return params.valve_gain_extend_m_s_per_mA
    if direction == "retract":
        return params.valve_gain_retract_m_s_per_mA
    raise ValueError(f"direction must be 'extend' or 'retract', got {direction!r}")


def actuator_discretization(tau_s: float, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH discretization of ``dL/dt = v, dv/dt = (w - v)/tau`` over ``dt_s``.

    The input ``w = K i`` [m/s] is the valve's commanded speed, held over the step; one
    discretization therefore serves both valve gains.

    Returns
    -------
    Ad : ndarray, shape (2, 2)
        Transition of (L, v).
    Bd : ndarray, shape (2,)
        Input column.
    """
    A = np.array([[0.0, 1.0], [0.0, -1.0 / tau_s]])
    B = np.array([[0.0], [1.0 / tau_s]])
    Ad, Bd = _flt.zoh(A, B, dt_s)
    Ad = np.array(Ad, dtype=float)
    Bd = np.array(Bd[:, 0], dtype=float)
    Ad.setflags(write=False)
    Bd.setflags(write=False)
    return Ad, Bd
