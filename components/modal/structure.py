"""Which modal structure a component emulates or simulates, said one way by every component.

Both the SRMS plant and the controller's admittance take the same four parameters:

- ``modal.configuration``: a built-in configuration of the arm (:data:`CONFIGURATIONS`, the
  modal data files of ``components/modal/configurations/``, made from the open finite-element model by
  ``components/srms/generate.py``);
- ``modal.file``: a modal data file of your own (:mod:`.data`'s format), used instead;
- ``modal.modes``: how many modes are kept, lowest first (0: all; -1: the emulation rule's,
  which the ves-cosim application settles from the whole scenario before a run);
- ``modal.max_frequency``: keep only the modes at or below this frequency (0: no limit).

:class:`ModalSource` holds the first two and reads the file (once per file and process);
:func:`.data.select_modes` is the selection rule both apply.
"""
from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

from .data import ModalData, load_modal_data, select_modes

#: The arm's configurations the project ships modal data for (report 4.3), in this order.
CONFIGURATIONS = ("unberth", "low_hover", "deploy", "capture")
#: Where their files live (data shared by the srms plant and the controller; the SRMS package
#: generates them from the open finite-element model).
MODES_DIR = Path(__file__).resolve().parent / "configurations"
#: ``modal.modes`` asking for the emulation rule's modes (settled by the application).
RULE_MODES = -1

_CACHE: dict[str, ModalData] = {}


def configuration_file(name: str) -> Path:
    """The modal data file of a built-in configuration (``ValueError`` naming the choices)."""
    if name not in CONFIGURATIONS:
        raise ValueError(f"modal.configuration {name!r} is not built in; choose one of {', '.join(CONFIGURATIONS)} "
                         "or give modal.file")
    return MODES_DIR / f"{name}.toml"


@dataclass(frozen=True)
class ModalSource:
    """A modal structure by a built-in configuration or a file (the file wins when given)."""

    configuration: str = ""
    file: str = ""

    @property
    def path(self) -> Path | None:
        if self.file:
            return Path(self.file)
        return configuration_file(self.configuration) if self.configuration else None

    def __bool__(self) -> bool:
        return bool(self.file or self.configuration)

    def load(self) -> ModalData:
        """Every mode of the structure (read once per file and process; the built-in
        configurations at import)."""
        if not self.file and self.configuration in BUILT_IN:
            return BUILT_IN[self.configuration]
        path = self.path
        if path is None:
            raise ValueError("no modal structure: give modal.configuration or modal.file")
        key = str(Path(path).resolve())
        if key not in _CACHE:
            _CACHE[key] = load_modal_data(path)
        return _CACHE[key]

    def selected(self, modes: int = 0, max_frequency_hz: float = 0.0, limit: int | None = None) -> ModalData:
        """The modes kept by :func:`.data.select_modes` (``modes`` -1, the rule's not yet
        settled, keeps every mode within ``max_frequency_hz``)."""
        return select_modes(self.load(), 0 if modes == RULE_MODES else modes, max_frequency_hz, limit)


@dataclass(frozen=True)
class ModalSelection:
    """A structure and the modes asked of it: what an emulating component declares it
    emulates (the controller's ``emulated``), and what the emulation rule works on."""

    source: ModalSource
    modes: int = 0                   #: 0: all; :data:`RULE_MODES`: the rule's, to be settled
    max_frequency_hz: float = 0.0    #: 0: no limit

    @property
    def asks_for_the_rule(self) -> bool:
        return self.modes == RULE_MODES

    def selected(self, limit: int | None = None) -> ModalData:
        return self.source.selected(self.modes, self.max_frequency_hz, limit)


class _BuiltIn(Mapping):
    """The built-in configurations' modal data by name. Their files are read at import:
    inside an FMU the package's folder may be gone by the time a later instance asks for
    them (a master that extracts each simulation's FMUs into a folder of its own and
    removes it, docs/CONVENTIONS.md); each is parsed and checked when first asked for (a
    component that emulates or simulates no structure never pays for the four)."""

    def __init__(self, names):
        self._text = {name: configuration_file(name).read_text(encoding="utf-8") for name in names}
        self._data: dict[str, ModalData] = {}

    def __getitem__(self, name: str) -> ModalData:
        text = self._text[name]                 # KeyError for a name not built in
        if name not in self._data:
            self._data[name] = load_modal_data(configuration_file(name), text=text)
        return self._data[name]

    def __contains__(self, name) -> bool:
        return name in self._text

    def __iter__(self) -> Iterator[str]:
        return iter(self._text)

    def __len__(self) -> int:
        return len(self._text)


#: The built-in configurations (:class:`_BuiltIn`: read at import, parsed on first use).
BUILT_IN: Mapping[str, ModalData] = _BuiltIn(CONFIGURATIONS)
