"""The scenario as the master runs it: instances, connections, shared parameters, plots,
and the ``Scenario`` that holds them (built by :mod:`.build` from a specification)."""
from __future__ import annotations

import dataclasses
import os
import re
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from .. import output_files as outfiles
from ..conditions import Condition
from ..errors import Problem, Problems
from ..fmi import FmuFile, Variable
from ..limits import DEFAULT_LIMITS, Limits
from ..names import Ref
from ..resolver import ComponentResolver
from ..spec import ScenarioSpec
from ..timebase import ticks
from ..writers import WRITERS

#: s a single FMU call may take by default (``simulation.watchdog``; 0: no limit): far above
#: any sane step of the FMUs this project runs (a pythonfmu VES step takes well under 0.1 s)
DEFAULT_WATCHDOG_S = 60.0

MAX_WATCHDOG_S = 7 * 24 * 3600.0

#: Instance names every result format carries unchanged (CSV headers, MATLAB struct names).
INSTANCE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,62}")

INT32_MAX = 2**31 - 1


@dataclass
class Instance:
    name: str
    fmu: FmuFile
    component: str | None
    step: Fraction
    decimation: int = 1
    parameters: dict[str, object] = field(default_factory=dict)  #: scalar name -> value
    #: host the instance in a process of its own (``isolate``; :mod:`.proxy`)
    isolate: bool = False
    keys: dict[str, str] = field(default_factory=dict)  #: scalar name -> the scenario key that sets it
    step_source: str = "scenario"   #: where ``step`` came from (the scenario, or the FMU's default experiment)

    @property
    def variables(self) -> dict[str, Variable]:
        return self.fmu.variables

@dataclass(frozen=True)
class Connection:
    source: Ref
    target: Ref
    source_var: Variable
    target_var: Variable

    def __str__(self) -> str:
        return f"{self.source} -> {self.target}"

@dataclass(frozen=True)
class SharedParameter:
    """One value bound into parameters of several instances (``[parameters.<name>]``).

    The master only copies the value; what the parameters mean, and why they must agree,
    is the components' business (e.g. the legs' Kp and the controller's limit derived
    from it). SSP export writes the value into the parameter set of every instance it binds
    and the binding into the project's annotation of the system (master/ssp/export.py).
    """

    name: str
    value: object
    targets: tuple[Ref, ...]
    description: str = ""

@dataclass(frozen=True)
class Plot:
    file: str
    title: str
    ylabel: str
    signals: tuple[Ref, ...]
    labels: tuple[str, ...]
    difference: tuple[Ref, Ref] | None
    scale: float
    xlabel: str = "time [s]"

