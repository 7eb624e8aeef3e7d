"""Building a ``Scenario``: the section validators run over the scenario's data in turn,
every problem collected, the scenario refused with all of them or built."""
from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

from .. import output_files as outfiles
from ..errors import ScenarioError
from ..limits import DEFAULT_LIMITS, Limits
from ..resolver import ComponentResolver, domain_problems, domain_refinement, domain_warnings
from ..spec import ScenarioSpec
from ..timebase import format_time
from .collect import Collector, declared_instances, resolve_refs, str_list, subtable, time_value
from .connections import connections_of, shared_parameters_of
from .facts import check_facts
from .files import apply_output_files, output_files_of, output_folder_of
from .instances import instances_of
from .model import Scenario, input_files, reserved_files
from .recording import output_of, plots_of, record_of, with_shown_variables
from .simulation import (SIM_KEYS, base_step_of, check_the_grid, experiment_time, order_of, real_time_of,
                         simulation_settings, stop_conditions_of)

_log = logging.getLogger("master.scenario")

TOP_KEYS = {"simulation", "parameters", "instances", "connections", "record", "output", "plots"}

def load_scenario(path: str | Path, components: ComponentResolver | None = None,
                  limits: Limits = DEFAULT_LIMITS) -> Scenario:
    """Read and validate a scenario file; raise ``ScenarioError`` listing every problem.

    ``components`` resolves built-in component names to FMUs (:mod:`.resolver`); its
    ``check`` (if any) sees the scenario once the master's own checks pass. ``limits``
    (:mod:`.limits`) bound the file, its nesting and the run's ticks."""
    return Scenario.from_spec(ScenarioSpec.from_file(Path(path), limits), components, limits)

def scenario_from_data(data: dict, path: Path, text: str, components: ComponentResolver | None = None,
                       base_dir: Path | None = None, limits: Limits = DEFAULT_LIMITS,
                       spec: "ScenarioSpec | None" = None, refine: bool = True) -> Scenario:
    """Validate scenario data (the TOML structure, however it was obtained: a file, an SSP
    archive) and build the ``Scenario``; raise ``ScenarioError`` listing every problem.

    ``path`` names the scenario in problems and results, ``text`` is the faithful text
    kept for the manifest and its hash, ``base_dir`` (default: ``path``'s folder) is where
    relative FMU and data paths resolve. With ``refine`` the resolver may settle values
    from the whole scenario first (:func:`..resolver.domain_refinement`)."""
    path = Path(path)
    source = str(path)
    base_dir = path.parent if base_dir is None else Path(base_dir)
    c = Collector(source)
    c.unknown_keys(data, TOP_KEYS, "")

    sim = subtable(c, data, "simulation")
    c.unknown_keys(sim, SIM_KEYS, "simulation")
    start = time_value(c, sim, "simulation.start", sim.get("start"))
    stop = time_value(c, sim, "simulation.stop", sim.get("stop"))
    algorithm, seed, watchdog, isolate = simulation_settings(c, sim)
    real_time = real_time_of(c, sim)

    instances = instances_of(c, data, base_dir, components, isolate)
    c.broken_instances = declared_instances(data) - set(instances)
    sources = {f"instances.{n}.step": i.step_source for n, i in instances.items()}
    start, sources["simulation.start"] = experiment_time(c, "start", start, "start" in sim, instances)
    stop, sources["simulation.stop"] = experiment_time(c, "stop", stop, "stop" in sim, instances)
    if start is not None and stop is not None and stop <= start:
        c.add("simulation.stop", f"must be later than simulation.start ({format_time(start)} s)")
    base_step = base_step_of(c, sim, instances)
    order = order_of(c, sim, algorithm, instances)
    check_the_grid(c, start, stop, base_step, limits)

    connections = connections_of(c, data, instances)
    shared = shared_parameters_of(c, data, instances, base_dir)
    check_facts(c, instances, connections)
    record_interval, record, not_recorded = record_of(c, data, instances, base_step)
    summarize = [r for i, item in enumerate(str_list(c, subtable(c, data, "record"), "summarize", "record.summarize"))
                 for r in resolve_refs(c, f"record.summarize[{i}]", item, instances)]
    stop_conditions = stop_conditions_of(c, sim, instances)
    stop_report = [r for i, item in enumerate(str_list(c, sim, "stop_report", "simulation.stop_report"))
                   for r in resolve_refs(c, f"simulation.stop_report[{i}]", item, instances)]
    formats, directory = output_of(c, data, base_dir)
    plots = plots_of(c, data, instances)
    files = output_files_of(c, instances)
    output_folder = output_folder_of(c, path, directory, limits)
    resolved = outfiles.resolve(c, files, output_folder, base_dir, limits.write_folders,
                                reserved_files(formats, plots), input_files(path, instances, files))

    if c.problems:
        raise ScenarioError(c.problems)
    apply_output_files(instances, files, resolved)

    record = with_shown_variables(record, plots, stop_report, summarize)
    scenario = Scenario(
        path=path, name=path.stem, text=text, description=str(sim.get("description", "")),
        start=start, stop=stop, base_step=base_step, algorithm=algorithm, order=order, seed=seed,
        instances=instances, connections=connections, shared=shared, record_interval=record_interval,
        record=record, summarize=summarize, stop_conditions=stop_conditions, stop_report=stop_report,
        formats=formats, directory=directory, plots=plots, warnings=c.warnings, output_files=files,
        sources=sources, not_recorded=not_recorded,
        spec=spec if spec is not None else ScenarioSpec(data, path, base_dir, text),
        watchdog=float(watchdog), real_time=real_time,
        output_folder=output_folder, folder=base_dir, write_folders=tuple(str(f) for f in limits.write_folders))
    refined = domain_refinement(components, scenario) if refine else None
    if refined is not None:
        return scenario_from_data(refined.to_dict(), path, text, components, base_dir, limits, refined, refine=False)
    problems = domain_problems(components, scenario)
    if problems:
        raise ScenarioError(problems)
    warnings = c.warnings + domain_warnings(components, scenario)
    for w in warnings:
        _log.warning("%s", w)
    return dataclasses.replace(scenario, warnings=warnings) if len(warnings) > len(c.warnings) else scenario


# -- pieces -------------------------------------------------------------------------------
