"""Stewart platform geometry: the one source of platform numbers (docs/CONVENTIONS.md).

Every component that needs joint coordinates, leg limits, the transducer scale
(report eq (2.7b), report C.13 LegOffset/LegScale) or the safety limits (report C,
Safety Checks) reads them through :func:`load_geometry` from
``components/stewart/geometry.toml`` (or a user file with the same layout).

File layout (TOML; lengths in m, angles in deg at this boundary, converted to rad
once here):

``[design]``
    ``base_radius_m``, ``platform_radius_m``, ``pair_centres_deg`` (3 angles of
    the base joint pairs), ``base_half_separation_deg``,
    ``platform_half_separation_deg``, ``platform_rotation_deg``, ``home_height_m``.
    Joints are computed from these (see :func:`joints_from_design`).
``[explicit]`` (optional, overrides ``[design]`` item by item)
    ``base_joints_m`` (6 x [x, y, z] in {I}), ``platform_joints_m`` (6 x [x, y, z]
    in {P}), ``home_position_m`` ([x, y, z]), ``home_angles_deg``
    ([alpha, beta, gamma]). Row i is leg i.
``[limits]``
    ``leg_min_m``, ``leg_max_m``, ``leg_offset_m``, ``workspace_translation_m``,
    ``workspace_rotation_deg``, ``universal_joint_max_deg``,
    ``spherical_joint_max_deg``, ``leg_diameter_m``.
``[transducer]``
    ``counts_per_inch`` (report eq (2.7b)), ``counter_bits`` (report 2.4:
    fourteen bit counter).

Leg numbering (design form): legs 1..6 in increasing base-joint angle starting at
the lowest angle of the first pair (-10 deg for the default). The two legs of the
base pair centred at c_k fan out to the two neighbouring platform pairs: leg 2k-1
(base c_k - s_b) goes to the platform joint at c_k - rot + s_p, leg 2k (base
c_k + s_b) to c_k + rot - s_p, with s_b, s_p the half separations and rot the
platform rotation. For the default this pairs base 350(-10)/10/110/130/230/250 deg
with platform 310/50/70/170/190/290 deg, all legs the same length at home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..datafile import DataFileError, Reader, read_toml
from ..units import INCH_M
from . import kinematics

__all__ = [
    "StewartGeometry",
    "GeometryError",
    "load_geometry",
    "joints_from_design",
    "DEFAULT_GEOMETRY_FILE",
]

DEFAULT_GEOMETRY_FILE: Path = Path(__file__).with_name("geometry.toml")



class GeometryError(DataFileError):
    """A geometry file is missing, unreadable or malformed: a :class:`DataFileError`
    whose message names the file and every offending field."""


@dataclass(frozen=True)
class StewartGeometry:
    """Geometry and limits of the 6-6 Stewart platform (SI units, rad).

    Attributes
    ----------
    base_joints : ndarray, (6,3)
        B_i, universal-joint centres in {I}, m (z = 0 for the design form).
    platform_joints : ndarray, (6,3)
        P_i, spherical-joint centres in {P}, m (z = 0 for the design form).
    home_pose : ndarray, (6,)
        x, y, z [m], alpha, beta, gamma [rad] of {P} in {I} at home.
    leg_min_m, leg_max_m : float
        Physical actuator end stops, m (report C, Actuator Limits).
    leg_offset_m : float
        Leg length at transducer count 0, m (report C.13 LegOffset).
    counts_per_inch : float
        Temposonics gain, counts/in (report eq (2.7b)).
    workspace_translation_m : float
        Motion limit about home per translation axis, m (report C, Motion Limits).
    workspace_rotation_rad : float
        Motion limit about home per angle, rad (report C, Motion Limits).
    universal_joint_max_rad : float
        Largest allowed angle between a leg axis and the base normal, rad.
    spherical_joint_max_rad : float
        Largest allowed angle between a leg axis and the platform normal, rad.
    leg_diameter_m : float
        Collision check: minimum allowed distance between adjacent leg axes, m.
    source : str
        File the geometry was read from.
    counter_bits : int
        Width of the Temposonics transit-time counter (report 2.4: fourteen bit).
    """

    base_joints: np.ndarray
    platform_joints: np.ndarray
    home_pose: np.ndarray
    leg_min_m: float
    leg_max_m: float
    leg_offset_m: float
    counts_per_inch: float
    workspace_translation_m: float
    workspace_rotation_rad: float
    universal_joint_max_rad: float
    spherical_joint_max_rad: float
    leg_diameter_m: float
    source: str
    counter_bits: int = 14
    #: base_joints as 6 rows of 3 floats (derived, not given): the kinematics' float forms
    #: read them every control step
    base_joint_rows: list = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        # Frozen means frozen: a geometry shared by several components must not
        # be changed through one of them.
        for name, shape in (("base_joints", (6, 3)), ("platform_joints", (6, 3)), ("home_pose", (6,))):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != shape:
                raise ValueError(f"StewartGeometry.{name} must have shape {shape}, got {arr.shape}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "base_joint_rows", self.base_joints.tolist())

    @property
    def leg_scale_m(self) -> float:
        """Metres per transducer count (report C.13 LegScale) = 0.0254 / counts_per_inch."""
        return INCH_M / self.counts_per_inch

    @property
    def counter_max_counts(self) -> int:
        """Largest count the transducer counter holds, 2**counter_bits - 1."""
        return (1 << self.counter_bits) - 1


def joints_from_design(
    base_radius_m: float,
    platform_radius_m: float,
    pair_centres_rad,
    base_half_separation_rad: float,
    platform_half_separation_rad: float,
    platform_rotation_rad: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint coordinates of a 6-6 platform with paired joints (DESIGN section 8).

    Parameters
    ----------
    base_radius_m, platform_radius_m : float
        Joint circle radii, m.
    pair_centres_rad : array_like, (3,)
        Angles c_k of the base joint pairs, rad.
    base_half_separation_rad, platform_half_separation_rad : float
        Half the angle between the two joints of a pair, rad.
    platform_rotation_rad : float
        Angle between a base pair centre and the neighbouring platform pair centres.

    Returns
    -------
    base_joints : ndarray, (6,3)
        In {I}, z = 0; row 2k-2 at c_k - s_b, row 2k-1 at c_k + s_b.
    platform_joints : ndarray, (6,3)
        In {P}, z = 0; row 2k-2 at c_k - rot + s_p, row 2k-1 at c_k + rot - s_p.
    """
    base_angles = []
    plat_angles = []
    for c in pair_centres_rad:
        base_angles += [c - base_half_separation_rad, c + base_half_separation_rad]
        plat_angles += [
            c - platform_rotation_rad + platform_half_separation_rad,
            c + platform_rotation_rad - platform_half_separation_rad,
        ]
    ba = np.asarray(base_angles)
    pa = np.asarray(plat_angles)
    base = np.column_stack([base_radius_m * np.cos(ba), base_radius_m * np.sin(ba), np.zeros(6)])
    plat = np.column_stack(
        [platform_radius_m * np.cos(pa), platform_radius_m * np.sin(pa), np.zeros(6)]
    )
    return base, plat


