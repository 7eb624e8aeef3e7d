"""SSP 1.0 archives: export a scenario as one, and load one (ours or another tool's) as a
scenario.

**Export** (``export_ssp``, ``ves-cosim export-ssp``) writes a standard SSP 1.0 archive:

- ``SystemStructure.ssd``: one ``ssd:System`` named after the scenario; one
  ``ssd:Component`` per instance (``application/x-fmu-sharedlibrary``, source
  ``resources/<file>.fmu``) with a connector for every input, output and parameter of its
  FMU (``ssc:Real unit=...``, ``ssc:Integer``, ``ssc:Boolean``, ``ssc:String``); one
  ``ssd:Connection`` per scalar connection (ranges expanded); ``ssd:Units`` with the base
  units of every unit a connector uses, as the FMUs define them; ``ssd:DefaultExperiment``
  with start and stop time;
- ``resources/*.fmu``: the FMUs (each distinct file once);
- ``resources/<instance>.ssv``: the parameter and input start values the scenario sets
  (and the scenario seed for an FMU with a ``seed`` parameter), bound to the component by
  ``ssd:ParameterBindings``;
- step sizes twice: libcosim's annotations (type ``com.opensimulationplatform``:
  ``osp:Algorithm/osp:FixedStepAlgorithm baseStepSize`` in the DefaultExperiment and
  ``osp:StepSizeHint value`` per component, the element names and attributes libcosim's
  SSP parser reads), and our own (type ``org.ves-cosim``, see ``VES_NS``) with the exact
  rational steps, the base step, algorithm, order, seed, record, stop conditions, output
  and plots, so that running the archive reproduces the scenario bit for bit.

Every SSD and SSV written is validated against the SSP 1.0 XML schemas fmpy ships.

The annotations, in the ``ssd:DefaultExperiment`` (each ``ssc:Annotation`` holds one
element, as the schema requires)::

    <ssd:DefaultExperiment startTime="0.0" stopTime="3.0">
      <ssd:Annotations>
        <ssc:Annotation type="com.opensimulationplatform">
          <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.0003448275862068965"/></osp:Algorithm>
        </ssc:Annotation>
        <ssc:Annotation type="org.ves-cosim">
          <ves:Simulation version="1" start="0" stop="3" baseStep="1/2900" algorithm="jacobi"
                          seed="0" description="...">
            <ves:Order><ves:Instance name="..."/></ves:Order>          (gauss-seidel only)
            <ves:StopWhen condition="controller.safety.ok == false"/>   (any number)
            <ves:StopReport variable="controller.safety.code"/>        (any number)
            <ves:Record interval="0.01"><ves:Variable name="controller.command.pose[1]"/>...</ves:Record>
            <ves:Output formats="csv mat" directory="..."/>
            <ves:Plot file="z.png" title="..." ylabel="..." xlabel="..." scale="1.0">
              <ves:Signal name="..." label="..."/>  <ves:Difference a="..." b="..."/>
            </ves:Plot>
          </ves:Simulation>
        </ssc:Annotation>
      </ssd:Annotations>
    </ssd:DefaultExperiment>

and in every ``ssd:Component``::

    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform"><osp:StepSizeHint value="0.01"/></ssc:Annotation>
      <ssc:Annotation type="org.ves-cosim">
        <ves:Instance step="0.01" decimation="29" fmiVersion="2.0" component="controller"/>
      </ssc:Annotation>
    </ssd:Annotations>

with ``xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"`` and
``xmlns:ves="urn:ves-cosim:ssp-annotations:1"``. Times in ours are exact: ``"1/2900"``
or an exact decimal, read as in scenarios; ``decimation`` and ``component`` are
informative (the archive's FMU is run, whatever the component's sources are now).

The **sidecar** ``X.toml`` beside ``X.ssp`` (only for archives without our annotation) is
a scenario file without FMUs, parameters and connections, all keys optional::

    [simulation]            # start, stop, base_step, algorithm, order, seed, description,
    stop = 3                #   stop_when, stop_report: as in a scenario
    base_step = "1/2900"
    [instances.actuators]   # one table per ssd:Component name, with only:
    step = "1/2900"
    [record]                # interval, variables: as in a scenario
    [output]                # formats, directory
    [[plots]]               # as in a scenario

**Loading** (``load_ssp``; ``master.load`` and ``ves-cosim run`` on a ``.ssp``) turns an
archive into a normal ``Scenario``: the archive is extracted to a private temporary
directory, an equivalent scenario is assembled from the SSD, the SSV files and the
annotations, and it goes through the same whole-graph validation as a TOML scenario
(``load_scenario``). Every setting is taken from the first of these that has it:

1. our ``org.ves-cosim`` annotation;
2. a sidecar TOML file next to the archive (``X.toml`` for ``X.ssp``, see ``SIDECAR_KEYS``),
   read only when the archive has no ``org.ves-cosim`` annotation (so the scenario an
   archive was exported from, lying beside it, is never mistaken for its sidecar);
3. libcosim's ``com.opensimulationplatform`` annotations (base step, step size hints);
4. the SSD's ``DefaultExperiment`` (start, stop) and each FMU's ``DefaultExperiment``
   ``stepSize``.

Step sizes given as floating-point numbers (everything but our annotation and the
sidecar) are read as the simplest fraction that rounds to the same double, so the
``0.0003448275862068965`` an FMU declares is 1/2900 s.

Refused, each with one message naming the archive, the file inside it, the line and the
element: malformed XML, a dangling connection (unknown component or connector), an FMU
missing from the archive, connected connectors with different units (the master does not
convert), an FMU that is not a co-simulation FMU, and the SSP features this master does
not implement (nested systems, signal dictionaries, transformations, parameter mappings,
prefixed bindings, connections to system connectors).
"""
from __future__ import annotations

import json
import re
import shutil
import tempfile
import tomllib
import weakref
import zipfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlparse

from lxml import etree

