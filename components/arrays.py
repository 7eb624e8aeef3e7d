"""Array helpers shared by the physics cores."""
from __future__ import annotations

import numpy as np

__all__ = ["read_only", "shared_read_only", "freeze"]


def read_only(a) -> np.ndarray:
    """A read-only float copy of ``a``.

    Frozen parameters, states and outputs hold their arrays through this, so a value a
    caller keeps cannot be changed behind the core's back (and a core cannot change an
    array its caller still uses).

    Parameters
    ----------
    a : array_like
        Any shape.

    Returns
    -------
    ndarray
        Same shape, dtype float, ``flags.writeable`` False; always a new array.
    """
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


def shared_read_only(a) -> np.ndarray:
    """``a`` itself when it is already a read-only float array owning its memory, else
    :func:`read_only` (a copy).

    An array that owns its memory and is not writeable cannot be changed through any
    other view, so handing it on is as safe as a copy; cores call this on every step for
    arrays they made read-only themselves (a copy costs about a microsecond each).

    Parameters
    ----------
    a : array_like
        Any shape.

    Returns
    -------
    ndarray
        dtype float, ``flags.writeable`` False.
    """
    # the dtype by identity first (numpy's native float64 descriptor is one object; the
    # comparison costs twice as much, and this runs for every output of every step)
    if (isinstance(a, np.ndarray) and (a.dtype is _FLOAT64 or a.dtype == np.float64) and a.base is None
            and not a.flags.writeable):
        return a
    return read_only(a)


_FLOAT64 = np.dtype(np.float64)


def freeze(a: np.ndarray) -> np.ndarray:
    """``a`` itself, made read-only in place (no copy).

    Only for a float array the caller has just computed and hands on alone (nothing else
    holds it writable); :func:`read_only` for anything else. Cores call this every step
    where a copy per array would be a measurable share of the step.

    Parameters
    ----------
    a : ndarray

    Returns
    -------
    ndarray
        ``a``, ``flags.writeable`` False.
    """
    a.setflags(write=False)
    return a
