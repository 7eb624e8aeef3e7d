"""Shared FMU adapter machinery: the variable table and value storage of every VES FMU.

An adapter declares its interface once, as a list of ``Var`` (name, type, causality, unit,
description, start). The same table serves three purposes:

- at run time, ``VesAdapter`` stores every value in one array indexed by value reference and
  answers pythonfmu's ``get_real``/``set_real``... calls from it (no per-variable Python
  getters, which matters at 2900 steps per simulated second);
- at build time, the builder writes the complete ``modelDescription.xml`` from it (units,
  descriptions, ModelStructure with output dependencies and initial unknowns), which
  pythonfmu's own XML writer cannot express;
- the docs' variable tables are generated from the built model descriptions.

Adapters only map variables to a physics core. Every core has the calling convention of
docs/CONVENTIONS.md (``initial_state(params, inputs) -> (state, outputs)``,
``step(params, state, inputs, h) -> (state, outputs)``), so one generic adapter,
:class:`CoreAdapter`, serves them: an adapter declares which FMI variable feeds each field
of the core's inputs and which FMI variable each output field fills, and builds the core's
parameters from the parameter values (``parameters``). No physics here.
"""
from __future__ import annotations

import math
import operator
import sys
from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping

import numpy as np


@dataclass(frozen=True)
class Var:
    """One scalar FMI variable of a VES FMU."""

    name: str
    kind: str                 #: "real", "integer", "boolean" or "string"
    causality: str            #: "parameter", "calculatedParameter", "input" or "output"
    description: str
    unit: str | None = None
    start: object = None      #: required for parameters and inputs
    variability: str | None = None  #: default: fixed (parameters), discrete (outputs, inputs)
    init_depends_on_inputs: bool = True  #: outputs: do initial values depend on the inputs?
    #: former names kept for one release, deprecated: an output's are FMI aliases (same value
    #: reference); a parameter's are declared in the model description's annotation
    #: (``FormerName``), since FMI 2.0 lets an alias set hold at most one parameter or input,
    #: and the master maps them to the new name with a warning (master/annotations.py)
    aliases: tuple[str, ...] = ()
    #: a String parameter naming a file the FMU writes: declared in the model description
    #: (vendor annotation, docs/ARCHITECTURE.md) so that a master can confine it
    output_file: bool = False
    #: what the values of an Integer variable mean, ((value, name), ...): declared in the
    #: model description (the same annotation) so that a master's messages can name them
    value_names: tuple[tuple[int, str], ...] = ()
    #: (name, description) of a fact this parameter states that another FMU's parameter may
    #: state too (the legs' Kp, the robot's file): declared in the model description, so a
    #: master refuses connected instances that disagree on it (master/scenario/facts.py)
    fact: tuple[str, str] | None = None

    @property
    def effective_variability(self) -> str:
        if self.variability:
            return self.variability
        if self.causality in ("parameter", "calculatedParameter"):
            return "fixed"
        return "discrete"


def vector(name: str, n: int, kind: str, causality: str, description: str,
           unit: str | None = None, start=None, labels: list[str] | None = None,
           former_name: str | None = None, **kw) -> list[Var]:
    """``name[1]`` ... ``name[n]``; ``start`` may be a scalar or a sequence of n values;
    ``labels`` name the elements in the descriptions (e.g. x, y, z, alpha, beta, gamma);
    ``former_name`` keeps ``former_name[i]`` as a deprecated alias of each element."""
    starts = list(start) if isinstance(start, (list, tuple, np.ndarray)) else [start] * n
    out = []
    for i in range(n):
        label = labels[i] if labels else str(i + 1)
        aliases = (f"{former_name}[{i + 1}]",) if former_name else ()
        out.append(Var(f"{name}[{i + 1}]", kind, causality, f"{description} ({label})",
                       unit[i] if isinstance(unit, (list, tuple)) else unit,
                       None if starts[i] is None else _plain(starts[i]), aliases=aliases, **kw))
    return out


