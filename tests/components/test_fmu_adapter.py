"""The generic adapter (components/fmu_adapter.py CoreAdapter) on a toy core whose every
output says what the adapter handed it: the input mapping (vectors, scalars of each kind,
the step's start time), the output mapping (vectors, scalars, a short vector padded with
zeros), and the rebuild of period-dependent parameters at the first step only. Exact
comparisons: the adapter copies values, it computes nothing."""
from __future__ import annotations

import types
from typing import NamedTuple

import numpy as np
import pytest

from components.fmu_adapter import START_TIME, CoreAdapter, Var, vector


class In(NamedTuple):
    t: float
    u: np.ndarray
    gain: float
    on: bool
    count: int


class Out(NamedTuple):
    y: np.ndarray
    t: float
    flag: bool
    n: int


def _outputs(params, inputs, k):
    return Out(y=inputs.u[:params["n"]] * inputs.gain, t=inputs.t, flag=inputs.on, n=inputs.count + k)


TOY = types.SimpleNamespace(
    initial_state=lambda params, inputs: (0, _outputs(params, inputs, 0)),
    step=lambda params, state, inputs, h: (state + 1, _outputs(params, inputs, state + 1)),
)


class Toy(CoreAdapter):
    DEFAULT_STEP = "1/100"
    VARIABLES = [
        Var("n", "integer", "parameter", "Outputs used", start=3),
        *vector("u", 3, "real", "input", "Input", start=0.0),
        Var("gain", "real", "input", "Gain", start=2.0),
        Var("on", "boolean", "input", "Flag", start=False),
        Var("count", "integer", "input", "Count", start=0),
        *vector("y", 3, "real", "output", "u * gain, first n"),
        Var("t_seen", "real", "output", "Start time the core was given"),
        Var("flag", "boolean", "output", "on"),
        Var("steps", "integer", "output", "count + steps"),
    ]
    CORE = TOY
    INPUTS = In
    INPUT_MAP = {"t": START_TIME, "u": "u", "gain": "gain", "on": "on", "count": "count"}
    OUTPUT_MAP = {"y": "y", "t": "t_seen", "flag": "flag", "n": "steps"}
    PERIOD_DEPENDENT = True

    def parameters(self, period_s):
        self.built_for = getattr(self, "built_for", []) + [period_s]
        return {"n": self.integer("n")}


def _values(a, names):
    return [a._x[a._index[n]] for n in names]


def test_inputs_and_outputs_are_mapped_and_short_vectors_padded():
    a = Toy()
    a.enter_initialization_mode()
    a._set_numbers([a._index[f"u[{i}]"] for i in (1, 2, 3)] + [a._index["gain"]], [1.0, 2.0, 3.0, 0.5], "real")
    a._set_numbers([a._index["on"]], [1.0], "boolean")
    a._set_numbers([a._index["count"]], [4.0], "integer")
    a.exit_initialization_mode()
    assert _values(a, ["y[1]", "y[2]", "y[3]", "t_seen", "flag", "steps"]) == [0.5, 1.0, 1.5, 0.0, 1.0, 4.0]
    a.do_step(0.25, 0.01)
    assert _values(a, ["t_seen", "steps"]) == [0.25, 5.0]
    # fewer outputs than slots: the tail is zero, also after a re-initialization that had more
    a.enter_initialization_mode()
    a._set_numbers([a._index["n"]], [1.0], "integer")
    a.exit_initialization_mode()
    assert _values(a, ["y[1]", "y[2]", "y[3]"]) == [0.5, 0.0, 0.0]
    a.do_step(0.0, 0.01)
    assert _values(a, ["y[1]", "y[2]", "y[3]"]) == [0.5, 0.0, 0.0]


def test_period_dependent_parameters_are_rebuilt_at_the_first_step_only():
    a = Toy()
    a.enter_initialization_mode()
    a.exit_initialization_mode()
    assert a.built_for == [0.01]                 # DEFAULT_STEP during initialization
    a.do_step(0.0, 0.02)
    assert a.built_for == [0.01, 0.02] and a.period_s == 0.02
    a.do_step(0.02, 0.02)
    a.do_step(0.04, 0.05)                        # later changes are the core's to refuse
    assert a.built_for == [0.01, 0.02]


def test_a_mapping_to_an_unknown_variable_fails_when_the_adapter_is_made():
    class Bad(Toy):
        OUTPUT_MAP = {"y": "nope"}
    with pytest.raises(KeyError):
        Bad()
