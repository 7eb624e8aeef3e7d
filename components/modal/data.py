"""SRMS modal data files: the format, a writer, a validating reader, ``ModalData``.

A modal data file (TOML, format ``ves-srms-modal`` version 1) holds what the modal plant
of report ch. 3 needs (eq (3.9), (3.12)): natural frequencies, modal damping ratios and
the mass-normalised mode shapes at the end effector, Phi (6 x n), in a stated frame.
docs/srms_model.md describes every field with a minimal example, for users who bring
their own data (e.g. exported from NASTRAN)::

    format = "ves-srms-modal"
    format_version = 1
    configuration = "my_config"
    [units]                        # required, and only these (no conversion is done)
    frequency = "Hz"
    phi_translation = "m/sqrt(kg)"
    phi_rotation = "rad/sqrt(kg)"
    length = "m"
    [frame]                        # the frame {E} of Phi
    position_orbiter_m = [x, y, z]           # its origin in the orbiter frame {O}
    rotation_orbiter = [[...], [...], [...]] # {E} -> {O}: columns x_E, y_E, z_E in {O}
    [modes]
    frequencies_hz = [f1, ..., fn]           # positive, ascending
    damping_ratio = 0.02                     # one value for all, or [z1, ..., zn] in [0, 1)
    phi = [[...n...], ...6 rows...]          # ux uy uz [m/sqrt(kg)], rx ry rz [rad/sqrt(kg)]

Optional: ``[model]`` (n_dof, n_nodes, n_elements and other integers, strings, booleans),
``[provenance]`` (free strings, numbers, arrays), ``[full_model]`` with ``mass_matrix``
(N x N, kg...), ``phi`` (N x n, the same modes in the model's N coordinates) and
optionally ``ee_transform`` (6 x N, maps them to Phi): with it the reader checks
Phi_full^T M Phi_full = I (report 3: mass-normalised) and Phi = ee_transform Phi_full.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..datafile import DataFileError, Reader, read_toml

FORMAT = "ves-srms-modal"
FORMAT_VERSION = 1
UNITS = {"frequency": "Hz", "phi_translation": "m/sqrt(kg)", "phi_rotation": "rad/sqrt(kg)",
         "length": "m"}
PHI_ROWS = ("ux", "uy", "uz", "rx", "ry", "rz")
MASS_TOLERANCE = 1e-6     # |Phi^T M Phi - I|: 7 significant digits, a NASTRAN export's
ROTATION_TOLERANCE = 1e-6
_WHAT = "SRMS modal data file"
_FRAME_TEXT = ("{E}: origin at the end-effector point (the tip, where a robot's mounting "
               "flange sits); z_E along the wrist roll axis pointing outward, away from the "
               "arm; x_E the end-effector link's y axis (parallel to the pitch joints' axes "
               "at zero wrist yaw and roll); y_E = z_E x x_E")
_TOP = {"format", "format_version", "configuration", "description", "units", "frame",
        "modes", "model", "provenance", "full_model"}


def _frozen(a) -> np.ndarray | None:
    if a is None:
        return None
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class FullModel:
    """The model behind the modes, for checking them.

    Attributes
    ----------
    mass_matrix : ndarray, shape (N, N)
        Mass matrix in the model's coordinates [SI: kg, kg m, kg m^2].
    phi : ndarray, shape (N, n)
        Mass-normalised mode shapes in those coordinates.
    ee_transform : ndarray, shape (6, N) or None
        End-effector motion in {E} from the coordinates.
    """

    mass_matrix: np.ndarray
    phi: np.ndarray
    ee_transform: np.ndarray | None = None


@dataclass(frozen=True)
class ModalData:
    """Modal data of the SRMS in one configuration (arrays are read-only).

    Attributes
    ----------
    configuration : str
    frequencies_hz : ndarray, shape (n,)
        Natural frequencies [Hz], ascending.
    damping_ratio : ndarray, shape (n,)
        Modal damping ratios zeta [-] (report 4.3: 0.02).
    phi : ndarray, shape (6, n)
        Mass-normalised end-effector mode shapes in {E}: translations [m/sqrt(kg)], then
        small rotations [rad/sqrt(kg)].
    ee_position_m : ndarray, shape (3,)
        Origin of {E} (the end-effector point) in the orbiter frame {O} [m].
    ee_rotation : ndarray, shape (3, 3)
        Rotation {E} -> {O}.
    model, provenance : dict
        Size of the model (n_dof, n_nodes, n_elements...) and where the data came from.
    full_model : FullModel or None
    description, source : str
        Free text; the file read (empty if built in memory).
    """

    configuration: str
    frequencies_hz: np.ndarray
    damping_ratio: np.ndarray
    phi: np.ndarray
    ee_position_m: np.ndarray
    ee_rotation: np.ndarray
    model: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    full_model: FullModel | None = None
    description: str = ""
    source: str = ""

    @property
    def n_modes(self) -> int:
        return self.frequencies_hz.shape[0]

    @property
    def omega_rad_s(self) -> np.ndarray:
        """Natural circular frequencies [rad/s], shape (n,)."""
        return 2.0 * np.pi * self.frequencies_hz

    def truncated(self, n_modes: int) -> "ModalData":
        """The first ``n_modes`` modes (report ch. 3: truncating Phi)."""
        if not 1 <= n_modes <= self.n_modes:
            raise ValueError(f"n_modes must be in 1..{self.n_modes}, got {n_modes}")
        full = self.full_model
        if full is not None:
            full = replace(full, phi=_frozen(full.phi[:, :n_modes]))
        return replace(self, frequencies_hz=_frozen(self.frequencies_hz[:n_modes]),
                       damping_ratio=_frozen(self.damping_ratio[:n_modes]),
                       phi=_frozen(self.phi[:, :n_modes]), full_model=full)


def select_modes(data: ModalData, modes: int = 0, max_frequency_hz: float = 0.0,
                 max_modes: int | None = None) -> ModalData:
    """The modes a model keeps: the first ``modes`` (0: all), then only those at or below
    ``max_frequency_hz`` (0: no limit). The srms FMU and the VES controller's emulation
    take the same rule, so both see the same modes for the same settings.

    Raises
    ------
    ValueError
        No mode left, or more than ``max_modes``.
    """
    n = int(modes) or data.n_modes
    if max_frequency_hz > 0:
        n = min(n, int(np.count_nonzero(data.frequencies_hz <= max_frequency_hz)))
        if n == 0:
            raise ValueError(f"max_frequency = {max_frequency_hz} Hz keeps no mode (the first is "
                             f"{data.frequencies_hz[0]:.4g} Hz)")
    limit = data.n_modes if max_modes is None else min(data.n_modes, max_modes)
    if not 1 <= n <= limit:
        raise ValueError(f"modes = {n}: the modal data has {data.n_modes} modes"
                         + (f" and at most {max_modes} are carried" if max_modes is not None else "")
                         + f"; choose 1..{limit} (0: all)")
    return data.truncated(n)


def make_modal_data(configuration, frequencies_hz, damping_ratio, phi, ee_position_m,
                    ee_rotation, **kwargs) -> ModalData:
    """A ``ModalData`` with read-only arrays; a scalar damping ratio applies to all modes.

    Raises
    ------
    ValueError
        Any problem ``check_modal_data`` finds.
    """
    f = _frozen(frequencies_hz)
    zeta = np.broadcast_to(np.asarray(damping_ratio, float), f.shape)
    full = kwargs.pop("full_model", None)
    if full is not None:
        full = FullModel(_frozen(full.mass_matrix), _frozen(full.phi),
                         _frozen(full.ee_transform))
    data = ModalData(configuration, f, _frozen(zeta), _frozen(phi), _frozen(ee_position_m),
                     _frozen(ee_rotation), full_model=full, **kwargs)
    problems = check_modal_data(data)
    if problems:
        raise ValueError("invalid modal data:\n  " + "\n  ".join(problems))
    return data


def check_modal_data(data: ModalData, mass_tolerance: float = MASS_TOLERANCE) -> list[str]:
    """Every problem of a ``ModalData`` as ``field: text``; empty if it is usable."""
    p = []
    f, z, phi = data.frequencies_hz, data.damping_ratio, data.phi
    arrays = {"modes.frequencies_hz": f, "modes.damping_ratio": z, "modes.phi": phi,
              "frame.position_orbiter_m": data.ee_position_m,
              "frame.rotation_orbiter": data.ee_rotation}
    if data.full_model is not None:
        arrays.update({"full_model.mass_matrix": data.full_model.mass_matrix,
                       "full_model.phi": data.full_model.phi})
        if data.full_model.ee_transform is not None:
            arrays["full_model.ee_transform"] = data.full_model.ee_transform
    bad = {k for k, a in arrays.items() if not np.all(np.isfinite(a))}
    p += [f"{k}: must contain finite numbers only (NaN or Inf found)" for k in sorted(bad)]
    n = f.shape[0] if f.ndim == 1 else -1
    if f.ndim != 1 or n < 1:
        p.append(f"modes.frequencies_hz: must be a non-empty 1-D array, got shape {f.shape}")
    elif "modes.frequencies_hz" not in bad:
        if np.any(f <= 0):
            p.append(f"modes.frequencies_hz: must be positive, got {f[f <= 0].tolist()}")
        if np.any(np.diff(f) < 0):
            i = int(np.argmax(np.diff(f) < 0))
            p.append(f"modes.frequencies_hz: must be ascending, but mode {i + 2} "
                     f"({f[i + 1]:.6g} Hz) is below mode {i + 1} ({f[i]:.6g} Hz)")
    if z.shape != (n,):
        p.append(f"modes.damping_ratio: must be one number or {n} numbers, got shape {z.shape}")
    elif "modes.damping_ratio" not in bad and np.any((z < 0) | (z >= 1)):
        p.append(f"modes.damping_ratio: must be in [0, 1), got {z[(z < 0) | (z >= 1)].tolist()}")
    if phi.shape != (6, n):
        p.append(f"modes.phi: must have shape (6, {n}) (6 rows {', '.join(PHI_ROWS)}; one "
                 f"column per frequency), got {phi.shape}")
    if data.ee_position_m.shape != (3,):
        p.append(f"frame.position_orbiter_m: must have shape (3,), got {data.ee_position_m.shape}")
    r = data.ee_rotation
    if r.shape != (3, 3):
        p.append(f"frame.rotation_orbiter: must have shape (3, 3), got {r.shape}")
    elif "frame.rotation_orbiter" not in bad and (
            np.abs(r.T @ r - np.eye(3)).max() > ROTATION_TOLERANCE or np.linalg.det(r) < 0):
        p.append("frame.rotation_orbiter: must be a rotation matrix (orthonormal, det +1)")
    if data.full_model is not None and n >= 1 and not any(k.startswith("full_model") for k in bad):
        p += _check_full(data.full_model, phi if "modes.phi" not in bad else None, n,
                         mass_tolerance)
    return p


def _check_full(full: FullModel, phi: np.ndarray, n: int, tol: float) -> list[str]:
    p, m, pf, et = [], full.mass_matrix, full.phi, full.ee_transform
    big_n = m.shape[0] if m.ndim == 2 else -1
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        return [f"full_model.mass_matrix: must be square, got shape {m.shape}"]
    if np.abs(m - m.T).max() > 1e-9 * np.abs(m).max():
        p.append("full_model.mass_matrix: must be symmetric")
    if pf.shape != (big_n, n):
        return p + [f"full_model.phi: must have shape ({big_n}, {n}) (the mass matrix's size by "
                    f"the number of modes), got {pf.shape}"]
    err = np.abs(pf.T @ m @ pf - np.eye(n))
    if err.max() > tol:
        i, j = np.unravel_index(np.argmax(err), err.shape)
        p.append(f"full_model.phi: modes are not mass-normalised: |Phi^T M Phi - I| is "
                 f"{err.max():.3g} at ({i + 1}, {j + 1}), tolerance {tol:g}")
    if et is not None:
        if et.shape != (6, big_n):
            p.append(f"full_model.ee_transform: must have shape (6, {big_n}), got {et.shape}")
        elif phi is not None and phi.shape == (6, n):
            dev = np.abs(et @ pf - phi).max()
            if dev > tol * max(np.abs(phi).max(), 1e-300):
                p.append(f"modes.phi: differs from full_model.ee_transform @ full_model.phi by "
                         f"{dev:.3g} (relative tolerance {tol:g})")
    return p


# ---------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------

def _has_bool(value) -> bool:
    return isinstance(value, bool) or (isinstance(value, list) and any(map(_has_bool, value)))


def _loose_array(rd: Reader, table: dict, key: str, where: str, ndim: int):
    """An array of numbers of any shape and content: ``check_modal_data`` words the
    shape, sign, order and NaN problems, with the other fields in view."""
    value = table.get(key)
    if value is None:
        rd.problem(f"{where}.{key}", "missing")
        return None
    if _has_bool(value):
        rd.problem(f"{where}.{key}", "must contain numbers, not true/false")
        return None
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        rd.problem(f"{where}.{key}", "must be an array of numbers (rows of equal length)")
        return None
    if a.ndim != ndim and not (ndim == 1 and a.ndim == 0 and key == "damping_ratio"):
        rd.problem(f"{where}.{key}", f"must be a {ndim}-D array of numbers, got {a.ndim}-D")
        return None
    return a


def is_modal_data_file(path) -> bool:
    """Whether ``path`` is a modal data file (``format = "ves-srms-modal"``): what the
    controller's older ``admittance.file`` spelling of an emulated structure looks like."""
    try:
        return read_toml(path, "modal data file").get("format") == FORMAT
    except Exception:   # whoever reads the file as what it is reports what is wrong with it
        return False