def _plain(value):
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


# Element labels and units of the shared vector kinds (DESIGN 5): descriptions read
# "<what> (<label>)", so the labels are part of every FMU's documented interface.
POSE_LABELS = ["x", "y", "z", "alpha", "beta", "gamma"]
POSE_UNITS = ["m", "m", "m", "rad", "rad", "rad"]
TWIST_UNITS = ["m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"]
TWIST_DOT_UNITS = ["m/s2", "m/s2", "m/s2", "rad/s2", "rad/s2", "rad/s2"]
#: twist (v, omega): omega the angular velocity vector, not angle rates
TWIST_LABELS = ["vx", "vy", "vz", "wx", "wy", "wz"]
#: twist derivative (a, omega_dot)
TWIST_DOT_LABELS = ["ax", "ay", "az", "dwx", "dwy", "dwz"]
#: a point or a centre of mass
XYZ_LABELS = ["x", "y", "z"]
#: inertia tensor elements (DESIGN 5 order)
INERTIA_LABELS = ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"]
POSE_RATE_UNITS = ["m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"]     # coordinate rates
POSE_ACCEL_UNITS = ["m/s2", "m/s2", "m/s2", "rad/s2", "rad/s2", "rad/s2"]
WRENCH_UNITS = ["N", "N", "N", "N.m", "N.m", "N.m"]
WRENCH_LABELS = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]


_KEPT: list = []


def keep_alive(namespace: dict) -> None:
    """Hold one more reference to an FMU entry module's namespace (see ves_cosim/builders/pythonfmu.py)."""
    _KEPT.append(namespace)


def forget_repeated_path(folder: str | None) -> None:
    """Keep an FMU's resources folder on ``sys.path`` once.

    pythonfmu and pythonfmu3 put the resources folder in front of ``sys.path`` at every
    instantiation and never take it out, so a process that runs an FMU a thousand times
    had it a thousand times on the path (memory, and every later import searching it).
    The first entry stays, which is all the FMU's imports need (its modules are imported
    at the first instantiation)."""
    if folder:
        while sys.path.count(folder) > 1:
            sys.path.remove(folder)


#: Distinct lists of value references whose place in ``_x`` an instance remembers (a master
#: uses a handful; initialization by hand may use one per variable)
_WHERE_CACHE = 256


