"""The two-probe scenario the sweep and isolation benchmarks run: probe ``a`` drives probe
``b`` at 1 kHz, both recorded (the probe component does almost nothing, so what is timed
is the master, the FMI calls and, hosted apart, the process boundary)."""
from __future__ import annotations


def probe_pair_toml(stop: float, isolate_a: bool = False) -> str:
    """The scenario's text, ``stop`` simulated seconds; ``isolate_a`` hosts ``a`` in its own process."""
    return f"""[simulation]
stop = {stop}
[instances.a]
component = "probe"
step = 0.001
{"isolate = true" if isolate_a else ""}
[instances.b]
component = "probe"
step = 0.001
[[connections]]
from = "a.y"
to = "b.u"
[record]
variables = ["a.y", "b.u_seen"]
"""