# Field kinds per section: "pos" finite > 0, "num" finite, "int" positive integer,
# "vec3" 3 finite numbers, "joints" 6 x 3 finite numbers.
_DESIGN_KEYS = {
    "base_radius_m": "pos",
    "platform_radius_m": "pos",
    "pair_centres_deg": "vec3",
    "base_half_separation_deg": "num",
    "platform_half_separation_deg": "num",
    "platform_rotation_deg": "num",
    "home_height_m": "pos",
}
_EXPLICIT_KEYS = {
    "base_joints_m": "joints",
    "platform_joints_m": "joints",
    "home_position_m": "vec3",
    "home_angles_deg": "vec3",
}
_LIMIT_KEYS = {
    "leg_min_m": "pos",
    "leg_max_m": "pos",
    "leg_offset_m": "num",
    "workspace_translation_m": "pos",
    "workspace_rotation_deg": "pos",
    "universal_joint_max_deg": "pos",
    "spherical_joint_max_deg": "pos",
    "leg_diameter_m": "pos",
}
_TRANSDUCER_KEYS = {
    "counts_per_inch": "pos",
    "counter_bits": "int",
}
_SECTIONS = {
    "design": _DESIGN_KEYS,
    "explicit": _EXPLICIT_KEYS,
    "limits": _LIMIT_KEYS,
    "transducer": _TRANSDUCER_KEYS,
}
# [design] is needed only for items [explicit] does not give; its fields are
# then reported one by one.
_OPTIONAL_SECTIONS = {"explicit", "design"}