from .errors import Problem, ScenarioError
from .fmi import FmuFile, Variable
from .names import suggest
from .resolver import ComponentResolver
from .scenario import Scenario, load_scenario
from .timebase import format_time, rational

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
#: libcosim's annotation type; its SSP parser matches element names by prefix, so the
#: prefix must be ``osp`` (the namespace URI is the one OSP's own examples use)
OSP_TYPE = "com.opensimulationplatform"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
#: our annotation type and namespace
VES_TYPE = "org.ves-cosim"
VES_NS = "urn:ves-cosim:ssp-annotations:1"
NS = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS, "osp": OSP_NS, "ves": VES_NS}

SSD_NAME = "SystemStructure.ssd"
FMU_MIME = "application/x-fmu-sharedlibrary"
SSV_MIME = "application/x-ssp-parameter-set"

#: What a sidecar ``X.toml`` next to ``X.ssp`` may contain: the scenario format without
#: FMUs, parameters and connections (those are in the archive).
SIDECAR_KEYS = {
    "simulation": {"description", "start", "stop", "base_step", "algorithm", "order", "seed",
                   "stop_when", "stop_report"},
    "instances": {"step"},
    "record": {"interval", "variables"},
    "output": {"formats", "directory"},
    "plots": None,   # [[plots]] as in a scenario
}

_SCHEMAS: dict[str, etree.XMLSchema] = {}


# -- schemas --------------------------------------------------------------------------------

def schema_dir() -> Path:
    """The SSP 1.0 XML schemas fmpy ships."""
    import fmpy
    return Path(fmpy.__file__).parent / "ssp" / "schema"


def schema(kind: str) -> etree.XMLSchema:
    """The XML Schema 1.0 validator of ``kind`` "ssd" or "ssv"."""
    if kind not in _SCHEMAS:
        name = {"ssd": "SystemStructureDescription.xsd", "ssv": "SystemStructureParameterValues.xsd"}[kind]
        _SCHEMAS[kind] = etree.XMLSchema(etree.parse(str(schema_dir() / name)))
    return _SCHEMAS[kind]


def schema_errors(xml: bytes, kind: str) -> list[str]:
    """Schema violations of one SSD or SSV document ([] if valid)."""
    doc = etree.fromstring(xml)
    s = schema(kind)
    if s.validate(doc):
        return []
    return [f"line {e.line}: {e.message}" for e in s.error_log]


def validate_archive(path: str | Path) -> dict[str, list[str]]:
    """Schema violations of every ``.ssd`` and ``.ssv`` file in an archive, by file name."""
    out = {}
    with zipfile.ZipFile(path) as z:
        for name in z.namelist():
            if name.endswith(".ssd"):
                out[name] = schema_errors(z.read(name), "ssd")
            elif name.endswith(".ssv"):
                out[name] = schema_errors(z.read(name), "ssv")
    return out


# -- export ---------------------------------------------------------------------------------

_SSC_TYPE = {"real": "Real", "integer": "Integer", "boolean": "Boolean", "string": "String"}
_KINDS = {"input": "input", "output": "output", "parameter": "parameter",
          "calculatedParameter": "calculatedParameter"}
_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def effective_values(scenario: Scenario, name: str) -> dict[str, object]:
    """The values the master sets on an instance before initialization: its parameters and
    start values, and the scenario seed for a ``seed`` parameter it does not set (as
    ``master.execution`` does)."""
    inst = scenario.instances[name]
    values = dict(inst.parameters)
    seed = inst.variables.get("seed")
    if seed is not None and seed.causality == "parameter" and "seed" not in values:
        values["seed"] = scenario.seed
    return values


def connectors(inst) -> list[Variable]:
    """The variables an instance shows as SSP connectors: inputs, outputs, parameters."""
    return [v for v in inst.variables.values() if v.causality in _KINDS]


def fmu_file_names(scenario: Scenario) -> dict[str, str]:
    """Instance -> file name in ``resources/``; one file per distinct FMU."""
    by_hash: dict[str, str] = {}
    taken: set[str] = set()
    names = {}
    for name, inst in scenario.instances.items():
        digest = inst.fmu.sha256
        if digest not in by_hash:
            if inst.component:
                stem = inst.component + ("" if inst.fmu.fmi_version == "2.0" else "-fmi3")
            else:
                stem = _safe(inst.fmu.path.stem)
            file, i = f"{stem}.fmu", 2
            while file in taken:
                file, i = f"{stem}-{i}.fmu", i + 1
            taken.add(file)
            by_hash[digest] = file
        names[name] = by_hash[digest]
    return names


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text) or "_"


def _num(value: float) -> str:
    """A double as xs:double text that reads back to the same double."""
    v = float(value)
    if v != v:
        return "NaN"
    if v in (float("inf"), float("-inf")):
        return "INF" if v > 0 else "-INF"
    return repr(v)


def _value_element(parent, prefix_ns: str, var: Variable, value) -> None:
    tag = {"real": "Real", "integer": "Integer", "boolean": "Boolean", "string": "String"}[var.kind]
    if var.kind == "real":
        text = _num(value)
    elif var.kind == "integer":
        text = str(int(value))
    elif var.kind == "boolean":
        text = "true" if value else "false"
    else:
        text = str(value)
    etree.SubElement(parent, f"{{{prefix_ns}}}{tag}", value=text)


def ssv_document(scenario: Scenario, name: str) -> bytes | None:
    """The parameter set of one instance (None if it sets nothing)."""
    values = effective_values(scenario, name)
    if not values:
        return None
    inst = scenario.instances[name]
    root = etree.Element(f"{{{SSV_NS}}}ParameterSet", nsmap={"ssv": SSV_NS, "ssc": SSC_NS},
                         version="1.0", name=name)
    params = etree.SubElement(root, f"{{{SSV_NS}}}Parameters")
    for var_name, value in values.items():
        p = etree.SubElement(params, f"{{{SSV_NS}}}Parameter", name=var_name)
        _value_element(p, SSV_NS, inst.variables[var_name], value)
    return _serialize(root)


