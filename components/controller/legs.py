"""Leg communication: leg lengths <-> transducer counts (report C.13).

    LegCommand_i = (|L_i| - LegOffset) / LegScale                  (report C.13)

LegOffset and LegScale come from the Stewart geometry file (the one source of the
transducer scale): ``geom.leg_offset_m`` is the leg length at count 0 and
``geom.leg_scale_m`` = 0.0254 m / 363.6 counts/in (report eq (2.7b)) the length of
one count. The report's constants are per leg; the geometry holds one value for
all six legs, which is what this module uses.

The leg host receives whole counts, so commands are rounded to the nearest count
by default (``np.rint``: half-way cases to even; they have measure zero for real
lengths). Rounded commands stay float64 arrays holding whole numbers, so that
switching rounding off changes no type.
"""

from __future__ import annotations

import numpy as np

__all__ = ["leg_commands", "lengths_from_counts", "lengths_from_counts_tuple"]


def leg_commands(geom, lengths_m, round_commands: bool = True) -> np.ndarray:
    """Leg commands in transducer counts from leg lengths (report C.13).

    Parameters
    ----------
    geom : StewartGeometry
        Supplies ``leg_offset_m`` (LegOffset) and ``leg_scale_m`` (LegScale, m/count).
    lengths_m : array_like, (6,)
        Leg lengths |L_i|, m (report C.12).
    round_commands : bool
        Round to whole counts (what the leg host receives); False keeps the
        fractional count.

    Returns
    -------
    counts : ndarray, (6,), float64
        Whole numbers when ``round_commands`` is True.
    """
    if lengths_m.__class__ is tuple and len(lengths_m) == 6:
        # the controller's leg lengths (tuples of floats, every control step): numpy's
        # (lengths - offset) / scale per leg on the floats, one array instead of three
        offset, scale = geom.leg_offset_m, geom.leg_scale_m
        L0, L1, L2, L3, L4, L5 = lengths_m
        counts = np.array(((L0 - offset) / scale, (L1 - offset) / scale, (L2 - offset) / scale,
                           (L3 - offset) / scale, (L4 - offset) / scale, (L5 - offset) / scale))
    else:
        counts = (np.asarray(lengths_m, dtype=float) - geom.leg_offset_m) / geom.leg_scale_m
    return np.rint(counts) if round_commands else counts


def lengths_from_counts(geom, counts) -> np.ndarray:
    """Leg lengths from transducer counts (inverse of report C.13).

    Parameters
    ----------
    geom : StewartGeometry
    counts : array_like, (6,)
        Measured (or commanded) counts.

    Returns
    -------
    lengths_m : ndarray, (6,), m
    """
    c = np.asarray(counts, dtype=float)
    if c.ndim == 1:
        return np.array(lengths_from_counts_tuple(geom, c))
    return geom.leg_offset_m + c * geom.leg_scale_m


def lengths_from_counts_tuple(geom, counts: np.ndarray) -> tuple:
    """:func:`lengths_from_counts` of a (6,) float array as a tuple of floats.

    offset + count * scale per leg on Python floats, written out: numpy's values (one rounding per
    operation either way) without its cost per call on a scalar and a (6,) array (the
    controller converts twice every step, and compares the lengths as floats).
    """
    offset, scale = geom.leg_offset_m, geom.leg_scale_m
    c0, c1, c2, c3, c4, c5 = counts.tolist()
    return (offset + c0 * scale, offset + c1 * scale, offset + c2 * scale, offset + c3 * scale,
            offset + c4 * scale, offset + c5 * scale)