def load_modal_data(path, n_modes: int | None = None,
                    mass_tolerance: float = MASS_TOLERANCE, text: str | None = None) -> ModalData:
    """Read and validate a modal data file.

    Parameters
    ----------
    path : str or Path
    n_modes : int, optional
        Keep only the first ``n_modes`` modes (all if None).
    mass_tolerance : float
        Largest |Phi_full^T M Phi_full - I| accepted when the file has a [full_model].
    text : str, optional
        The file's text, read before (the file is then not read again).

    Returns
    -------
    ModalData

    Raises
    ------
    DataFileError
        The file is missing, not TOML, or has any bad field: mismatched shapes,
        non-positive or unsorted frequencies, damping outside [0, 1), NaN or Inf, modes
        that are not mass-normalised, wrong units, or fewer modes than ``n_modes``. The
        message names the file and lists every problem with its field.
    """
    path = Path(path)
    data = read_toml(path, _WHAT, text)
    rd = Reader(data, path, _WHAT)
    rd.unknown_keys(data, _TOP, "")
    rd.string(data, "format", "format", choices=(FORMAT,))
    version = rd.integer(data, "format_version", "format_version")
    if version is not None and version != FORMAT_VERSION:
        rd.problem("format_version", f"must be {FORMAT_VERSION}, got {version}")
    configuration = rd.string(data, "configuration", "configuration")
    description = rd.string(data, "description", "description", required=False, default="")

    units = rd.table(data, "units", "units") or {}
    rd.unknown_keys(units, set(UNITS), "units")
    for key, unit in UNITS.items():
        rd.string(units, key, f"units.{key}", choices=(unit,))

    frame = rd.table(data, "frame", "frame") or {}
    rd.unknown_keys(frame, {"position_orbiter_m", "rotation_orbiter", "description"}, "frame")
    pos = _loose_array(rd, frame, "position_orbiter_m", "frame", 1)
    rot = _loose_array(rd, frame, "rotation_orbiter", "frame", 2)

    modes = rd.table(data, "modes", "modes") or {}
    rd.unknown_keys(modes, {"frequencies_hz", "damping_ratio", "phi"}, "modes")
    freq = _loose_array(rd, modes, "frequencies_hz", "modes", 1)
    zeta = _loose_array(rd, modes, "damping_ratio", "modes", 1)
    phi = _loose_array(rd, modes, "phi", "modes", 2)

    model = rd.table(data, "model", "model", required=False) or {}
    provenance = rd.table(data, "provenance", "provenance", required=False) or {}
    full = None
    if "full_model" in data:
        ft = rd.table(data, "full_model", "full_model") or {}
        rd.unknown_keys(ft, {"mass_matrix", "phi", "ee_transform"}, "full_model")
        mm = _loose_array(rd, ft, "mass_matrix", "full_model", 2)
        pf = _loose_array(rd, ft, "phi", "full_model", 2)
        et = (_loose_array(rd, ft, "ee_transform", "full_model", 2)
              if "ee_transform" in ft else None)
        if mm is not None and pf is not None and ("ee_transform" not in ft or et is not None):
            full = FullModel(_frozen(mm), _frozen(pf), _frozen(et))
    problems = list(rd.problems)
    md = None
    if all(a is not None for a in (pos, rot, freq, zeta, phi)):
        if zeta.ndim == 0 and freq.ndim == 1:
            zeta = np.full(freq.shape, float(zeta))
        md = ModalData(configuration, _frozen(freq), _frozen(zeta), _frozen(phi),
                       _frozen(pos), _frozen(rot), dict(model), dict(provenance), full,
                       description or "", str(path))
        # semantic checks too, so one error lists every problem of the file
        problems += check_modal_data(md, mass_tolerance)
    if n_modes is not None and md is not None and not problems and not (
            isinstance(n_modes, int) and 1 <= n_modes <= md.n_modes):
        problems.append(f"modes: {n_modes!r} modes asked for, the file has {md.n_modes}")
    if problems:
        raise DataFileError(path, problems, _WHAT)
    return md if n_modes is None else md.truncated(n_modes)