def ssd_document(scenario: Scenario, fmu_names: dict[str, str], ssv_names: dict[str, str]) -> bytes:
    """SystemStructure.ssd of a scenario."""
    from importlib.metadata import version
    sc = scenario
    root = etree.Element(f"{{{SSD_NS}}}SystemStructureDescription",
                         nsmap={"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS, "osp": OSP_NS, "ves": VES_NS},
                         version="1.0", name=sc.name,
                         generationTool=f"ves-cosim {version('ves-cosim')}")
    if sc.description:
        root.set("description", sc.description)
    system = etree.SubElement(root, f"{{{SSD_NS}}}System", name=sc.name)
    elements = etree.SubElement(system, f"{{{SSD_NS}}}Elements")
    units: dict[str, object] = {}
    for name, inst in sc.instances.items():
        comp = etree.SubElement(elements, f"{{{SSD_NS}}}Component", name=name, type=FMU_MIME,
                                source=f"resources/{fmu_names[name]}", implementation="CoSimulation")
        cons = etree.SubElement(comp, f"{{{SSD_NS}}}Connectors")
        defs = {u.name: u for u in inst.fmu.model_description.unitDefinitions}
        for v in connectors(inst):
            c = etree.SubElement(cons, f"{{{SSD_NS}}}Connector", name=v.name, kind=_KINDS[v.causality])
            if v.description:
                c.set("description", v.description)
            t = etree.SubElement(c, f"{{{SSC_NS}}}{_SSC_TYPE[v.kind]}")
            if v.kind == "real" and v.unit:
                t.set("unit", v.unit)
                if v.unit in defs and v.unit not in units:
                    units[v.unit] = defs[v.unit]
        if name in ssv_names:
            bindings = etree.SubElement(comp, f"{{{SSD_NS}}}ParameterBindings")
            etree.SubElement(bindings, f"{{{SSD_NS}}}ParameterBinding", type=SSV_MIME,
                             source=f"resources/{ssv_names[name]}")
        notes = etree.SubElement(comp, f"{{{SSD_NS}}}Annotations")
        osp = etree.SubElement(notes, f"{{{SSC_NS}}}Annotation", type=OSP_TYPE)
        etree.SubElement(osp, f"{{{OSP_NS}}}StepSizeHint", value=_num(float(inst.step)))
        ves = etree.SubElement(notes, f"{{{SSC_NS}}}Annotation", type=VES_TYPE)
        attrs = {"step": format_time(inst.step), "decimation": str(inst.decimation),
                 "fmiVersion": inst.fmu.fmi_version}
        if inst.component:
            attrs["component"] = inst.component
        etree.SubElement(ves, f"{{{VES_NS}}}Instance", attrs)
    if sc.connections:
        conns = etree.SubElement(system, f"{{{SSD_NS}}}Connections")
        for con in sc.connections:
            etree.SubElement(conns, f"{{{SSD_NS}}}Connection",
                             startElement=con.source.instance, startConnector=con.source.variable,
                             endElement=con.target.instance, endConnector=con.target.variable)
    if units:
        ue = etree.SubElement(root, f"{{{SSD_NS}}}Units")
        for uname in sorted(units):
            u = etree.SubElement(ue, f"{{{SSC_NS}}}Unit", name=uname)
            b = etree.SubElement(u, f"{{{SSC_NS}}}BaseUnit")
            base = units[uname].baseUnit
            if base is not None:
                for k in _BASE_UNITS:
                    if getattr(base, k, 0):
                        b.set(k, str(int(getattr(base, k))))
                if base.factor != 1.0:
                    b.set("factor", _num(base.factor))
                if base.offset != 0.0:
                    b.set("offset", _num(base.offset))
    de = etree.SubElement(root, f"{{{SSD_NS}}}DefaultExperiment",
                          startTime=_num(float(sc.start)), stopTime=_num(float(sc.stop)))
    notes = etree.SubElement(de, f"{{{SSD_NS}}}Annotations")
    osp = etree.SubElement(notes, f"{{{SSC_NS}}}Annotation", type=OSP_TYPE)
    alg = etree.SubElement(osp, f"{{{OSP_NS}}}Algorithm")
    etree.SubElement(alg, f"{{{OSP_NS}}}FixedStepAlgorithm", baseStepSize=_num(float(sc.base_step)))
    ves = etree.SubElement(notes, f"{{{SSC_NS}}}Annotation", type=VES_TYPE)
    ves.append(_ves_simulation(sc))
    return _serialize(root)


def _ves_simulation(sc: Scenario):
    """Our annotation: everything of the scenario that SSP has no place for, exactly."""
    e = etree.Element(f"{{{VES_NS}}}Simulation", version="1", start=format_time(sc.start),
                      stop=format_time(sc.stop), baseStep=format_time(sc.base_step),
                      algorithm=sc.algorithm, seed=str(sc.seed))
    if sc.description:
        e.set("description", sc.description)
    sub = lambda parent, tag, **kw: etree.SubElement(parent, f"{{{VES_NS}}}{tag}", kw)  # noqa: E731
    if sc.algorithm == "gauss-seidel":
        order = sub(e, "Order")
        for n in sc.order:
            sub(order, "Instance", name=n)
    for cond in sc.stop_conditions:
        sub(e, "StopWhen", condition=cond.text)
    for ref in sc.stop_report:
        sub(e, "StopReport", variable=str(ref))
    rec = sub(e, "Record", interval=format_time(sc.record_interval))
    for ref in sc.record:
        sub(rec, "Variable", name=str(ref))
    out = sub(e, "Output", formats=" ".join(sc.formats))
    if sc.directory:
        out.set("directory", sc.directory)
    for plot in sc.plots:
        p = sub(e, "Plot", file=plot.file, title=plot.title, ylabel=plot.ylabel, xlabel=plot.xlabel,
                scale=_num(plot.scale))
        for ref, label in zip(plot.signals, plot.labels):
            sub(p, "Signal", name=str(ref), label=label)
        if plot.difference is not None:
            sub(p, "Difference", a=str(plot.difference[0]), b=str(plot.difference[1]))
    return e


def _serialize(root) -> bytes:
    etree.indent(root, space="  ")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def export_ssp(scenario: Scenario, out: str | Path) -> Path:
    """Write ``scenario`` as an SSP 1.0 archive at ``out``; returns the path.

    The documents are validated against the SSP 1.0 schemas before anything is written
    (a violation is a bug here and raises ``RuntimeError``); the archive is written to a
    temporary name and renamed, with fixed timestamps, so equal scenarios give equal files.
    """
    out = Path(out)
    fmu_names = fmu_file_names(scenario)
    ssv_files: dict[str, bytes] = {}
    ssv_names: dict[str, str] = {}
    taken: set[str] = set()
    for name in scenario.instances:
        doc = ssv_document(scenario, name)
        if doc is None:
            continue
        file, i = f"{_safe(name)}.ssv", 2
        while file in taken:
            file, i = f"{_safe(name)}-{i}.ssv", i + 1
        taken.add(file)
        ssv_names[name] = file
        ssv_files[file] = doc
    ssd = ssd_document(scenario, fmu_names, ssv_names)
    problems = [f"{SSD_NAME} {e}" for e in schema_errors(ssd, "ssd")]
    for file, doc in ssv_files.items():
        problems += [f"resources/{file} {e}" for e in schema_errors(doc, "ssv")]
    if problems:
        raise RuntimeError("the SSP written is not schema-valid (a bug in master/ssp.py):\n  "
                           + "\n  ".join(problems))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.partial")
    fmus = {}
    for name, file in fmu_names.items():
        fmus.setdefault(file, scenario.instances[name].fmu.path)
    with zipfile.ZipFile(tmp, "w") as z:
        _add(z, SSD_NAME, ssd, zipfile.ZIP_DEFLATED)
        for file, doc in ssv_files.items():
            _add(z, f"resources/{file}", doc, zipfile.ZIP_DEFLATED)
        for file, path in fmus.items():
            _add(z, f"resources/{file}", Path(path).read_bytes(), zipfile.ZIP_STORED)
    tmp.replace(out)
    return out


def _add(z: zipfile.ZipFile, name: str, data: bytes, compression: int) -> None:
    info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
    info.compress_type = compression
    info.external_attr = 0o644 << 16
    z.writestr(info, data)


# -- loading --------------------------------------------------------------------------------

def _time_text(value: Fraction) -> str:
    return str(value.numerator) if value.denominator == 1 else f"{value.numerator}/{value.denominator}"


@dataclass
class _Origin:
    """Where a generated scenario key came from: for translating the loader's problems."""

    source: str
    key: str | None   #: None: keep the loader's key (the sidecar uses the scenario keys)


class _Reader:
    """Reads one archive into the data of an equivalent scenario, collecting problems."""

    def __init__(self, path: Path, workdir: Path):
        self.path = path
        self.source = str(path)
        self.workdir = workdir
        self.problems: list[Problem] = []
        self.origins: dict[str, _Origin] = {}
        self.members: set[str] = set()
        self.broken: set[str] = set()   #: components declared but not loadable (already reported)
        self.bad_connectors: set[tuple] = set()   #: ("Component", name, connector) already reported

    # -- problems --------------------------------------------------------------------
    def add(self, where: str, message: str) -> None:
        self.problems.append(Problem(self.source, where, message))

    @staticmethod
    def where(file: str, el, what: str) -> str:
        line = getattr(el, "sourceline", None)
        return f"{file} line {line}, {what}" if line else f"{file}, {what}"

    # -- archive ---------------------------------------------------------------------
    def extract(self) -> bool:
        if not self.path.is_file():
            self.add("", "SSP file not found")
            return False
        try:
            with zipfile.ZipFile(self.path) as z:
                for info in z.infolist():
                    name = PurePosixPath(info.filename)
                    if name.is_absolute() or ".." in name.parts:
                        self.add(info.filename, "archive member outside the archive root; refused")
                        return False
                    self.members.add(str(name))
                z.extractall(self.workdir / "archive")
        except zipfile.BadZipFile:
            self.add("", "not an SSP archive (not a zip file)")
            return False
        if SSD_NAME not in self.members:
            self.add("", f"the archive has no {SSD_NAME} at its root")
            return False
        return True

    def parse(self, member: str, el=None, what: str = ""):
        """An XML member of the archive, or None (problem reported)."""
        path = self.workdir / "archive" / member
        if member not in self.members or not path.is_file():
            where = self.where(SSD_NAME, el, what) if el is not None else member
            self.add(where, f"'{member}' is not in the archive")
            return None
        try:
            parser = etree.XMLParser(resolve_entities=False, no_network=True)
            return etree.parse(str(path), parser).getroot()
        except etree.XMLSyntaxError as exc:
            m = re.search(r", line (\d+), column (\d+)$", exc.msg)
            where = f"{member} line {m[1]}, column {m[2]}" if m else (
                f"{member} line {exc.lineno}" if exc.lineno else member)
            self.add(where, "malformed XML: " + (exc.msg[:m.start()] if m else exc.msg))
            return None

    def resolve(self, base: str, uri: str) -> str | None:
        """Archive member a relative URI in ``base`` refers to (None if it is not relative)."""
        parsed = urlparse(uri)
        if parsed.scheme or parsed.netloc or uri.startswith("/"):
            return None
        parts = []
        for part in (PurePosixPath(base).parent / unquote(parsed.path)).parts:
            if part == "..":
                if not parts:
                    return None
                parts.pop()
            elif part not in (".", ""):
                parts.append(part)
        return "/".join(parts)

    # -- the document ------------------------------------------------------------------
    def read(self) -> dict | None:
        if not self.extract():
            return None
        root = self.parse(SSD_NAME)
        if root is None:
            return None
        if root.tag != f"{{{SSD_NS}}}SystemStructureDescription":
            self.add(self.where(SSD_NAME, root, f"<{etree.QName(root).localname}>"),
                     f"not an SSP 1.0 system structure description (expected ssd:SystemStructureDescription "
                     f"in namespace {SSD_NS})")
            return None
        system = root.find("ssd:System", NS)
        if system is None:
            self.add(SSD_NAME, "no ssd:System element")
            return None
        ves_sim = _annotation(root.find("ssd:DefaultExperiment", NS), VES_TYPE, "Simulation", VES_NS)
        osp_alg = _annotation(root.find("ssd:DefaultExperiment", NS), OSP_TYPE, "Algorithm", OSP_NS)
        # an archive we wrote carries every setting; a sidecar (possibly the very scenario it
        # was exported from, X.toml beside X.ssp) is read only for archives without ours
        sidecar = self.sidecar() if ves_sim is None else {}

        for tag, what in (("ssd:ParameterBindings", "parameter bindings on the system"),
                          ("ssd:SignalDictionaries", "signal dictionaries")):
            el = system.find(tag, NS)
            if el is not None:
                self.add(self.where(SSD_NAME, el, f"<{tag}>"), f"{what} are not supported")

        components = self.components(system, sidecar, ves_sim)
        side_instances = sidecar.get("instances", {})
        for name in (side_instances if isinstance(side_instances, dict) else {}):
            if name not in components and not any(p.key.endswith(f"name='{name}'>") for p in self.problems):
                self.problems.append(Problem(sidecar["__path__"], f"instances.{name}",
                                             f"the archive has no component '{name}'" + suggest(name, components)))
        connections = self.connections(system, components)
        if self.problems:
            return None
        return self.assemble(root, components, connections, ves_sim, osp_alg, sidecar)

    def sidecar(self) -> dict:
        """The sidecar ``X.toml`` next to ``X.ssp`` ({} if there is none)."""
        side = self.path.with_suffix(".toml")
        if not side.is_file():
            return {}
        try:
            data = tomllib.loads(side.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as exc:
            self.problems.append(Problem(str(side), "", f"not valid TOML: {exc}"))
            return {}
        for key, value in data.items():
            if key not in SIDECAR_KEYS:
                self.problems.append(Problem(str(side), key, "unknown key" + suggest(key, SIDECAR_KEYS)
                                             + f"; a sidecar has {', '.join(SIDECAR_KEYS)} (FMUs, "
                                             "parameters and connections come from the archive)"))
            elif key == "instances" and isinstance(value, dict):
                for name, spec in value.items():
                    for k in (spec if isinstance(spec, dict) else {}):
                        if k != "step":
                            self.problems.append(Problem(str(side), f"instances.{name}.{k}",
                                                         "a sidecar sets only 'step' per instance"))
            elif SIDECAR_KEYS[key] and isinstance(value, dict):
                for k in value:
                    if k not in SIDECAR_KEYS[key]:
                        self.problems.append(Problem(str(side), f"{key}.{k}", "unknown key"
                                                     + suggest(k, SIDECAR_KEYS[key])))
        data["__path__"] = str(side)
        return data

    def components(self, system, sidecar: dict, ves_sim) -> dict[str, dict]:
        result: dict[str, dict] = {}
        elements = system.find("ssd:Elements", NS)
        if elements is None:
            self.add(self.where(SSD_NAME, system, "<ssd:System>"), "the system has no ssd:Elements")
            return result
        for el in elements.iterchildren(tag=etree.Element):
            local = etree.QName(el).localname
            name = el.get("name")
            label = f"<ssd:{local} name='{name}'>"
            if local != "Component":
                self.add(self.where(SSD_NAME, el, label),
                         f"ssd:{local} elements are not supported (only ssd:Component with an FMU)")
                continue
            if not name:
                self.add(self.where(SSD_NAME, el, "<ssd:Component>"), "a component needs a name")
                continue
            if name in result:
                self.add(self.where(SSD_NAME, el, label), f"a second component named '{name}'")
                continue
            self.broken.add(name)   # until it has loaded
            kind = el.get("type", FMU_MIME)
            if kind != FMU_MIME:
                self.add(self.where(SSD_NAME, el, label),
                         f"component type '{kind}' is not supported (only {FMU_MIME})")
                continue
            if el.get("implementation", "any") == "ModelExchange":
                self.add(self.where(SSD_NAME, el, label), "implementation='ModelExchange' is not "
                         "supported; the master runs co-simulation FMUs")
                continue
            src = el.get("source")
            member = self.resolve(SSD_NAME, src) if src else None
            if member is None:
                self.add(self.where(SSD_NAME, el, label),
                         f"source {src!r} is not a relative reference into the archive" if src
                         else "a component needs a source (its FMU)")
                continue
            if member not in self.members:
                self.add(self.where(SSD_NAME, el, label), f"missing FMU: '{member}' is not in the archive")
                continue
            fmu_path = self.workdir / "archive" / member
            try:
                fmu = FmuFile(fmu_path, source=self.source, key=label)
            except ScenarioError as exc:
                for p in exc.problems:
                    self.add(self.where(SSD_NAME, el, label), p.message.replace(str(fmu_path), member))
                continue
            comp = {"element": el, "label": label, "fmu": fmu, "member": member,
                    "connectors": self.connectors(el, label, fmu),
                    "values": self.bindings(el, label, fmu)}
            comp["step"] = self.step(name, el, fmu, sidecar)
            result[name] = comp
            self.broken.discard(name)
        return result

    def connectors(self, el, label: str, fmu: FmuFile) -> dict[str, dict] | None:
        """Declared connectors by name (None if the component declares no ssd:Connectors:
        then every FMU variable is one)."""
        cons = el.find("ssd:Connectors", NS)
        if cons is None:
            return None
        result = {}
        for c in cons.findall("ssd:Connector", NS):
            name, kind = c.get("name"), c.get("kind")
            where = self.where(SSD_NAME, c, f"{label} <ssd:Connector name='{name}'>")
            var = fmu.variables.get(name)
            if var is None:
                self.add(where, f"the FMU {fmu.path.name} has no variable '{name}'" + suggest(name or "", fmu.variables))
                self.bad_connectors.add((etree.QName(el).localname, el.get("name"), name))
                continue
            type_el = next(iter(c.iterchildren(tag=[f"{{{SSC_NS}}}{t}" for t in
                                                    ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")])), None)
            unit = type_el.get("unit") if type_el is not None else None
            if type_el is not None:
                t = etree.QName(type_el).localname
                expected = _SSC_TYPE[var.kind]
                if t != expected and not (t == "Enumeration" and var.kind == "integer"):
                    self.add(where, f"connector type ssc:{t}, but the FMU variable is {var.type}")
                    self.bad_connectors.add(("Component", el.get("name"), name))
                    continue
            if unit and var.unit and unit != var.unit:
                self.add(where, f"unit mismatch: the connector declares '{unit}', the FMU variable is in '{var.unit}'")
                self.bad_connectors.add(("Component", el.get("name"), name))
                continue
            result[name] = {"element": c, "kind": kind, "unit": unit or var.unit, "var": var}
        return result

    def bindings(self, el, label: str, fmu: FmuFile) -> dict[str, tuple]:
        """Parameter and start values: variable name -> (value, origin)."""
        values: dict[str, tuple] = {}
        pb = el.find("ssd:ParameterBindings", NS)
        if pb is None:
            return values
        for b in pb.findall("ssd:ParameterBinding", NS):
            where = self.where(SSD_NAME, b, f"{label} <ssd:ParameterBinding>")
            if b.get("type", SSV_MIME) != SSV_MIME:
                self.add(where, f"parameter binding type '{b.get('type')}' is not supported (only {SSV_MIME})")
                continue
            if b.get("prefix"):
                self.add(where, "prefixed parameter bindings are not supported")
                continue
            if b.get("sourceBase", "SSD") != "SSD":
                self.add(where, "sourceBase='component' is not supported")
                continue
            if b.find("ssd:ParameterMapping", NS) is not None:
                self.add(where, "parameter mappings are not supported")
                continue
            src = b.get("source")
            if src:
                member = self.resolve(SSD_NAME, src)
                if member is None:
                    self.add(where, f"source {src!r} is not a relative reference into the archive")
                    continue
                if member not in self.members:
                    self.add(where, f"missing parameter set: '{member}' is not in the archive")
                    continue
                pset = self.parse(member)
                file = member
                if pset is None:
                    continue
            else:
                pv = b.find("ssd:ParameterValues", NS)
                pset = pv.find("ssv:ParameterSet", NS) if pv is not None else None
                file = SSD_NAME
                if pset is None:
                    self.add(where, "a parameter binding needs a source or an inline ssv:ParameterSet")
                    continue
            if pset.tag != f"{{{SSV_NS}}}ParameterSet":
                self.add(self.where(file, pset, f"<{etree.QName(pset).localname}>"),
                         "not an SSP 1.0 parameter set (expected ssv:ParameterSet)")
                continue
            params = pset.find("ssv:Parameters", NS)
            for p in (params.findall("ssv:Parameter", NS) if params is not None else []):
                self.parameter(p, file, label, fmu, values)
        return values

    def parameter(self, p, file: str, label: str, fmu: FmuFile, values: dict) -> None:
        name = p.get("name")
        pwhere = self.where(file, p, f"<ssv:Parameter name='{name}'> of {label}")
        var = fmu.variables.get(name)
        if var is None:
            self.add(pwhere, f"the FMU {fmu.path.name} has no variable '{name}'" + suggest(name or "", fmu.variables))
            return
        v = next(iter(p.iterchildren(tag=etree.Element)), None)
        t = etree.QName(v).localname if v is not None else None
        text = v.get("value") if v is not None else None
        if text is None:
            self.add(pwhere, "a parameter needs a value element (ssv:Real value=...)")
            return
        try:
            if t == "Real":
                value = float(text)
                if var.kind == "integer" and value.is_integer():
                    value = int(value)
            elif t in ("Integer", "Enumeration"):
                value = int(text)
            elif t == "Boolean":
                if text.strip() not in ("true", "false", "1", "0"):
                    raise ValueError
                value = text.strip() in ("true", "1")
            elif t == "String":
                value = text
            else:
                self.add(pwhere, f"ssv:{t} values are not supported")
                return
        except ValueError:
            self.add(pwhere, f"cannot read {text!r} as ssv:{t}")
            return
        values[name] = (value, _Origin(self.source, pwhere))

    def step(self, name: str, el, fmu: FmuFile, sidecar: dict) -> tuple | None:
        """(step text, origin) for one component, from the first source that has one."""
        label = f"<ssd:Component name='{name}'>"
        ves = _annotation(el, VES_TYPE, "Instance", VES_NS)
        if ves is not None and ves.get("step"):
            return ves.get("step"), _Origin(self.source, self.where(SSD_NAME, ves, f"{label} org.ves-cosim step"))
        side = sidecar.get("instances", {}).get(name, {}) if isinstance(sidecar.get("instances"), dict) else {}
        if isinstance(side, dict) and "step" in side:
            return side["step"], _Origin(sidecar["__path__"], None)
        osp = _annotation(el, OSP_TYPE, "StepSizeHint", OSP_NS)
        if osp is not None and osp.get("value"):
            where = self.where(SSD_NAME, osp, f"{label} osp:StepSizeHint")
            return self._double_time(osp.get("value"), where), _Origin(self.source, where)
        if fmu.default_step:
            where = f"{label} (DefaultExperiment stepSize of {fmu.path.name})"
            return self._double_time(fmu.default_step, where), _Origin(self.source, where)
        self.add(self.where(SSD_NAME, el, label),
                 f"no step size for component '{name}': none in the archive's annotations or its FMU's "
                 f"DefaultExperiment; give one in {self.path.with_suffix('.toml').name}: "
                 f"[instances.{name}] step = \"1/100\"")
        return None

    def _double_time(self, text: str, where: str) -> str | None:
        try:
            return _time_text(rational(text))
        except (ValueError, ZeroDivisionError, OverflowError):
            self.add(where, f"cannot read {text!r} as a time")
            return None

    def connections(self, system, components: dict[str, dict]) -> list[tuple[str, str, object]]:
        result = []
        conns = system.find("ssd:Connections", NS)
        if conns is None:
            return result
        for c in conns.findall("ssd:Connection", NS):
            se, sc_, ee, ec = (c.get(k) for k in ("startElement", "startConnector", "endElement", "endConnector"))
            label = f"<ssd:Connection {se}.{sc_} -> {ee}.{ec}>"
            where = self.where(SSD_NAME, c, label)
            if not sc_ or not ec:
                self.add(where, "a connection needs startConnector and endConnector")
                continue
            if not se or not ee:
                self.add(where, "connections to the system's own connectors are not supported")
                continue
            transform = next(iter(c.iterchildren(tag=etree.Element)), None)
            if transform is not None and etree.QName(transform).localname != "ConnectionGeometry":
                t = etree.QName(transform).localname
                if not (t == "LinearTransformation" and float(transform.get("factor", 1)) == 1.0
                        and float(transform.get("offset", 0)) == 0.0):
                    self.add(where, f"ssc:{t} on a connection is not supported (the master does not convert)")
                    continue
            if se in self.broken or ee in self.broken or {("Component", se, sc_), ("Component", ee, ec)} & self.bad_connectors:
                continue   # the component or connector is already reported
            ends = []
            for elem, conn, role in ((se, sc_, "start"), (ee, ec, "end")):
                comp = components.get(elem)
                if comp is None:
                    self.add(where, f"dangling connection: no component '{elem}' ({role}Element)"
                             + suggest(elem, components))
                    break
                declared = comp["connectors"]
                if declared is not None and conn not in declared:
                    known = declared
                    self.add(where, f"dangling connection: component '{elem}' has no connector '{conn}' "
                             f"({role}Connector)" + suggest(conn, known))
                    break
                if declared is None and conn not in comp["fmu"].variables:
                    self.add(where, f"dangling connection: the FMU of component '{elem}' has no variable "
                             f"'{conn}' ({role}Connector)" + suggest(conn, comp["fmu"].variables))
                    break
                unit = declared[conn]["unit"] if declared is not None else comp["fmu"].variables[conn].unit
                ends.append(unit)
            else:
                if ends[0] and ends[1] and ends[0] != ends[1]:
                    self.add(where, f"unit mismatch: {se}.{sc_} is in '{ends[0]}', {ee}.{ec} in '{ends[1]}' "
                             "(the master does not convert units)")
                    continue
                result.append((f"{se}.{sc_}", f"{ee}.{ec}", where))
        return result

    def assemble(self, root, components, connections, ves_sim, osp_alg, sidecar) -> dict:
        """The scenario data (as ``load_scenario`` reads it from TOML)."""
        side_path = sidecar.get("__path__")
        side_sim = sidecar.get("simulation", {}) if isinstance(sidecar.get("simulation"), dict) else {}
        de = root.find("ssd:DefaultExperiment", NS)
        sim: dict = {}
        ves_where = self.where(SSD_NAME, ves_sim, "org.ves-cosim annotation") if ves_sim is not None else None

        def take(key: str, ves_attr: str | None, fallback=None, fallback_origin: _Origin | None = None):
            if ves_sim is not None and ves_attr and ves_sim.get(ves_attr) is not None:
                sim[key] = ves_sim.get(ves_attr)
                self.origins[f"simulation.{key}"] = _Origin(self.source, f"{ves_where} ({ves_attr})")
            elif key in side_sim:
                sim[key] = side_sim[key]
                self.origins[f"simulation.{key}"] = _Origin(side_path, None)
            elif fallback is not None:
                sim[key] = fallback
                if fallback_origin:
                    self.origins[f"simulation.{key}"] = fallback_origin

        de_where = self.where(SSD_NAME, de, "<ssd:DefaultExperiment>") if de is not None else None
        start = de.get("startTime") if de is not None else None
        stop = de.get("stopTime") if de is not None else None
        take("start", "start", self._double_time(start, f"{de_where} startTime") if start else None,
             _Origin(self.source, f"{de_where} startTime"))
        take("stop", "stop", self._double_time(stop, f"{de_where} stopTime") if stop else None,
             _Origin(self.source, f"{de_where} stopTime"))
        if "stop" not in sim:
            self.add(SSD_NAME, "no stop time: the archive has no ssd:DefaultExperiment stopTime; give one "
                     f"in {self.path.with_suffix('.toml').name}: [simulation] stop = ...")
        base = None
        fixed = osp_alg.find("osp:FixedStepAlgorithm", NS) if osp_alg is not None else None
        if fixed is not None and fixed.get("baseStepSize"):
            w = self.where(SSD_NAME, fixed, "osp:FixedStepAlgorithm baseStepSize")
            base = self._double_time(fixed.get("baseStepSize"), w)
            base_origin = _Origin(self.source, w)
        take("base_step", "baseStep", base, base_origin if base else None)
        take("algorithm", "algorithm")
        take("seed", "seed")
        take("description", "description", root.get("description"))
        if "seed" in sim and isinstance(sim["seed"], str):
            try:
                sim["seed"] = int(sim["seed"])
            except ValueError:
                pass
        if ves_sim is not None:
            order = [e.get("name") for e in ves_sim.findall("ves:Order/ves:Instance", NS)]
            if order:
                sim["order"] = order
            stop_when = [e.get("condition") for e in ves_sim.findall("ves:StopWhen", NS)]
            report = [e.get("variable") for e in ves_sim.findall("ves:StopReport", NS)]
            if stop_when:
                sim["stop_when"] = stop_when
            if report:
                sim["stop_report"] = report
            for k in ("order", "stop_when", "stop_report"):
                self.origins[f"simulation.{k}"] = _Origin(self.source, f"{ves_where} ({k})")
        else:
            for k in ("order", "stop_when", "stop_report"):
                if k in side_sim:
                    sim[k] = side_sim[k]
                    self.origins[f"simulation.{k}"] = _Origin(side_path, None)

        instances = {}
        for name, comp in components.items():
            spec: dict = {"fmu": str(comp["fmu"].path)}
            self.origins[f"instances.{name}"] = _Origin(self.source, self.where(SSD_NAME, comp["element"], comp["label"]))
            if comp["step"] is not None:
                spec["step"] = comp["step"][0]
                self.origins[f"instances.{name}.step"] = comp["step"][1]
            params, starts = {}, {}
            for var_name, (value, origin) in comp["values"].items():
                var = comp["fmu"].variables[var_name]
                table = starts if var.causality in ("input", "local") else params
                table[var_name] = value
                self.origins[f"instances.{name}.{'start' if table is starts else 'parameters'}.{var_name}"] = origin
            if params:
                spec["parameters"] = params
            if starts:
                spec["start"] = starts
            instances[name] = spec
        data: dict = {"simulation": sim, "instances": instances}
        data["connections"] = []
        for i, (src, dst, where) in enumerate(connections):
            data["connections"].append({"from": src, "to": dst})
            self.origins[f"connections[{i}]"] = _Origin(self.source, where)

        rec = ves_sim.find("ves:Record", NS) if ves_sim is not None else None
        out = ves_sim.find("ves:Output", NS) if ves_sim is not None else None
        plot_els = ves_sim.findall("ves:Plot", NS) if ves_sim is not None else []
        for key, present in (("record", rec is not None), ("output", out is not None), ("plots", bool(plot_els))):
            if not present and key in sidecar:
                data[key] = sidecar[key]
                self.origins[key] = _Origin(side_path, None)
        if ves_sim is not None:
            if rec is not None:
                record = {}
                if rec.get("interval"):
                    record["interval"] = rec.get("interval")
                record["variables"] = [v.get("name") for v in rec.findall("ves:Variable", NS)]
                data["record"] = record
                self.origins["record"] = _Origin(self.source, self.where(SSD_NAME, rec, "org.ves-cosim ves:Record"))
            if out is not None:
                output = {"formats": (out.get("formats") or "").split()}
                if out.get("directory"):
                    output["directory"] = out.get("directory")
                data["output"] = output
                self.origins["output"] = _Origin(self.source, self.where(SSD_NAME, out, "org.ves-cosim ves:Output"))
            plots = []
            for i, p in enumerate(plot_els):
                plot = {k: p.get(k) for k in ("file", "title", "ylabel", "xlabel") if p.get(k) is not None}
                if p.get("scale") is not None:
                    plot["scale"] = float(p.get("scale"))
                signals = p.findall("ves:Signal", NS)
                if signals:
                    plot["signals"] = [s.get("name") for s in signals]
                    plot["labels"] = [s.get("label") or s.get("name") for s in signals]
                diff = p.find("ves:Difference", NS)
                if diff is not None:
                    plot["difference"] = [diff.get("a"), diff.get("b")]
                plots.append(plot)
                self.origins[f"plots[{i}]"] = _Origin(self.source, self.where(SSD_NAME, p, "org.ves-cosim ves:Plot"))
            if plots:
                data["plots"] = plots
        return data

    def translate(self, p: Problem) -> Problem:
        """A problem the scenario loader found in the generated scenario, re-addressed to
        the element of the archive (or the key of the sidecar) it came from."""
        key = p.key
        best = None
        for prefix in self.origins:
            if key == prefix or key.startswith((prefix + ".", prefix + "[", prefix + " ")):
                if best is None or len(prefix) > len(best):
                    best = prefix
        message = re.sub(r"connections\[(\d+)\]", lambda m: self._connection_label(int(m[1])), p.message)
        if best is None:
            return Problem(self.source, f"{key} (of the scenario assembled from {SSD_NAME})", message)
        origin = self.origins[best]
        if origin.key is None:
            return Problem(origin.source, key, message)
        suffix = key[len(best):]
        if best.startswith("connections[") and suffix.startswith(" ("):
            suffix = ""
        return Problem(origin.source, origin.key + (f" [{suffix.lstrip('.')}]" if suffix.strip(". ") else ""), message)

    def _connection_label(self, i: int) -> str:
        origin = self.origins.get(f"connections[{i}]")
        return origin.key if origin and origin.key else f"connections[{i}]"


def _annotation(el, type_: str, local: str, ns: str):
    """The ``{ns}local`` child of the ``ssc:Annotation type=type_`` of an element, or None."""
    if el is None:
        return None
    for notes in el.findall("ssd:Annotations", NS):
        for a in notes.findall("ssc:Annotation", NS):
            if a.get("type") == type_:
                found = a.find(f"{{{ns}}}{local}")
                if found is not None:
                    return found
    return None


def load_ssp(path: str | Path, components: ComponentResolver | None = None) -> Scenario:
    """Load an SSP archive as a validated ``Scenario`` (raises ``ScenarioError`` listing
    every problem, each naming the archive, the file in it, the line and the element).

    The archive is extracted to a private temporary directory that lives as long as the
    returned scenario; ``scenario.text`` is the equivalent scenario in TOML.
    """
    path = Path(path)
    workdir = Path(tempfile.mkdtemp(prefix="ves_ssp_"))
    try:
        reader = _Reader(path, workdir)
        data = reader.read()
        if data is None or reader.problems:
            raise ScenarioError(reader.problems)
        text = (f"# The scenario equivalent of {path.name} (generated by ves-cosim from the SSP archive)\n"
                + toml_text(data))
        generated = workdir / f"{path.stem}.toml"
        generated.write_text(text, encoding="utf-8")
        try:
            scenario = load_scenario(generated, components)
        except ScenarioError as exc:
            raise ScenarioError([reader.translate(p) for p in exc.problems]) from None
    except BaseException:
        shutil.rmtree(workdir, ignore_errors=True)
        raise
    scenario.path = path
    scenario.name = path.stem
    scenario.text = text
    weakref.finalize(scenario, shutil.rmtree, str(workdir), True)
    return scenario


# -- a small TOML writer (tomllib only reads) ------------------------------------------------

def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), float("-inf")):
            return "inf" if value > 0 else "-inf"
        text = repr(value)
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def toml_text(data: dict) -> str:
    """TOML for the scenario data structure (tables, arrays of tables, scalars, lists)."""
    lines: list[str] = []

    def table(prefix: str, content: dict) -> None:
        scalars = {k: v for k, v in content.items() if not isinstance(v, dict)
                   and not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v))}
        if prefix:
            lines.append("")
            lines.append(f"[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for k, v in content.items():
            if isinstance(v, dict):
                table(f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k), v)
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for item in v:
                    lines.append("")
                    lines.append(f"[[{prefix + '.' if prefix else ''}{_toml_key(k)}]]")
                    for ik, iv in item.items():
                        lines.append(f"{_toml_key(ik)} = {_toml_value(iv)}")

    table("", data)
    return "\n".join(lines).lstrip("\n") + "\n"