class _Reader(Reader):
    """The project's data-file reader (:class:`components.datafile.Reader`) with the
    geometry file's value kinds by name, addressed as ``section.key``."""

    def get(self, section: str, key: str, kind: str, required: bool = True):
        field = f"{section}.{key}"
        sec = self.data.get(section)
        sec = sec if isinstance(sec, dict) else {}
        if kind == "num":
            return self.number(sec, key, field, required=required)
        if kind == "pos":
            return self.number(sec, key, field, required=required, positive=True)
        if kind == "int":
            return self.integer(sec, key, field, required=required, minimum=1)
        if kind in _SHAPES:
            return self.array(sec, key, field, _SHAPES[kind], required=required)
        raise AssertionError(kind)  # pragma: no cover

    def check_unknown(self) -> None:
        for section, value in self.data.items():
            if section not in _SECTIONS:
                self.problem(section, f"unknown section; expected one of {', '.join(sorted(_SECTIONS))}")
            elif not isinstance(value, dict):
                self.problem(section, "must be a table")
            else:
                self.unknown_keys(value, set(_SECTIONS[section]), section)
        for section in _SECTIONS:
            if section not in _OPTIONAL_SECTIONS and section not in self.data:
                self.problem(section, "missing section")


_SHAPES = {"vec3": (3,), "joints": (6, 3)}
_WHAT = "Stewart geometry"


def load_geometry(path=None) -> StewartGeometry:
    """Read and validate a Stewart geometry file.

    Parameters
    ----------
    path : str or Path, optional
        TOML file; None reads :data:`DEFAULT_GEOMETRY_FILE`.

    Returns
    -------
    StewartGeometry

    Raises
    ------
    GeometryError
        The file cannot be read or parsed, or any field is missing, non-numeric,
        mis-shaped or inconsistent; one message names the file and lists every
        offending field.
    """
    path = Path(DEFAULT_GEOMETRY_FILE if path is None else path)
    try:
        data = read_toml(path, _WHAT)
    except DataFileError as exc:
        raise GeometryError(path, exc.problems, _WHAT) from None

    rd = _Reader(data, path, _WHAT)
    rd.check_unknown()

    # Explicit coordinates override the design parameters item by item, so the
    # design fields are required only for the items not given explicitly.
    base = rd.get("explicit", "base_joints_m", "joints", required=False)
    plat = rd.get("explicit", "platform_joints_m", "joints", required=False)
    home_pos = rd.get("explicit", "home_position_m", "vec3", required=False)
    home_ang = rd.get("explicit", "home_angles_deg", "vec3", required=False)
    explicit = data.get("explicit", {}) if isinstance(data.get("explicit"), dict) else {}

    need_joints = "base_joints_m" not in explicit or "platform_joints_m" not in explicit
    need_height = "home_position_m" not in explicit
    # Design fields that are present are validated even when overridden, so a
    # malformed file is never accepted silently.
    d = {
        k: rd.get("design", k, kind, required=need_height if k == "home_height_m" else need_joints)
        for k, kind in _DESIGN_KEYS.items()
    }
    for key in ("base_half_separation_deg", "platform_half_separation_deg"):
        if d[key] is not None and not 0.0 <= d[key] < 60.0:
            rd.problem(f"design.{key}", f"must be in [0, 60) deg, got {d[key]!r}")
            d[key] = None
    joint_keys = [k for k in _DESIGN_KEYS if k != "home_height_m"]
    if need_joints and all(d[k] is not None for k in joint_keys):
        deg = math.pi / 180.0
        b_design, p_design = joints_from_design(
            d["base_radius_m"],
            d["platform_radius_m"],
            d["pair_centres_deg"] * deg,
            d["base_half_separation_deg"] * deg,
            d["platform_half_separation_deg"] * deg,
            d["platform_rotation_deg"] * deg,
        )
        base = b_design if "base_joints_m" not in explicit else base
        plat = p_design if "platform_joints_m" not in explicit else plat
    height = d["home_height_m"] if need_height else None

    lim = {k: rd.get("limits", k, kind) for k, kind in _LIMIT_KEYS.items()}
    tr = {k: rd.get("transducer", k, kind) for k, kind in _TRANSDUCER_KEYS.items()}

    if home_pos is None and height is not None:
        home_pos = np.array([0.0, 0.0, height])
    if home_ang is None and "home_angles_deg" not in explicit:
        home_ang = np.zeros(3)

    # Consistency of the limits among themselves.
    if lim["leg_min_m"] is not None and lim["leg_max_m"] is not None:
        if lim["leg_min_m"] >= lim["leg_max_m"]:
            rd.problem(
                "limits.leg_min_m",
                f"must be less than limits.leg_max_m ({lim['leg_min_m']!r} >= {lim['leg_max_m']!r})",
            )
    for key in ("workspace_rotation_deg", "universal_joint_max_deg", "spherical_joint_max_deg"):
        if lim[key] is not None and lim[key] >= 90.0:
            rd.problem(f"limits.{key}", f"must be below 90 deg, got {lim[key]!r}")
    if home_ang is not None and np.any(np.abs(home_ang) >= 90.0):
        rd.problem("explicit.home_angles_deg", "every angle must be within +-90 deg")

    # The transducer counter must represent every length between the end stops
    # (report C.13: count = (L - LegOffset) / LegScale).
    if (
        None not in (lim["leg_min_m"], lim["leg_max_m"], lim["leg_offset_m"])
        and None not in tr.values()
        and lim["leg_min_m"] < lim["leg_max_m"]
    ):
        scale = INCH_M / tr["counts_per_inch"]
        c_min = (lim["leg_min_m"] - lim["leg_offset_m"]) / scale
        c_max = (lim["leg_max_m"] - lim["leg_offset_m"]) / scale
        c_top = (1 << tr["counter_bits"]) - 1
        if c_min < 0:
            rd.problem(
                "limits.leg_offset_m",
                f"must not exceed limits.leg_min_m (count at leg_min would be {c_min:.1f} < 0)",
            )
        if c_max > c_top:
            rd.problem(
                "limits.leg_max_m",
                f"count at leg_max ({c_max:.1f}) exceeds the {tr['counter_bits']}-bit "
                f"counter ({c_top}); reduce the stroke or raise limits.leg_offset_m",
            )

    if rd.problems:
        raise GeometryError(path, rd.problems, _WHAT)

    deg = math.pi / 180.0
    geom = StewartGeometry(
        base_joints=base,
        platform_joints=plat,
        home_pose=np.concatenate([home_pos, home_ang * deg]),
        leg_min_m=lim["leg_min_m"],
        leg_max_m=lim["leg_max_m"],
        leg_offset_m=lim["leg_offset_m"],
        counts_per_inch=tr["counts_per_inch"],
        workspace_translation_m=lim["workspace_translation_m"],
        workspace_rotation_rad=lim["workspace_rotation_deg"] * deg,
        universal_joint_max_rad=lim["universal_joint_max_deg"] * deg,
        spherical_joint_max_rad=lim["spherical_joint_max_deg"] * deg,
        leg_diameter_m=lim["leg_diameter_m"],
        source=str(path),
        counter_bits=tr["counter_bits"],
    )
    _check_home(geom, rd)
    if rd.problems:
        raise GeometryError(path, rd.problems, _WHAT)
    return geom


