"""Array helpers shared by the physics cores."""
from __future__ import annotations

import numpy as np

__all__ = ["read_only"]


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