class VesAdapter:
    """Base class of every VES FMU adapter, independent of the FMI version.

    Subclasses set ``VARIABLES`` (a list of ``Var``), ``MODEL_NAME``, ``DESCRIPTION``,
    ``DEFAULT_STEP`` and implement ``initialize()`` and ``advance(t, h)``; an adapter of a
    core with the standard calling convention derives from :class:`CoreAdapter`, which
    implements both. The FMU build
    combines an adapter with ``Fmi2Methods`` and pythonfmu's ``Fmi2Slave`` (FMI 2.0) or
    with ``Fmi3Methods`` and pythonfmu3's ``Fmi3Slave`` (FMI 3.0); this module imports
    neither, so each FMU needs only its own runtime.
    """

    VARIABLES: list[Var] = []
    MODEL_NAME = ""
    DESCRIPTION = ""
    DEFAULT_STEP = "1/2900"

    @classmethod
    def params_from(cls, values: Mapping[str, object], period_s: float | None = None):
        """The core's parameters from parameter ``values`` by variable name (the rest: the
        table's start values), as this adapter builds them at initialization, without an
        FMU: what the application reads a scenario's settings through. Needs the adapter's
        ``parameters(period_s)`` (:class:`CoreAdapter`'s, or one of its own)."""
        period = float(Fraction(cls.DEFAULT_STEP)) if period_s is None else float(period_s)
        return cls.parameters(ParameterValues(cls, values), period)

    @classmethod
    def wiring_problems(cls, params, connected_inputs) -> list[str]:
        """What this component needs connected for its typed ``params`` (messages naming the
        inputs), given the names of its inputs a scenario connects; none by default. Declared
        here, by the component, so the application need not know its variable names."""
        return []

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        forget_repeated_path(kwargs.get("resources"))
        self.modelName = self.MODEL_NAME or type(self).__name__
        self.description = self.DESCRIPTION
        table = type(self).VARIABLES
        self._index = {v.name: i for i, v in enumerate(table)}
        self._kind = [v.kind for v in table] + ["real"]
        # real, integer and boolean values by value reference; the last slot is the
        # independent variable ``time`` that FMI 3.0 model descriptions declare
        self._x = np.zeros(len(table) + 1)
        self._s: dict[int, str] = {}            # string values
        for i, v in enumerate(table):
            if v.kind == "string":
                self._s[i] = "" if v.start is None else str(v.start)
            elif v.start is not None:
                self._x[i] = float(v.start)
        self._in_init = False
        self._needs_init = True
        # where in ``_x`` each list of value references the master gets or sets lives (a
        # slice for a contiguous run, an index array otherwise), found at its first call:
        # a master passes the same lists at every step, and numpy turning a Python list
        # of indices into an index array cost more than the values' copy (2 us per call)
        self._get_where: dict[tuple, object] = {}
        self._set_where: dict[tuple, object] = {}

    # -- access for adapters ---------------------------------------------------------------
    def vec(self, name: str, n: int) -> np.ndarray:
        """Copy of ``name[1]..name[n]`` as a float array."""
        i = self._index[f"{name}[1]"]
        return self._x[i:i + n].copy()

    def put(self, name: str, values) -> None:
        """Write ``name[1]..`` from an array (or a scalar variable from a number)."""
        if name in self._index:
            self._x[self._index[name]] = float(values)
            return
        values = np.asarray(values, dtype=float)
        i = self._index[f"{name}[1]"]
        self._x[i:i + len(values)] = values

    def scalar(self, name: str) -> float:
        return float(self._x[self._index[name]])

    def integer(self, name: str) -> int:
        return int(round(self._x[self._index[name]]))

    def boolean(self, name: str) -> bool:
        return bool(self._x[self._index[name]])

    def string(self, name: str) -> str:
        return self._s[self._index[name]]

    # -- to implement ------------------------------------------------------------------------
    def initialize(self) -> None:
        """Build the core from parameters and inputs and write the initial outputs."""
        raise NotImplementedError

    def advance(self, t: float, h: float) -> None:
        """Step the core from t to t + h and write the outputs."""
        raise NotImplementedError

    # -- lifecycle (called by pythonfmu / pythonfmu3) ----------------------------------------
    def enter_initialization_mode(self):
        self._in_init = True
        self._needs_init = True

    def exit_initialization_mode(self):
        self._ensure_initialized()
        self._in_init = False

    def do_step(self, current_time, step_size):
        if self._needs_init:                # _ensure_initialized, without a call per step
            self._ensure_initialized()
        self.advance(current_time, step_size)
        self._x[-1] = current_time + step_size
        return True

    def _ensure_initialized(self) -> None:
        if self._needs_init:
            self.initialize()
            self._needs_init = False

    # -- typed value access shared by both FMI versions --------------------------------------
    def _where(self, vrs) -> object:
        """``_x``'s index of a list of value references: a slice when they are one ascending
        run inside the table (the usual case: vector variables, connected in order), else
        an index array (numpy's rules for any other list, as before caching)."""
        n = len(vrs)
        if n and 0 <= vrs[0] and vrs[-1] < len(self._x) and list(vrs) == list(range(vrs[0], vrs[0] + n)):
            return slice(vrs[0], vrs[0] + n)
        return np.array(vrs, dtype=np.intp)

    def _get_numbers(self, vrs):
        if self._in_init:
            self._ensure_initialized()
        key = tuple(vrs)
        where = self._get_where.get(key)
        if where is None:
            where = self._where(key)
            if len(self._get_where) < _WHERE_CACHE:
                self._get_where[key] = where
        return self._x[where]

    def _set_numbers(self, vrs, values, kind: str) -> None:
        # the kinds are checked once per list of value references and kind
        key = (kind, *vrs)
        where = self._set_where.get(key)
        if where is None:
            for vr in vrs:
                if self._kind[vr] != kind:
                    name = type(self).VARIABLES[vr].name if vr < len(type(self).VARIABLES) else "time"
                    raise TypeError(f"variable '{name}' (valueReference {vr}) is {self._kind[vr]}, not {kind}")
            where = self._where(key[1:])
            if len(self._set_where) < _WHERE_CACHE:
                self._set_where[key] = where
        self._x[where] = [float(v) for v in values] if kind != "real" else values
        if self._in_init:
            self._needs_init = True

    def _get_strings(self, vrs):
        if self._in_init:
            self._ensure_initialized()
        return [self._s[vr] for vr in vrs]

    def _set_strings(self, vrs, values) -> None:
        for vr, v in zip(vrs, values):
            if self._kind[vr] != "string":
                raise TypeError(f"variable '{type(self).VARIABLES[vr].name}' is {self._kind[vr]}, not string")
            self._s[vr] = str(v)
        if self._in_init:
            self._needs_init = True


