"""Co-simulation algorithms: who steps at a tick, and which values each input sees.

An algorithm is one class registered by name in :data:`ALGORITHMS` (the scenario's
``simulation.algorithm``; the scenario validator reads the same registry). It is asked
once, before the run, for the operations of every distinct set of instances due at a
tick; the execution builds its schedule from those lists (:mod:`.execution`), so no
decision is taken per tick.

The operations are the slot primitives of :class:`Slot`:

- ``inputs_from_published``: set the instance's inputs from the values every source
  published by this tick (sample and hold);
- ``inputs_from_newest``: set them from the newest values, including those a source
  computed earlier in this very tick;
- ``step``: step the instance from ``t_k`` by its step size;
- ``read``: get the outputs that step produced (they are published ``d`` ticks later).

Adding an algorithm is one subclass with a ``name`` and ``operations``, decorated with
:func:`register` (docs/ARCHITECTURE.md has a worked example).
"""
from __future__ import annotations

from typing import Callable, ClassVar, Protocol, Sequence

#: name -> algorithm class
ALGORITHMS: dict[str, type["Algorithm"]] = {}


class Slot(Protocol):
    """What an algorithm may use of an instance at run time (see ``exchange.Slot``)."""

    name: str

    def inputs_from_published(self, k: int) -> None: ...

    def inputs_from_newest(self, k: int) -> None: ...

    def step(self, k: int) -> None: ...

    def read(self, k: int) -> None: ...


Operation = Callable[[int], None]


def register(cls: type["Algorithm"]) -> type["Algorithm"]:
    """Class decorator: make ``cls`` available as ``simulation.algorithm = cls.name``."""
    if cls.name in ALGORITHMS:
        raise ValueError(f"algorithm {cls.name!r} is registered twice")
    ALGORITHMS[cls.name] = cls
    return cls


class Algorithm:
    """Base class: the operations of one tick, for the instances due at it.

    Parameters
    ----------
    order : list of str
        The instance order the scenario declares (``simulation.order``); every instance
        is in it (undeclared ones follow the declared, in file order).
    """

    name: ClassVar[str] = ""
    #: whether ``simulation.order`` means something to this algorithm
    uses_order: ClassVar[bool] = False
    #: whether an instance may read another's outputs before they are published (then a
    #: non-finite output stops the run when it is read, otherwise when it is published,
    #: so that every row before that boundary is recorded)
    uses_newest: ClassVar[bool] = False

    def __init__(self, order: Sequence[str]):
        self.order = list(order)

    def operations(self, due: Sequence[Slot]) -> list[Operation]:
        """The operations, in order, for the instances ``due`` at a tick (given in
        :attr:`order`); called once per distinct set before the run."""
        raise NotImplementedError


@register
class Jacobi(Algorithm):
    """Every due instance reads the values published by this tick, then all step: the
    report's zero-order hold (appendices D, E) and libcosim's fixed-step algorithm."""

    name = "jacobi"

    def operations(self, due: Sequence[Slot]) -> list[Operation]:
        return ([s.inputs_from_published for s in due] + [s.step for s in due]
                + [s.read for s in due])


@register
class GaussSeidel(Algorithm):
    """Due instances step one after another in the declared order; each reads the newest
    values, including those its predecessors computed in this tick (a fast instance
    after a slow one holds the slow one's end-of-step outputs over the macro step)."""

    name = "gauss-seidel"
    uses_order = True
    uses_newest = True

    def operations(self, due: Sequence[Slot]) -> list[Operation]:
        ops: list[Operation] = []
        for s in due:
            ops += [s.inputs_from_newest, s.step, s.read]
        return ops
