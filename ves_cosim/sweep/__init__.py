"""Sweeps: one scenario run over many variants, on local processes or a Dask cluster.

A sweep file (TOML, ``sweeps/*.toml``; README "Sweeps") names a base scenario, the overrides
every run gets, the points (a grid, a list of cases, seeded random samples, or their
product), the metrics each run yields, the plots and the boundaries to report. Every
variant is :meth:`master.spec.ScenarioSpec.with_overrides` of the base scenario's
specification; nothing edits scenario text.

- :mod:`.spec`: the sweep file's reader and validator (every problem at once, each naming
  the file and the key), including the overrides checked against the scenario they make;
- :mod:`.points`: the points a sweep file declares;
- :mod:`.metrics`: what a run yields (peak, RMS, final value, the growth rate of an
  envelope, a comparison against a reference run);
- :mod:`.task`: one run as a task: its key (the hash of its specification, its FMUs and
  data files and the package version), the run into its own folder, its record;
- :mod:`.worker`: the process that runs tasks one after another (imports and FMU
  extraction paid once), and its handle in the process that dispatches them;
- :mod:`.local` and :mod:`.dask_backend`: where the tasks run;
- :mod:`.summary`: the summary table, the plots and the boundaries;
- :mod:`.command`: ``ves-cosim sweep``.
"""
from __future__ import annotations

__all__ = ["SweepFile", "read_sweep"]


def __getattr__(name: str):
    """``SweepFile`` and ``read_sweep`` from :mod:`.spec`, imported on first use: the command
    line imports :mod:`.command` to declare ``ves-cosim sweep`` for every command it runs."""
    if name in __all__:
        from . import spec
        return getattr(spec, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