def _getter(fields: list[str]):
    """The values of these fields of an object, as a tuple (also of one field or none)."""
    if not fields:
        return lambda o: ()
    get = operator.attrgetter(*fields)
    # attrgetter of one name returns the value itself, not a 1-tuple
    return get if len(fields) > 1 else (lambda o: (get(o),))


#: Value of a :attr:`CoreAdapter.INPUT_MAP` entry: the field receives the step's start time
#: t (0 at initialization), not an FMI variable.
START_TIME = "<start time>"


class CoreAdapter(VesAdapter):
    """Adapter of a core with the standard calling convention (docs/CONVENTIONS.md).

    Subclasses set, besides :class:`VesAdapter`'s attributes:

    ``CORE``
        The core module: ``initial_state(params, inputs) -> (state, outputs)`` and
        ``step(params, state, inputs, h) -> (state, outputs)``.
    ``INPUTS``
        The core's inputs class (a NamedTuple or dataclass built from keywords).
    ``INPUT_MAP``
        ``{input field: FMI variable}``; a vector variable is named without its index
        (``"leg.command"`` for ``leg.command[1]..[n]``, read as a float array), a scalar
        by its name (read as float, int, bool or str by its kind); :data:`START_TIME`
        gives the field the step's start time.
    ``OUTPUT_MAP``
        ``{output field: FMI variable}``, named the same way. An output shorter than its
        vector fills the first elements and zeros the rest (a robot with fewer joints
        than the FMU has slots).
    ``PERIOD_DEPENDENT``
        True when the parameters depend on the communication step (a discretisation at
        the control period): they are built for ``DEFAULT_STEP`` at initialization and,
        when the first ``doStep`` brings another step, built again for it together with
        a new initial state. A later change of step is the core's to refuse.

    and implement :meth:`parameters`. The adapter owns the core's ``params`` and
    ``state`` (one per FMU instance) and keeps the latest outputs in ``last_outputs``.
    """

    CORE = None
    INPUTS = None
    INPUT_MAP: dict[str, str] = {}
    OUTPUT_MAP: dict[str, str] = {}
    PERIOD_DEPENDENT = False

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._input_plan = [(field, self._slot(name)) for field, name in self.INPUT_MAP.items()]
        # one reader per input field, made once (``_x`` and ``_s`` are never rebound, so a
        # view of a vector stays its variables); None: the field takes the step's start time
        self._readers = [None if slot is None else self._reader(*slot) for _, slot in self._input_plan]
        # a NamedTuple whose fields the map names in order is built positionally (cheaper)
        self._positional = tuple(self.INPUT_MAP) == tuple(getattr(self.INPUTS, "_fields", ()))
        self._output_plan = [(field, self._slot(name)) for field, name in self.OUTPUT_MAP.items()]
        # vector and scalar outputs apart: a vector is written through a view of its
        # variables, a scalar as a float; no test of which is which per value and step
        vectors = [(f, slot) for f, slot in self._output_plan if slot[1] is not None]
        scalars = [(f, slot) for f, slot in self._output_plan if slot[1] is None]
        self._vector_plan = [slot for _, slot in vectors]
        self._vector_values = _getter([f for f, _ in vectors])
        self._scalar_slots = [i for _, (i, _, _) in scalars]
        self._scalar_values = _getter([f for f, _ in scalars])
        self._out_views = None
        self._steps = 0

    def _reader(self, i: int, n: int | None, kind: str):
        """A call without arguments that reads an input variable as the core gets it."""
        x = self._x
        if n is not None:
            return x[i:i + n].copy               # a copy: the core may keep its inputs
        if kind == "string":
            s = self._s
            return lambda: s[i]
        if kind == "boolean":
            return lambda: bool(x[i])
        if kind == "integer":
            return lambda: int(round(x[i]))
        return lambda: float(x[i])

    def _slot(self, name: str):
        """(first value reference, length or None for a scalar, kind) of a variable."""
        if name == START_TIME:
            return None
        if name in self._index:
            i = self._index[name]
            return i, None, self._kind[i]
        i = self._index[f"{name}[1]"]
        n = 1
        while f"{name}[{n + 1}]" in self._index:
            n += 1
        return i, n, self._kind[i]

    # -- to implement ------------------------------------------------------------------------
    def parameters(self, period_s: float):
        """The core's parameters from the parameter values.

        Parameters
        ----------
        period_s : float
            The communication step the core will be stepped with, s: ``DEFAULT_STEP``
            during initialization, the actual step when ``PERIOD_DEPENDENT`` parameters
            are rebuilt at the first ``doStep``. Cores that take the step per call
            ignore it.
        """
        raise NotImplementedError

    # -- variable mapping --------------------------------------------------------------------
    def inputs(self, t: float):
        """The core's inputs from the input variables; ``t`` the step's start time, s."""
        values = [t if read is None else read() for read in self._readers]
        if self._positional:
            return self.INPUTS(*values)
        return self.INPUTS(**{field: v for (field, _), v in zip(self._input_plan, values)})

    def publish(self, outputs) -> None:
        """Write the core's outputs to the output variables.

        The views are fixed by the first outputs after (re)initialization: a core's
        output lengths are fixed by its parameters, and the unused tail of a longer
        vector variable is zeroed then, once.
        """
        if self._out_views is None:
            self._out_views = self._views_of(self._vector_values(outputs))
        for view, v in zip(self._out_views, self._vector_values(outputs)):
            view[...] = v
        if self._scalar_slots:
            x = self._x
            for i, v in zip(self._scalar_slots, self._scalar_values(outputs)):
                x[i] = float(v)

    def _views_of(self, values) -> list:
        out = []
        for v, (i, n, _) in zip(values, self._vector_plan):
            k = len(v)
            self._x[i + k:i + n] = 0.0
            out.append(self._x[i:i + k])
        return out

    # -- lifecycle ---------------------------------------------------------------------------
    def initialize(self) -> None:
        self.period_s = float(Fraction(self.DEFAULT_STEP))
        self.params = self.parameters(self.period_s)
        self.state, self.last_outputs = self.CORE.initial_state(self.params, self.inputs(0.0))
        self._steps = 0
        self._out_views = None              # new parameters may have other output lengths
        self.publish(self.last_outputs)

    def advance(self, t: float, h: float) -> None:
        if self.PERIOD_DEPENDENT and not self._steps and not math.isclose(h, self.period_s, rel_tol=1e-9):
            self.period_s = h
            self.params = self.parameters(h)
            self.state, _ = self.CORE.initial_state(self.params, self.inputs(t))
            self._out_views = None
        self.state, self.last_outputs = self.CORE.step(self.params, self.state, self.inputs(t), h)
        self._steps += 1
        self.publish(self.last_outputs)


