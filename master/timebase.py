"""Exact time: step sizes as fractions, simulation time as integer ticks (DESIGN section 4).

``t = k * base_step`` is always computed from the integer tick ``k``; no time is ever
accumulated by repeated addition, so a 1/2900 s clock stays exact over any run length.
"""
from __future__ import annotations

import math
from fractions import Fraction

#: A base step that needs more ticks than this per largest step is almost always a typo
#: (e.g. 0.0010001 next to 0.001), so it is refused (DESIGN section 4).
MAX_TICKS_PER_STEP = 10**6


def parse_time(value: object) -> Fraction:
    """Read a time or step size given as a rational string ("1/2900"), a decimal string
    ("0.001"), an integer or a float (taken at its shortest decimal repr, so 0.001 is 1/1000).

    Raises ``ValueError`` with a readable reason.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a number or a string like '1/2900', got {value!r}")
    if isinstance(value, Fraction):
        return value
    if isinstance(value, int):
        return Fraction(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"expected a finite time, got {value!r}")
        return Fraction(repr(value))
    if isinstance(value, str):
        text = value.strip()
        try:
            if "/" in text:
                num, den = text.split("/", 1)
                return Fraction(Fraction(num.strip()), Fraction(den.strip()))
            return Fraction(text)
        except (ValueError, ZeroDivisionError):
            raise ValueError(f"cannot read {value!r} as a time (use e.g. '1/2900' or '0.001')") from None
    raise ValueError(f"expected a number or a string like '1/2900', got {value!r}")


def fraction_gcd(values: list[Fraction]) -> Fraction:
    """Greatest common divisor of positive rationals (the largest step dividing them all)."""
    den = math.lcm(*(v.denominator for v in values))
    return Fraction(math.gcd(*(v.numerator * (den // v.denominator) for v in values)), den)


def ticks(duration: Fraction, base_step: Fraction) -> int | None:
    """Number of base ticks in ``duration``, or None if it is not an integer multiple."""
    q = duration / base_step
    return q.numerator if q.denominator == 1 else None


def format_time(value: Fraction) -> str:
    """Human-readable exact form: '1/2900' or '0.01' (exact decimals stay decimals)."""
    if value.denominator == 1:
        return str(value.numerator)
    den = value.denominator
    while den % 2 == 0:
        den //= 2
    while den % 5 == 0:
        den //= 5
    if den == 1:
        return format(value.numerator / value.denominator, ".15g")
    return f"{value.numerator}/{value.denominator}"


def rational(text: str | float) -> Fraction:
    """A time given as a double, as the simplest fraction that rounds to the same double
    ('0.0003448275862068965' -> 1/2900, '0.01' -> 1/100); else the decimal as written.
    For step sizes that other tools (SSP, libcosim, default experiments) store as doubles."""
    x = float(text)
    exact = Fraction(x)
    for k in range(1, 10):
        f = exact.limit_denominator(10 ** k)
        if float(f) == x:
            return f
    return Fraction(str(text).strip()) if isinstance(text, str) else Fraction(repr(x))


class TimeGrid:
    """Times of the ticks of a run: ``t_k = start + k * base`` as the nearest double.

    Both are held over one integer denominator, so ``t_k = (a + k * b) / q`` is one exact
    integer computation and one correctly rounded division per tick (Python's int / int),
    never an accumulated sum and no Fraction arithmetic in the loop.
    """

    def __init__(self, start: Fraction, base: Fraction):
        q = math.lcm(start.denominator, base.denominator)
        self.a = start.numerator * (q // start.denominator)
        self.b = base.numerator * (q // base.denominator)
        self.q = q

    def time(self, k: int) -> float:
        return (self.a + k * self.b) / self.q