@dataclass(frozen=True)
class Scenario:
    """A validated scenario, what the master runs; never changed once built (a run into
    another folder gets its own, :meth:`for_output`; variants are made of :attr:`spec`)."""

    path: Path
    name: str
    text: str
    description: str
    start: Fraction
    stop: Fraction
    base_step: Fraction
    algorithm: str
    order: list[str]
    seed: int
    instances: dict[str, Instance]
    connections: list[Connection]
    shared: list[SharedParameter]
    record_interval: Fraction
    record: list[Ref]
    summarize: list[Ref]
    stop_conditions: list[Condition]
    stop_report: list[Ref]
    formats: list[str]
    directory: str | None
    plots: list[Plot]
    #: things that load but deserve attention (e.g. a deprecated variable name), file and key
    warnings: list[Problem] = field(default_factory=list)
    #: String parameters naming files the FMUs write (:mod:`.output_files`), as given
    output_files: list[outfiles.OutputFile] = field(default_factory=list)
    #: the output folder those files are resolved against (see :meth:`for_output`)
    output_folder: Path | None = None
    #: where relative FMU and data paths resolve (the scenario file's folder)
    folder: Path | None = None
    #: further folders FMUs may write into (``Limits.write_folders``)
    write_folders: tuple[str, ...] = ()
    #: s a single FMU call may take before the run ends as failed (``simulation.watchdog``; 0: none)
    watchdog: float = DEFAULT_WATCHDOG_S
    #: pace the run at this many simulated seconds per wall second (``simulation.real_time``;
    #: None: as fast as it goes; :mod:`master.pacing`)
    real_time: float | None = None
    #: where each step, the start and the stop came from ("scenario", an FMU's default experiment, ...)
    sources: dict[str, str] = field(default_factory=dict)
    #: outputs the default recording leaves out, each with the reason
    not_recorded: list[str] = field(default_factory=list)
    #: the specification it was built from (:mod:`.spec`): what variants are made of
    spec: "ScenarioSpec | None" = None

    @classmethod
    def from_spec(cls, spec: "ScenarioSpec", components: ComponentResolver | None = None,
                  limits: Limits = DEFAULT_LIMITS) -> "Scenario":
        """Validate a specification and build the runnable scenario; raise ``ScenarioError``
        listing every problem (each naming the specification's file and the key). Built-in
        components resolve through ``components`` or, without one, the registered resolver
        (as ``master.load``)."""
        if components is None:
            from ..resolver import default_resolver
            components = default_resolver()
        from .build import scenario_from_data
        return scenario_from_data(spec.to_dict(), spec.path, spec.text, components, base_dir=spec.base_dir,
                                  limits=limits, spec=spec)

    @property
    def default_output_folder(self) -> Path:
        """``output.directory`` (inside the scenario's folder) or ``results/<scenario name>``."""
        return default_output_folder(self.name, self.directory)

    def for_output(self, folder: str | Path, write_folders=None) -> "Scenario":
        """This scenario with the output-file parameters (:mod:`.output_files`) resolved
        against the run's output folder ``folder`` (a new scenario; this one is unchanged);
        raise ``ScenarioError`` if one leaves the folders a run may write to
        (``write_folders``, if given, replaces ``Limits.write_folders``). ``load`` resolves
        against the folder its limits name (default: the scenario's default); a run into
        another folder asks for its own before it starts."""
        writable = self.write_folders if write_folders is None else tuple(str(f) for f in write_folders)
        problems = Problems(str(self.path))
        resolved = outfiles.resolve(problems, self.output_files, Path(folder), self.folder or self.path.parent,
                                    writable, reserved_files(self.formats, self.plots), self.input_files())
        problems.raise_if_any()
        instances = {name: dataclasses.replace(inst, parameters=dict(inst.parameters))
                     for name, inst in self.instances.items()}
        from .files import apply_output_files
        apply_output_files(instances, self.output_files, resolved)
        return dataclasses.replace(self, instances=instances, output_folder=Path(folder), write_folders=writable)

    def input_files(self) -> dict[Path, str]:
        """Every file the run reads, by real path (:func:`input_files`)."""
        return input_files(self.path, self.instances, self.output_files)

    def output_paths(self) -> dict[str, str]:
        """``instance.variable`` -> the absolute path of each file the FMUs are told to write."""
        return {f.ref: str(self.instances[f.instance].parameters[f.variable]) for f in self.output_files
                if self.instances[f.instance].parameters.get(f.variable)}

    @property
    def n_ticks(self) -> int:
        return ticks(self.stop - self.start, self.base_step)

    @property
    def record_decimation(self) -> int:
        return ticks(self.record_interval, self.base_step)

    def variable(self, ref: Ref) -> Variable:
        return self.instances[ref.instance].variables[ref.variable]

    def values_to_set(self, name: str) -> dict[str, object]:
        """What the master sets on instance ``name`` before initialization: its parameters
        and start values (shared ones included), and the scenario seed for a ``seed``
        parameter it does not set."""
        inst = self.instances[name]
        values = dict(inst.parameters)
        seed = inst.variables.get("seed")
        if seed is not None and seed.causality == "parameter" and "seed" not in values:
            values["seed"] = self.seed
        return values


def default_output_folder(name: str, directory: str | None) -> Path:
    """Where a run writes unless told otherwise: ``output.directory`` or ``results/<name>``."""
    return Path(directory) if directory else Path("results") / name

def reserved_files(formats: list[str], plots: list[Plot]) -> list[str]:
    """The names a run uses in its output folder itself: results, manifest, plots, and the
    folder of the previous run's files (:mod:`.output_folder`)."""
    return ([WRITERS[f].file_name for f in formats if f in WRITERS] + ["manifest.json", "previous"]
            + [p.file for p in plots])

def input_files(path: Path, instances: dict[str, "Instance"],
                output_files: list[outfiles.OutputFile] = ()) -> dict[Path, str]:
    """Every file a run reads, by real path -> what it is: the scenario (an SSP archive and
    its sidecar), the FMUs, and the files String parameters name (data files; not the
    files FMUs are told to write)."""
    real = lambda p: Path(os.path.realpath(p))  # noqa: E731
    files = {real(path): f"the scenario {path}"}
    sidecar = Path(path).with_suffix(".toml")
    if Path(path).suffix.lower() == ".ssp" and sidecar.is_file():
        files[real(sidecar)] = f"the scenario's sidecar {sidecar}"
    declared = {(f.instance, f.variable) for f in output_files}
    for name, inst in instances.items():
        files.setdefault(real(inst.fmu.path), f"the FMU of instance '{name}'")
        for variable, value in inst.parameters.items():
            if (isinstance(value, str) and value and "\0" not in value and (name, variable) not in declared
                    and inst.variables[variable].kind == "string" and os.path.isfile(value)):
                files.setdefault(real(value), f"the file {name}.{variable} names")
    return files