# ---------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------

def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        x = float(v)
        return repr(x) if math.isfinite(x) else ("nan" if math.isnan(x) else
                                                 ("inf" if x > 0 else "-inf"))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    a = np.asarray(v)
    if a.ndim == 1:
        return "[" + ", ".join(_value(x.item() if hasattr(x, "item") else x) for x in v) + "]"
    if a.ndim == 2:
        return "[\n" + "".join(f"    {_value(list(row))},\n" for row in a) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _table(name: str, items: dict, comments: dict | None = None) -> str:
    lines = [f"[{name}]"]
    for key, value in items.items():
        if comments and key in comments:
            lines.append(f"# {comments[key]}")
        lines.append(f"{key} = {_value(value)}")
    return "\n".join(lines) + "\n"


def write_modal_data(path, data: ModalData, header: str = "") -> Path:
    """Write ``data`` to ``path`` (creating its folder); floats are written with 17
    significant digits at most (Python's shortest round-trip form), so reading the file
    back gives the same numbers bit for bit.

    Raises
    ------
    ValueError
        ``data`` fails ``check_modal_data``: an invalid file is never written.
    """
    problems = check_modal_data(data)
    if problems:
        raise ValueError("invalid modal data:\n  " + "\n  ".join(problems))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    parts = ["".join(f"# {line}\n" if line else "#\n" for line in header.splitlines()),
             f'format = "{FORMAT}"\nformat_version = {FORMAT_VERSION}\n'
             f"configuration = {_value(data.configuration)}\n"
             f"description = {_value(data.description)}\n",
             _table("units", UNITS),
             _table("frame", {"description": _FRAME_TEXT,
                              "position_orbiter_m": data.ee_position_m,
                              "rotation_orbiter": data.ee_rotation},
                    {"rotation_orbiter": "{E} -> {O}: columns are x_E, y_E, z_E in {O}"}),
             _table("modes", {"frequencies_hz": data.frequencies_hz,
                              "damping_ratio": data.damping_ratio, "phi": data.phi},
                    {"phi": "rows ux, uy, uz [m/sqrt(kg)], rx, ry, rz [rad/sqrt(kg)] in {E}; "
                            "one column per mode"})]
    if data.model:
        parts.append(_table("model", data.model))
    if data.provenance:
        parts.append(_table("provenance", data.provenance))
    if data.full_model is not None:
        full = {"mass_matrix": data.full_model.mass_matrix, "phi": data.full_model.phi}
        if data.full_model.ee_transform is not None:
            full["ee_transform"] = data.full_model.ee_transform
        parts.append(_table("full_model", full))
    path.write_text("\n".join(p for p in parts if p), encoding="utf-8")
    return path

