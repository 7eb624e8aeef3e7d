"""Hostile and malformed scenario files: every one refused with exit 2, one clear message
naming the file and the key, no traceback, and ``validate`` and ``run`` agree."""
from __future__ import annotations

import pytest

from ves_cosim.cli import main

GOOD = """[simulation]
stop = 0.05
base_step = "0.01"

[instances.a]
component = "probe"
step = "0.01"

[instances.b]
component = "probe"
step = "0.01"

[[connections]]
from = "a.y"
to = "b.u"
"""


def good(old: str = "", new: str = "") -> str:
    if not old:
        return GOOD
    assert GOOD.count(old) == 1, old
    return GOOD.replace(old, new)


def append(text: str) -> str:
    return GOOD + "\n" + text + "\n"


#: (case id, file content (str or bytes), the key the message must name)
CASES = [
    # syntax and encoding
    ("not toml", "[simulation\nstop = 1", ""),
    ("binary", bytes(range(256)) * 4, ""),
    ("latin-1 text", GOOD.replace('stop = 0.05', 'description = "caf\xe9"\nstop = 0.05').encode("latin-1"), ""),
    ("utf-16", GOOD.encode("utf-16"), ""),
    ("empty file", "", "simulation.stop"),
    ("deep nesting", "x = " + "[" * 5000 + "]" * 5000 + "\n" + GOOD, ""),
    ("deep tables", "[" + ".".join(["t"] * 3000) + "]\n" + GOOD, ""),
    ("huge integer", good("stop = 0.05", "stop = " + "9" * 5000), "cannot be read as TOML"),
    ("huge numeric string", good('base_step = "0.01"', 'base_step = "0.' + "0" * 5000 + '1"'), "simulation.base_step"),
    ("huge decimal stop", good("stop = 0.05", 'stop = "1' + "0" * 400 + '"'), "simulation.stop"),
    # time base
    ("negative step", good('step = "0.01"\n\n[instances.b]', 'step = "-0.01"\n\n[instances.b]'), "instances.a.step"),
    ("zero step", good('step = "0.01"\n\n[instances.b]', 'step = 0\n\n[instances.b]'), "instances.a.step"),
    ("step not on the base", good('step = "0.01"\n\n[instances.b]', 'step = "0.015"\n\n[instances.b]'), "instances.a.step"),
    ("zero base step", good('base_step = "0.01"', 'base_step = 0'), "simulation.base_step"),
    ("picosecond base step", good('base_step = "0.01"', 'base_step = "3e-12"'), "simulation"),
    ("stop before start", good("stop = 0.05", "start = 1\nstop = 0.05"), "simulation.stop"),
    ("stop too large", good("stop = 0.05", "stop = 1e15"), "simulation.stop"),
    ("stop inf", good("stop = 0.05", "stop = inf"), "simulation.stop"),
    ("stop nan", good("stop = 0.05", "stop = nan"), "simulation.stop"),
    ("stop a string", good("stop = 0.05", 'stop = "soon"'), "simulation.stop"),
    ("stop a boolean", good("stop = 0.05", "stop = true"), "simulation.stop"),
    ("record interval off the grid", append('[record]\ninterval = "0.015"'), "record.interval"),
    ("incommensurate steps", good('base_step = "0.01"\n', "").replace(
        'step = "0.01"\n\n[instances.b]', 'step = "0.010000001"\n\n[instances.b]'), "simulation.base_step"),
    # keys and types
    ("unknown top key", append("[simulaton]\nstop = 1"), "simulaton"),
    ("unknown simulation key", good("stop = 0.05", "stop = 0.05\nalgoritm = \"jacobi\""), "simulation.algoritm"),
    ("unknown algorithm", good("stop = 0.05", 'stop = 0.05\nalgorithm = "magic"'), "simulation.algorithm"),
    ("seed negative", good("stop = 0.05", "stop = 0.05\nseed = -1"), "simulation.seed"),
    ("seed too large", good("stop = 0.05", "stop = 0.05\nseed = 4294969320"), "simulation.seed"),
    ("seed a float", good("stop = 0.05", "stop = 0.05\nseed = 1.5"), "simulation.seed"),
    ("simulation not a table", good("[simulation]\nstop = 0.05\nbase_step = \"0.01\"\n", "simulation = 3\n"), "simulation"),
    ("instances not a table", "[simulation]\nstop = 1\ninstances = 5\n", "instances"),
    ("no instances", "[simulation]\nstop = 1\n", "instances"),
    # instances
    ("empty instance name", good("[instances.b]", '[instances.""]'), "instances"),
    ("instance name with a dot", good("[instances.b]", '[instances."b.c"]'), "instances"),
    ("instance name with a newline", good("[instances.b]", '[instances."b\\nc"]'), "instances"),
    ("instance name with a comma and quote", good("[instances.b]", '[instances."b,\\"c"]'), "instances"),
    ("instance names differing in - and _", good("[instances.b]", '[instances.a-1]\ncomponent = "probe"\nstep = "0.01"\n[instances.a_1]\ncomponent = "probe"\nstep = "0.01"\n[instances.b]'), "instances"),
    ("both component and fmu", good('component = "probe"\nstep = "0.01"\n\n[instances.b]', 'component = "probe"\nfmu = "x.fmu"\nstep = "0.01"\n\n[instances.b]'), "instances.a"),
    ("unknown component", good('component = "probe"\nstep = "0.01"\n\n[instances.b]', 'component = "prob"\nstep = "0.01"\n\n[instances.b]'), "instances.a.component"),
    ("missing fmu file", good('component = "probe"\nstep = "0.01"\n\n[instances.b]', 'fmu = "nowhere.fmu"\nstep = "0.01"\n\n[instances.b]'), "instances.a.fmu"),
    ("fmu is not a zip", good('component = "probe"\nstep = "0.01"\n\n[instances.b]', 'fmu = "scenario.toml"\nstep = "0.01"\n\n[instances.b]'), "instances.a.fmu"),
    ("fmu name with a backslash", good('component = "probe"\nstep = "0.01"\n\n[instances.b]', 'fmu = "a\\\\b.fmu"\nstep = "0.01"\n\n[instances.b]'), "instances.a.fmu"),
    ("unknown fmi version", good('component = "probe"\nstep = "0.01"\n\n[instances.b]', 'component = "probe"\nfmi = "4.0"\nstep = "0.01"\n\n[instances.b]'), "instances.a.fmi"),
    ("unknown instance key", good('component = "probe"\nstep = "0.01"\n\n[instances.b]', 'component = "probe"\nstpe = "0.01"\nstep = "0.01"\n\n[instances.b]'), "instances.a.stpe"),
    # parameters and start values
    ("unknown parameter", append("[instances.a.parameters]\ngian = 1.0"), "instances.a.parameters.gian"),
    ("parameter wrong type", append('[instances.a.parameters]\ngain = "high"'), "instances.a.parameters.gain"),
    ("integer parameter a float", append("[instances.a.parameters]\nfail_at_step = 1.5"), "instances.a.parameters.fail_at_step"),
    ("integer parameter beyond 32 bits", append("[instances.a.parameters]\nfail_at_step = 4294969320"), "instances.a.parameters.fail_at_step"),
    ("parameter is an output", append("[instances.a.parameters]\ny = 1.0"), "instances.a.parameters.y"),
    ("start value of a parameter", append("[instances.a.start]\ngain = 1.0"), "instances.a.start.gain"),
    ("parameter nan", append("[instances.a.parameters]\ngain = nan"), "instances.a.parameters.gain"),
    ("wrong number of vector values", append('[instances.a.parameters]\n"gain[1:2]" = [1.0, 2.0]'), "instances.a.parameters"),
    ("shared parameter bound twice", append('[parameters.g]\nvalue = 1.0\nbind = ["a.gain", "a.gain"]'), "parameters.g.bind"),
    ("shared parameter unknown target", append('[parameters.g]\nvalue = 1.0\nbind = ["a.gane"]'), "parameters.g.bind"),
    # connections
    ("connection from an input", append('[[connections]]\nfrom = "a.u"\nto = "b.flag"'), "connections[1]"),
    ("output used as input", append('[[connections]]\nfrom = "b.y"\nto = "a.y"'), "connections[1]"),
    ("input driven twice", append('[[connections]]\nfrom = "a.u_seen"\nto = "b.u"'), "connections[1]"),
    ("type mismatch", append('[[connections]]\nfrom = "a.y"\nto = "b.flag"'), "connections[1]"),
    ("unknown connection variable", append('[[connections]]\nfrom = "a.yy"\nto = "a.u"'), "connections[1].from"),
    ("connection not a table", append('connections = 3'), "connections"),
    ("range length mismatch", append('[[connections]]\nfrom = "a.y"\nto = "b.u[1:2]"'), "connections[1]"),
    # record, stop conditions, output, plots
    ("recorded variable missing", append('[record]\nvariables = ["a.nothing"]'), "record.variables[0]"),
    ("recorded string", append('[record]\nvariables = ["a.gain", 3]'), "record.variables"),
    ("stop condition malformed", good("stop = 0.05", 'stop = 0.05\nstop_when = ["a.y >> 3"]'), "simulation.stop_when[0]"),
    ("stop condition on a vector", good("stop = 0.05", 'stop = 0.05\nstop_when = ["a.zz == 1"]'), "simulation.stop_when[0]"),
    ("unknown format", append('[output]\nformats = ["xlsx"]'), "output.formats"),
    ("output directory escapes", append('[output]\ndirectory = "../../../elsewhere"'), "output.directory"),
    ("output directory absolute", append('[output]\ndirectory = "/etc/ves"'), "output.directory"),
    ("plot file with a path", append('[[plots]]\nfile = "../x.png"\nsignals = ["a.y"]'), "plots[0].file"),
    ("plot title matplotlib cannot parse", append('[[plots]]\nfile = "x.png"\ntitle = "$\\\\frac{"\nsignals = ["a.y"]'), "plots[0].title"),
    ("plot label matplotlib cannot parse", append('[[plots]]\nfile = "x.png"\nsignals = ["a.y"]\nlabels = ["$^$"]'), "plots[0].labels"),
    ("plot without signals", append('[[plots]]\nfile = "x.png"'), "plots[0]"),
]


@pytest.mark.parametrize("case,content,key", CASES, ids=[c[0] for c in CASES])
def test_a_hostile_scenario_is_refused_cleanly(case, content, key, tmp_path, capsys):
    path = tmp_path / "scenario.toml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    out = tmp_path / "out"
    codes = [main(["validate", str(path)]), main(["run", str(path), "--out", str(out), "-q"])]
    err = capsys.readouterr().err
    assert codes == [2, 2], (codes, err)
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if line.startswith("ves-cosim: ")]
    assert lines and all(str(path) in line or line.startswith("ves-cosim: ") for line in lines)
    assert str(path) in err, err
    assert key in err, err
    assert not out.exists()