def _check_home(geom: StewartGeometry, rd: _Reader) -> None:
    """The home pose must itself pass every geometric safety limit."""
    home = geom.home_pose
    lengths = kinematics.inverse_kinematics(geom, home)
    if np.any(lengths < geom.leg_min_m) or np.any(lengths > geom.leg_max_m):
        rd.problem(
            "limits.leg_min_m/leg_max_m",
            f"home leg lengths {np.round(lengths, 4).tolist()} m outside "
            f"[{geom.leg_min_m}, {geom.leg_max_m}] m",
        )
    uj, sj = kinematics.joint_angles(geom, home)
    if np.max(uj) > geom.universal_joint_max_rad:
        rd.problem(
            "limits.universal_joint_max_deg",
            f"home pose exceeds it ({math.degrees(np.max(uj)):.2f} deg)",
        )
    if np.max(sj) > geom.spherical_joint_max_rad:
        rd.problem(
            "limits.spherical_joint_max_deg",
            f"home pose exceeds it ({math.degrees(np.max(sj)):.2f} deg)",
        )
    dmin = float(np.min(kinematics.adjacent_leg_distances(geom, home)))
    if dmin < geom.leg_diameter_m:
        rd.problem(
            "limits.leg_diameter_m",
            f"adjacent legs collide at home (distance {dmin:.4f} m < {geom.leg_diameter_m} m)",
        )
