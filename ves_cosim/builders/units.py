"""SI unit definitions written into the model descriptions of the FMUs we build.

Each unit is given by its base-unit exponents (FMI 2.0 section 2.2.2) and a factor; the
dimensionless engineering units of the VES hardware (transducer counts, D/A digits) have
no base units, so tools can still tell them apart by name.
"""
from __future__ import annotations

UNITS: dict[str, dict[str, float]] = {
    "1": {},
    "count": {},            # Temposonics counts and leg commands (report eq 2.7b, C.13)
    "digit": {},            # D/A converter words (report eq 2.7a)
    # mass-normalised modal coordinates (x = Phi eta, Phi in m/sqrt(kg)): FMI's base-unit
    # exponents are integers, so the name carries the unit
    "m.sqrt(kg)": {},
    "m": {"m": 1},
    "s": {"s": 1},
    "rad": {"rad": 1},
    "kg": {"kg": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "Hz": {"s": -1},
    "1/s": {"s": -1},       # a rate that is no frequency: a loop gain, a growth rate
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "kg.m2": {"kg": 1, "m": 2},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "mA": {"A": 1, "factor": 1e-3},
    "mA/V": {"kg": -1, "m": -2, "s": 3, "A": 2, "factor": 1e-3},
    "m/(s.mA)": {"m": 1, "s": -1, "A": -1, "factor": 1e3},
    "V/digit": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "count/m": {"m": -1},
    "m3/s": {"m": 3, "s": -1},
    "m2": {"m": 2},
}
