"""Building the frozen records a control step makes (outputs, check inputs, pose quantities).

A frozen dataclass sets each field through ``object.__setattr__`` in its ``__init__``: a
call per field, every control step, for records the step makes several of. :func:`built`
gives the same object for a class without ``__post_init__`` when every field is given.
"""
from __future__ import annotations

__all__ = ["built"]


def built(cls, values: dict):
    """An instance of the frozen dataclass ``cls`` holding ``values``: what ``cls(**values)``
    builds when ``cls`` has no ``__post_init__`` and ``values`` names every field (defaults
    are not filled in; the caller gives them all)."""
    obj = object.__new__(cls)
    obj.__dict__.update(values)
    return obj