class Fmi2Methods:
    """pythonfmu's FMI 2.0 value interface on top of ``VesAdapter``."""

    def get_real(self, vrs):
        return self._get_numbers(vrs).tolist()

    # on the values as Python floats: round() and bool() of a numpy scalar cost many
    # times theirs (a master gets the controller's safety code every step)
    def get_integer(self, vrs):
        return [int(round(v)) for v in self._get_numbers(vrs).tolist()]

    def get_boolean(self, vrs):
        return [bool(v) for v in self._get_numbers(vrs).tolist()]

    def get_string(self, vrs):
        return self._get_strings(vrs)

    def set_real(self, vrs, values):
        self._set_numbers(vrs, values, "real")

    def set_integer(self, vrs, values):
        self._set_numbers(vrs, values, "integer")

    def set_boolean(self, vrs, values):
        self._set_numbers(vrs, [1.0 if v else 0.0 for v in values], "boolean")

    def set_string(self, vrs, values):
        self._set_strings(vrs, values)


class Fmi3Methods:
    """pythonfmu3's FMI 3.0 value interface on top of ``VesAdapter`` (integers are Int32)."""

    def get_float64(self, vrs):
        return self._get_numbers(vrs).tolist()

    def get_int32(self, vrs):       # on Python floats, as Fmi2Methods.get_integer
        return [int(round(v)) for v in self._get_numbers(vrs).tolist()]

    def get_boolean(self, vrs):
        return [bool(v) for v in self._get_numbers(vrs).tolist()]

    def get_string(self, vrs):
        return self._get_strings(vrs)

    def set_float64(self, vrs, values):
        self._set_numbers(vrs, values, "real")

    def set_int32(self, vrs, values):
        self._set_numbers(vrs, values, "integer")

    def set_boolean(self, vrs, values):
        self._set_numbers(vrs, [1.0 if v else 0.0 for v in values], "boolean")

    def set_string(self, vrs, values):
        self._set_strings(vrs, values)



