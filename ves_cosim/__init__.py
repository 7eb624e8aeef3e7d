"""The VES co-simulation application: what knows both the FMI master and the physics.

- :mod:`.cli` the ``ves-cosim`` command;
- :mod:`.builders` the FMU builders (pythonfmu, pythonfmu3, the native C twin);
- :mod:`.components` the component resolver the master finds through its entry point
  (built-in component names -> built FMUs) and :mod:`.checks` the scenario rules that
  need the physics (parameters that must agree across instances);
- :mod:`.regression` the golden results of every scenario;
- :mod:`.tables` the generated FMU variable tables of ``docs/fmus.md``.

The layers and what each may import: ``docs/ARCHITECTURE.md``.
"""
