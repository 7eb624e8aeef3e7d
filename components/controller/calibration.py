"""Force-sensor calibration routine of testPlatform.c (report 2.3).

"Each of the six channels on the force sensor are sampled one hundred times and the
average bias and standard deviation are computed. Each time the force measurement
code is called, this average bias is subtracted from the measured input." (report
2.3). The sensor must be unloaded while it runs (DESIGN 7): the bias models the
stray voltages on each channel (report 2.2); the robot's and the plates' static
wrench is removed by gravity compensation (:mod:`.gravity`), not by the bias, so a
calibration taken with a load on the sensor would subtract that load twice. In a
co-simulation: run the calibration with the sensor's wrench input at zero.

Statistics per channel, in counts: bias = the sample mean; std = the sample standard
deviation with Bessel's correction (ddof = 1; the report does not say which, and
over 100 samples the two differ by 0.5 %).

Calibration file (TOML, read by admittance and collection runs)::

    note = "free text: when, which sensor, conditions"
    samples = 100                  # number of samples per channel (>= 2)
    bias = [b1, b2, b3, b4, b5, b6]  # counts, channel mean
    std = [s1, s2, s3, s4, s5, s6]   # counts, channel standard deviation (>= 0)

:func:`write_calibration` writes every number with 17 significant digits (repr), so
a file round trip is exact; :func:`load_calibration` refuses a malformed file with a
:class:`~..datafile.DataFileError` naming the file and each field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..arrays import read_only
from ..datafile import Reader, read_toml

__all__ = [
    "CALIBRATION_SAMPLES",
    "Calibration",
    "CalibrationParams",
    "CalibrationState",
    "statistics",
    "initial_state",
    "step",
    "write_calibration",
    "load_calibration",
]

#: report 2.3: "sampled one hundred times".
CALIBRATION_SAMPLES = 100


@dataclass(frozen=True)
class Calibration:
    """Result of a calibration.

    Attributes
    ----------
    bias_counts : ndarray, (6,)
        Channel means, counts.
    std_counts : ndarray, (6,)
        Channel standard deviations (ddof = 1), counts.
    samples : int
        Samples per channel.
    note : str
    source : str
        File it was read from, or "<memory>".
    """

    bias_counts: np.ndarray
    std_counts: np.ndarray
    samples: int
    note: str = ""
    source: str = "<memory>"

    def __post_init__(self):
        for name in ("bias_counts", "std_counts"):
            a = np.array(getattr(self, name), dtype=float).reshape(-1)
            if a.shape != (6,) or not np.all(np.isfinite(a)):
                raise ValueError(f"Calibration.{name} must be 6 finite numbers, got {a.tolist()}")
            object.__setattr__(self, name, read_only(a))
        if np.any(self.std_counts < 0):
            raise ValueError(f"Calibration.std_counts must be >= 0, got {self.std_counts.tolist()}")
        if isinstance(self.samples, bool) or int(self.samples) != self.samples or self.samples < 2:
            raise ValueError(f"Calibration.samples must be an integer >= 2, got {self.samples!r}")
        object.__setattr__(self, "samples", int(self.samples))


def statistics(samples) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation per channel (report 2.3).

    Parameters
    ----------
    samples : array_like, (k, 6)
        k >= 2 samples of the six channels, counts.

    Returns
    -------
    mean : ndarray, (6,)
    std : ndarray, (6,)
        Sample standard deviation, ddof = 1.
    """
    a = np.asarray(samples, dtype=float)
    if a.ndim != 2 or a.shape[1] != 6 or a.shape[0] < 2:
        raise ValueError(f"calibration needs k >= 2 samples of 6 channels, got shape {a.shape}")
    return a.mean(axis=0), a.std(axis=0, ddof=1)


@dataclass(frozen=True)
class CalibrationParams:
    """Parameters of the calibration routine.

    Attributes
    ----------
    samples : int
        Samples per channel.
    """

    # report 2.3: one hundred samples per channel
    samples: int = CALIBRATION_SAMPLES

    def __post_init__(self):
        if isinstance(self.samples, bool) or int(self.samples) != self.samples or self.samples < 2:
            raise ValueError(f"calibration samples must be an integer >= 2, got {self.samples!r}")


@dataclass(frozen=True)
class CalibrationState:
    """Samples collected so far and, once complete, the result.

    Attributes
    ----------
    collected : ndarray, (k, 6)
        Counts, in sampling order.
    result : Calibration or None
        Set when ``samples`` samples are in; later samples are ignored.
    """

    collected: np.ndarray
    result: Calibration | None = None

    @property
    def done(self) -> bool:
        return self.result is not None


def initial_state() -> CalibrationState:
    """No samples yet."""
    return CalibrationState(collected=read_only(np.zeros((0, 6))))


def step(params: CalibrationParams, state: CalibrationState, counts,
         note: str = "") -> CalibrationState:
    """Take one sample of the six channels; finish at ``params.samples``.

    Parameters
    ----------
    params : CalibrationParams
    state : CalibrationState
    counts : array_like, (6,)
        A/D channels, counts, sensor unloaded.
    note : str
        Note stored with the result.

    Returns
    -------
    CalibrationState
        With the result once complete (unchanged after that).
    """
    if state.done:
        return state
    c = np.asarray(counts, dtype=float).reshape(-1)
    if c.shape != (6,):
        raise ValueError(f"adc counts must have 6 entries, got shape {c.shape}")
    collected = read_only(np.vstack([state.collected, c]))
    if collected.shape[0] < params.samples:
        return CalibrationState(collected=collected)
    mean, std = statistics(collected)
    return CalibrationState(collected=collected,
                            result=Calibration(mean, std, collected.shape[0], note=note))


def _toml_string(s: str) -> str:
    out = ['"']
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_floats(a) -> str:
    return "[" + ", ".join(repr(float(v)) for v in a) + "]"


def write_calibration(path, cal: Calibration) -> Path:
    """Write a calibration file (format in the module docstring).

    Parameters
    ----------
    path : str or Path
    cal : Calibration

    Returns
    -------
    Path
    """
    path = Path(path)
    text = (
        "# VES force-sensor calibration (report 2.3): per-channel mean (bias) and standard\n"
        "# deviation (ddof = 1) of the A/D counts with the sensor unloaded.\n"
        "# Read by components/controller/calibration.py:load_calibration.\n"
        f"note = {_toml_string(cal.note)}\n"
        f"samples = {int(cal.samples)}\n"
        f"bias = {_toml_floats(cal.bias_counts)}   # counts\n"
        f"std = {_toml_floats(cal.std_counts)}   # counts\n"
    )
    path.parent.mkdir(parents=True, exist_ok=True)  # e.g. results/ on a fresh checkout
    path.write_text(text, encoding="utf-8")
    return path


def load_calibration(path) -> Calibration:
    """Read and validate a calibration file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Calibration

    Raises
    ------
    DataFileError
        Naming the file and every problem with its field.
    """
    path = Path(path)
    what = "calibration file"
    data = read_toml(path, what)
    rd = Reader(data, path, what)
    rd.unknown_keys(data, {"note", "samples", "bias", "std"}, "")
    note = rd.string(data, "note", "note", required=False, default="")
    samples = rd.integer(data, "samples", "samples", minimum=2)
    bias = rd.array(data, "bias", "bias", (6,))
    std = rd.array(data, "std", "std", (6,), nonnegative=True)
    rd.finish()
    return Calibration(bias, std, samples, note=note or "", source=str(path))