class ParameterValues:
    """A component's parameter values as its adapter reads them (``scalar``, ``integer``,
    ``boolean``, ``string``, ``vec``), from a mapping of values by variable name over the
    variable table's start values: the adapter's ``parameters()`` runs on it and builds the
    core's typed parameters with no FMI involved (:meth:`CoreAdapter.params_from`).

    A name the table does not have is refused (``KeyError``); a former name (an alias)
    stands for its variable; values set for inputs (start values) are ignored."""

    def __init__(self, adapter: type, values: Mapping[str, object]):
        self._adapter = adapter
        table: dict[str, Var] = {}
        for v in adapter.VARIABLES:
            for name in (v.name, *v.aliases):
                table[name] = v
        unknown = [n for n in values if n not in table]
        if unknown:
            raise KeyError(f"{adapter.__name__} has no variable {unknown[0]!r}")
        self._values = {table[n].name: value for n, value in values.items()}
        self._table = table

    def _get(self, name: str):
        if name in self._values:
            return self._values[name]
        return self._table[name].start

    def scalar(self, name: str) -> float:
        return float(self._get(name))

    def integer(self, name: str) -> int:
        return int(self._get(name))

    def boolean(self, name: str) -> bool:
        value = self._get(name)
        return value.strip().lower() in ("true", "1") if isinstance(value, str) else bool(value)

    def string(self, name: str) -> str:
        value = self._get(name)
        return "" if value is None else str(value)

    def vec(self, name: str, n: int) -> np.ndarray:
        return np.array([self.scalar(f"{name}[{i}]") for i in range(1, n + 1)], dtype=float)

    def __getattr__(self, name: str):      # the adapter's class constants (DEFAULT_STEP, ...)
        return getattr(self._adapter, name)
