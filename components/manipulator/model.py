"""Robot data files: kinematics (Craig's modified DH) and mass data of serial robots.

One TOML file per robot (report 2.1: "additional manipulators are created by substituting
the new mass parameters into the files"); the built-in ones are ``robots/puma560.toml``
(report table 2.1) and ``robots/doss.toml`` (report table 2.2). Every component that needs
a robot's numbers (the robot core, the controller's gravity compensation, the direct
SRMS simulation) reads them through :func:`load_robot` (DESIGN section 9).

File format (TOML, SI units)
----------------------------
Top level
    ``name`` (string), ``description`` (string, optional).
``[base]``
    ``origin_m`` (3,): origin of frame 0 in the mounting-flange frame {F} (the robot base
    frame of DESIGN section 5, axes parallel to {P}); ``rotation_xyz_rad`` (3,), optional,
    X-Y-Z fixed-axis angles of frame 0 in {F} (R = Rz Ry Rx, as poses), default zero.
``[[joints]]`` (n >= 1 tables, joint 1 first)
    ``type = "revolute"`` (the only type supported); ``alpha_rad`` (alpha_{i-1}),
    ``a_m`` (a_{i-1}), ``d_m`` (d_i), ``theta_offset_rad`` (optional, default 0):
    Craig's modified DH, T_{i-1,i} = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i) with
    theta_i = q_i + theta_offset_i; ``limits_rad = [q_min, q_max]`` on q_i;
    ``name`` (optional).
``[[links]]`` (n + 1 tables, link 0 first: the link fixed to frame 0)
    ``mass_kg`` (>= 0); ``com_m`` (3,), centre of mass in frame i; ``inertia_kgm2``,
    inertia about the centre of mass, axes of frame i, either (Ixx, Iyy, Izz, Ixy, Ixz,
    Iyz) or a 3 x 3 matrix. The products are tensor elements (I_xy = -integral(x y dm)),
    the convention of the inertia vectors of DESIGN section 5. ``name`` (optional).
    ``accept_nonphysical_inertia`` (optional string, the reason): the inertia must be
    symmetric positive semi-definite always; principal moments that break the triangle
    inequality (I1 + I2 >= I3, which every real body satisfies) are refused unless this
    field says why the file keeps them (report tables 2.1 and 2.2 contain such rows).
``[payload]`` (optional)
    ``mass_kg``, ``com_m``, ``inertia_kgm2`` as a link, in frame n (the last link, which
    carries the tool flange); ``accept_nonphysical_inertia`` as for links.

Every angle field may be given in degrees instead with the suffix ``_deg``
(``alpha_deg``, ``theta_offset_deg``, ``limits_deg``, ``rotation_xyz_deg``); one of the
two, not both. A malformed file is refused with one
:class:`~..datafile.DataFileError` naming the file and every bad field; fields are
numbered as the report numbers joints and links: ``joints[1]`` is joint 1 (the first
table), ``links[0]`` is link 0 (the first table).

Frames and names: {F} is the robot's mounting-flange (base) frame; frame i is the
modified-DH frame of link i (on joint axis i); ``T_F_i`` maps frame-i coordinates to
{F}.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..arrays import read_only
from ..datafile import DataFileError, Reader, read_toml
from ..frames import rotation_x, rotation_xyz, rotation_z

__all__ = [
    "ROBOTS_DIR",
    "BUILTIN_ROBOTS",
    "Joint",
    "Body",
    "RobotModel",
    "load_robot",
    "with_payload",
    "payload_at",
    "PAYLOAD_DISTANCE_M",
    "robot_path",
    "inertia_from_vector",
    "inertia_to_vector",
    "dh_transform",
    "link_transforms",
    "body_coms",
    "mass_properties",
    "mass_properties_floats",
]

ROBOTS_DIR = Path(__file__).with_name("robots")
#: Names that :func:`load_robot` resolves to the files in ``robots/``.
BUILTIN_ROBOTS = ("doss", "none", "puma560")

# Relative tolerance on inertia symmetry and positive semi-definiteness, against the
# largest element: TOML numbers are exact decimals, so a genuinely symmetric matrix is
# symmetric to the last bit; 1e-9 only forgives a 3 x 3 matrix computed elsewhere and
# printed with ~10 digits.
_INERTIA_RTOL = 1e-9

_FILE_WHAT = "robot file"


def inertia_from_vector(v) -> np.ndarray:
    """(Ixx, Iyy, Izz, Ixy, Ixz, Iyz) -> symmetric (3, 3) tensor, kg m^2."""
    ixx, iyy, izz, ixy, ixz, iyz = (float(x) for x in v)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def inertia_to_vector(inertia) -> np.ndarray:
    """Symmetric (3, 3) tensor -> (Ixx, Iyy, Izz, Ixy, Ixz, Iyz), kg m^2 (DESIGN 5)."""
    i = np.asarray(inertia, dtype=float)
    return np.array([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])


@dataclass(frozen=True)
class Joint:
    """One revolute joint in Craig's modified DH (report appendix A).

    Attributes
    ----------
    name : str
    alpha : float
        alpha_{i-1}, rad: twist from axis i-1 to axis i about x_{i-1}.
    a : float
        a_{i-1}, m: distance from axis i-1 to axis i along x_{i-1}.
    d : float
        d_i, m: offset along z_i.
    theta_offset : float
        rad; theta_i = q_i + theta_offset.
    q_min, q_max : float
        Joint limits on q_i, rad.
    type : str
        "revolute".
    """

    name: str
    alpha: float
    a: float
    d: float
    theta_offset: float
    q_min: float
    q_max: float
    type: str = "revolute"


@dataclass(frozen=True, eq=False)
class Body:
    """A rigid body (a link or the payload) in its own frame.

    Attributes
    ----------
    name : str
    mass : float
        kg, >= 0.
    com : ndarray, (3,)
        Centre of mass in the body's frame, m.
    inertia : ndarray, (3, 3)
        Inertia tensor about the centre of mass, axes of the body's frame, kg m^2.
    """

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "com", read_only(self.com))
        object.__setattr__(self, "inertia", read_only(self.inertia))


def _combine(a: Body, b: Body, name: str) -> Body:
    """Two bodies given in the same frame as one (mass, centre of mass, parallel axes)."""
    m = a.mass + b.mass
    com = (a.mass * a.com + b.mass * b.com) / m if m > 0 else a.com.copy()
    inertia = a.inertia + b.inertia
    for body in (a, b):
        r = body.com - com
        inertia = inertia + body.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return Body(name, m, com, inertia)


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A serial robot: modified-DH joints, links 0..n and an optional payload.

    Construct with :func:`load_robot`. Arrays are read-only; derived per-joint arrays and
    the constants of the Newton-Euler recursion are precomputed here once. Equality is
    identity (the model holds arrays).

    Attributes
    ----------
    name, description, source : str
        ``source`` is the file it was read from.
    base_origin : ndarray, (3,)
        Origin of frame 0 in the flange frame {F}, m.
    base_rotation : ndarray, (3, 3)
        Rotation frame 0 -> {F}.
    joints : tuple of Joint, length n
    links : tuple of Body, length n + 1
        Link i in frame i; link 0 (pedestal, mounting block) in frame 0.
    payload : Body or None
        In frame n.
    n : int
        Number of joints.
    q_min, q_max : ndarray, (n,)
        Joint limits, rad.
    bodies : tuple of Body, length n + 1
        The links with the payload merged into link n: the rigid bodies the dynamics
        moves (the payload is rigidly fixed to link n).
    """

    name: str
    description: str
    source: str
    base_origin: np.ndarray
    base_rotation: np.ndarray
    joints: tuple
    links: tuple
    payload: Body | None = None
    n: int = field(init=False)
    q_min: np.ndarray = field(init=False, repr=False)
    q_max: np.ndarray = field(init=False, repr=False)
    bodies: tuple = field(init=False, repr=False)
    # Arrays used by the kinematics and mass properties (read-only).
    _cos_alpha: np.ndarray = field(init=False, repr=False)
    _sin_alpha: np.ndarray = field(init=False, repr=False)
    _p_fixed: np.ndarray = field(init=False, repr=False)       # (n, 3) origin i in frame i-1
    _offset: np.ndarray = field(init=False, repr=False)
    _masses: np.ndarray = field(init=False, repr=False)        # (n+1,)
    _coms: np.ndarray = field(init=False, repr=False)          # (n+1, 3)
    _inertias: np.ndarray = field(init=False, repr=False)      # (n+1, 3, 3)
    _ne: tuple = field(init=False, repr=False)                 # plain-float constants
    _mp: tuple = field(init=False, repr=False)                 # mass-property constants
    _ne_links: tuple = field(init=False, repr=False)           # Newton-Euler, per link

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "base_origin", read_only(self.base_origin))
        set_(self, "base_rotation", read_only(self.base_rotation))
        set_(self, "joints", tuple(self.joints))
        set_(self, "links", tuple(self.links))
        n = len(self.joints)
        if n < 1 or len(self.links) != n + 1:
            raise ValueError(f"RobotModel needs n >= 1 joints and n + 1 links, got "
                             f"{n} joints and {len(self.links)} links")
        set_(self, "n", n)
        alpha = np.array([j.alpha for j in self.joints])
        a = np.array([j.a for j in self.joints])
        d = np.array([j.d for j in self.joints])
        ca, sa = np.cos(alpha), np.sin(alpha)
        # Origin of frame i in frame i-1: Rx(alpha) (a, 0, 0) + Rx(alpha) Rz(theta) (0, 0, d)
        # = (a, -sin(alpha) d, cos(alpha) d), independent of theta.
        p_fixed = np.column_stack([a, -sa * d, ca * d])
        set_(self, "_cos_alpha", read_only(ca))
        set_(self, "_sin_alpha", read_only(sa))
        set_(self, "_p_fixed", read_only(p_fixed))
        set_(self, "_offset", read_only([j.theta_offset for j in self.joints]))
        set_(self, "q_min", read_only([j.q_min for j in self.joints]))
        set_(self, "q_max", read_only([j.q_max for j in self.joints]))
        bodies = list(self.links)
        if self.payload is not None:
            bodies[-1] = _combine(bodies[-1], self.payload, bodies[-1].name + "+payload")
        set_(self, "bodies", tuple(bodies))
        set_(self, "_masses", read_only([b.mass for b in bodies]))
        set_(self, "_coms", read_only([b.com for b in bodies]))
        set_(self, "_inertias", read_only([b.inertia for b in bodies]))
        # Constants of the Newton-Euler recursion as Python floats: per-step cost is
        # dominated by interpreter overhead, and plain floats avoid numpy's per-call cost
        # on 3-vectors (see dynamics.py).
        def t3(v):
            return tuple(float(x) for x in v)

        def t33(m):
            return tuple(t3(r) for r in m)

        set_(self, "_ne", (
            tuple(float(x) for x in ca), tuple(float(x) for x in sa),
            tuple(t3(p) for p in p_fixed), tuple(float(x) for x in self._offset),
            tuple(float(b.mass) for b in bodies), tuple(t3(b.com) for b in bodies),
            tuple(t33(b.inertia) for b in bodies),
            t33(self.base_rotation), t3(self.base_origin),
        ))
        set_(self, "_mp", _mass_constants(self, bodies, ca, sa, p_fixed))
        # The same per link for the written-out recursion of dynamics.newton_euler_floats:
        # bodies (m, c, I by rows, I diagonal?) and joints (offset, cos/sin alpha, P).
        set_(self, "_ne_links", (
            tuple((float(b.mass), *t3(b.com), *(float(x) for x in np.ravel(b.inertia)),
                   bool(not np.any(b.inertia - np.diag(np.diag(b.inertia))))) for b in bodies),
            tuple((float(o), float(c), float(s_), *t3(pf))
                  for o, c, s_, pf in zip(self._offset, ca, sa, p_fixed)),
        ))

    @property
    def total_mass(self) -> float:
        """Mass of the robot (links 0..n and payload), kg."""
        return float(self._masses.sum())

    @property
    def joint_names(self) -> tuple:
        return tuple(j.name for j in self.joints)


#: Where a payload given by its mass sits unless told: on the last joint's axis (z of frame
#: n), this far from frame n's origin, m (an assumption: the report gives no tool geometry;
#: the robot files' own payload example uses it).
PAYLOAD_DISTANCE_M = 0.1


def payload_at(model: RobotModel, mass_kg: float, distance_m: float = PAYLOAD_DISTANCE_M) -> RobotModel:
    """:func:`with_payload` of a point mass on the last joint's axis, ``distance_m`` from
    frame n's origin: the robot FMU's and the controller's ``payload.mass`` and
    ``payload.distance``."""
    d = float(distance_m)
    if not math.isfinite(d):
        raise ValueError(f"payload.distance must be finite, got {distance_m!r}")
    return with_payload(model, mass_kg, (0.0, 0.0, d))


def with_payload(model: RobotModel, mass_kg: float, com_m=(0.0, 0.0, 0.0)) -> RobotModel:
    """The robot carrying a further point mass ``mass_kg`` at ``com_m`` in frame n (the last
    link, which carries the tool flange), added to the file's own payload if it has one (a
    point mass: a payload's own inertia about its centre is left out, small beside the
    parallel-axis term at the distances of a tool flange). ``mass_kg`` 0 is the model itself."""
    mass = float(mass_kg)
    com = np.asarray(com_m, dtype=float).reshape(-1)
    if not (math.isfinite(mass) and mass >= 0.0):
        raise ValueError(f"payload.mass must be finite and >= 0 kg, got {mass_kg!r}")
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        raise ValueError(f"a payload's centre of mass must be 3 finite numbers (m, in frame {model.n}), got {com.tolist()}")
    if mass == 0.0:
        return model
    point = Body("payload", mass, com, np.zeros((3, 3)))
    payload = point if model.payload is None else _combine(model.payload, point, model.payload.name)
    return RobotModel(model.name, model.description, model.source, model.base_origin, model.base_rotation,
                      model.joints, model.links, payload)


# ---------------------------------------------------------------------------------------
# Loading and validation
# ---------------------------------------------------------------------------------------

def robot_path(path_or_name) -> Path:
    """The file :func:`load_robot` reads: a built-in name or a path."""
    text = str(path_or_name)
    if text in BUILTIN_ROBOTS:
        return ROBOTS_DIR / f"{text}.toml"
    return Path(path_or_name)


def _angle(rd: Reader, table: dict, stem: str, where: str, shape=None, required=True,
           default=None):
    """An angle field given as ``stem_rad`` or ``stem_deg`` (exactly one), in rad."""
    has_rad, has_deg = f"{stem}_rad" in table, f"{stem}_deg" in table
    if has_rad and has_deg:
        rd.problem(f"{where}.{stem}_rad", f"give {stem}_rad or {stem}_deg, not both")
        return None
    if not (has_rad or has_deg):
        if required:
            rd.problem(f"{where}.{stem}_rad", "missing")
            return None
        return default
    key = f"{stem}_rad" if has_rad else f"{stem}_deg"
    if shape is None:
        value = rd.number(table, key, f"{where}.{key}")
    else:
        value = rd.array(table, key, f"{where}.{key}", shape)
    if value is None:
        return None
    return value if has_rad else (np.radians(value) if shape else math.radians(value))


def _check_inertia(rd: Reader, inertia: np.ndarray, field_: str, accept: str | None):
    scale = max(float(np.abs(inertia).max()), 1e-300)
    if np.abs(inertia - inertia.T).max() > _INERTIA_RTOL * scale:
        rd.problem(field_, f"must be symmetric, got {inertia.tolist()}")
        return None
    eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if eig.min() < -_INERTIA_RTOL * scale:
        rd.problem(field_, f"must be positive semi-definite, has principal moment "
                           f"{eig.min():.6g} kg m^2")
        return None
    if accept is None and np.any(eig.sum() - 2.0 * eig < -_INERTIA_RTOL * scale):
        rd.problem(field_, f"principal moments {np.round(eig, 12).tolist()} break the "
                           "triangle inequality (no real body has them); fix them or add "
                           "accept_nonphysical_inertia = \"<reason>\"")
        return None
    return 0.5 * (inertia + inertia.T)


def _body(rd: Reader, t: dict, where: str, default_name: str) -> Body | None:
    rd.unknown_keys(t, {"name", "mass_kg", "com_m", "inertia_kgm2",
                        "accept_nonphysical_inertia"}, where)
    name = rd.string(t, "name", f"{where}.name", required=False, default=default_name)
    mass = rd.number(t, "mass_kg", f"{where}.mass_kg", nonnegative=True)
    com = rd.array(t, "com_m", f"{where}.com_m", (3,))
    accept = rd.string(t, "accept_nonphysical_inertia", f"{where}.accept_nonphysical_inertia",
                       required=False)
    inertia = None
    fld = f"{where}.inertia_kgm2"
    if "inertia_kgm2" not in t:
        rd.problem(fld, "missing")
    else:
        raw = np.asarray(t["inertia_kgm2"], dtype=object)
        shape = (3, 3) if raw.ndim == 2 else (6,)
        arr = rd.array(t, "inertia_kgm2", fld, shape)
        if arr is not None:
            inertia = _check_inertia(rd, inertia_from_vector(arr) if shape == (6,) else arr,
                                     fld, accept)
    if any(v is None for v in (mass, com, inertia)):
        return None
    if mass == 0.0 and np.any(inertia != 0.0):
        rd.problem(fld, "a massless body must have zero inertia")
        return None
    return Body(name, mass, com, inertia)


def _table_list(rd: Reader, data: dict, key: str) -> list:
    value = data.get(key)
    if value is None:
        rd.problem(key, "missing (an array of tables [[%s]])" % key)
        return []
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        rd.problem(key, "must be an array of tables [[%s]]" % key)
        return []
    return value


def load_robot(path_or_name) -> RobotModel:
    """Read and validate a robot data file (a built-in name returns the model read when
    this module was imported: inside an FMU the module's folder may be gone by the time
    a later instance asks for it, so built-in data is never read lazily).

    Parameters
    ----------
    path_or_name : str or Path
        ``"puma560"`` or ``"doss"`` for the built-in files in ``robots/``, or the path of
        a file in the same format (module docstring).

    Returns
    -------
    RobotModel

    Raises
    ------
    DataFileError
        The file is missing, not TOML, or has any bad field; the message names the file
        and lists every problem with its field (``links[2].mass_kg: must not be
        negative, got -1``).
    """
    if isinstance(path_or_name, str) and path_or_name in _BUILTIN_MODELS:
        return _BUILTIN_MODELS[path_or_name]
    return _load_file(path_or_name)


def _load_file(path_or_name) -> RobotModel:
    path = robot_path(path_or_name)
    if not path.exists() and str(path_or_name) not in BUILTIN_ROBOTS and \
            path.suffix == "" and "/" not in str(path_or_name):
        raise DataFileError(path, [f"file not found (built-in robots: {', '.join(BUILTIN_ROBOTS)})"],
                            _FILE_WHAT)
    data = read_toml(path, _FILE_WHAT)
    rd = Reader(data, path, _FILE_WHAT)
    rd.unknown_keys(data, {"name", "description", "base", "joints", "links", "payload"}, "")
    name = rd.string(data, "name", "name")
    description = rd.string(data, "description", "description", required=False, default="")

    base = rd.table(data, "base", "base") or {}
    rd.unknown_keys(base, {"origin_m", "rotation_xyz_rad", "rotation_xyz_deg"}, "base")
    origin = rd.array(base, "origin_m", "base.origin_m", (3,))
    rot = _angle(rd, base, "rotation_xyz", "base", shape=(3,), required=False,
                 default=np.zeros(3))

    joints = []
    jtables = _table_list(rd, data, "joints")
    if data.get("joints") == []:
        rd.problem("joints", "needs at least one joint")
    for i, t in enumerate(jtables):
        w = f"joints[{i + 1}]"
        rd.unknown_keys(t, {"name", "type", "alpha_rad", "alpha_deg", "a_m", "d_m",
                            "theta_offset_rad", "theta_offset_deg", "limits_rad",
                            "limits_deg"}, w)
        jname = rd.string(t, "name", f"{w}.name", required=False, default=f"joint{i + 1}")
        jtype = rd.string(t, "type", f"{w}.type", choices=("revolute",))
        alpha = _angle(rd, t, "alpha", w)
        a = rd.number(t, "a_m", f"{w}.a_m")
        d = rd.number(t, "d_m", f"{w}.d_m")
        off = _angle(rd, t, "theta_offset", w, required=False, default=0.0)
        lim = _angle(rd, t, "limits", w, shape=(2,))
        if lim is not None and not lim[0] < lim[1]:
            key = "limits_rad" if "limits_rad" in t else "limits_deg"
            rd.problem(f"{w}.{key}", f"must be [min, max] with min < max, got {t[key]}")
            lim = None
        if all(v is not None for v in (jname, jtype, alpha, a, d, off, lim)):
            joints.append(Joint(jname, alpha, a, d, off, float(lim[0]), float(lim[1]), jtype))

    links = []
    ltables = _table_list(rd, data, "links")
    if jtables and ltables and len(ltables) != len(jtables) + 1:
        rd.problem("links", f"needs n + 1 = {len(jtables) + 1} links (link 0 first) for "
                            f"{len(jtables)} joints, got {len(ltables)}")
    for i, t in enumerate(ltables):
        links.append(_body(rd, t, f"links[{i}]", f"link{i}"))

    payload = None
    if "payload" in data:
        pt = rd.table(data, "payload", "payload")
        if pt is not None:
            payload = _body(rd, pt, "payload", "payload")
    rd.finish()
    return RobotModel(name=name, description=description, source=str(path),
                      base_origin=origin, base_rotation=rotation_xyz(rot),
                      joints=tuple(joints), links=tuple(links), payload=payload)


# ---------------------------------------------------------------------------------------
# Kinematics and mass properties
# ---------------------------------------------------------------------------------------

def _check_q(model: RobotModel, q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (model.n,):
        raise ValueError(f"{model.name}: q must have shape ({model.n},), got {q.shape}")
    return q


def dh_transform(joint: Joint, q: float) -> np.ndarray:
    """T_{i-1,i} (4, 4) of one joint at q (rad): Rx(alpha) Tx(a) Rz(q + offset) Tz(d)."""
    T = np.eye(4)
    T[:3, :3] = rotation_x(joint.alpha) @ rotation_z(q + joint.theta_offset)
    T[:3, 3] = rotation_x(joint.alpha) @ np.array([joint.a, 0.0, 0.0]) + \
        T[:3, :3] @ np.array([0.0, 0.0, joint.d])
    return T


def link_transforms(model: RobotModel, q) -> np.ndarray:
    """Frames 0..n in the flange frame {F}.

    Parameters
    ----------
    model : RobotModel
    q : array_like, (n,)
        Joint angles, rad.

    Returns
    -------
    T : ndarray, (n + 1, 4, 4)
        ``T[i]`` maps frame-i coordinates to {F} (homogeneous).
    """
    q = _check_q(model, q)
    th = q + model._offset
    ct, st = np.cos(th), np.sin(th)
    ca, sa = model._cos_alpha, model._sin_alpha
    # R_{i-1,i} = Rx(alpha) Rz(theta), all joints at once.
    R = np.empty((model.n, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = ct, -st, 0.0
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = st * ca, ct * ca, -sa
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = st * sa, ct * sa, ca
    T = np.zeros((model.n + 1, 4, 4))
    T[:, 3, 3] = 1.0
    Ri, pi = model.base_rotation, model.base_origin
    T[0, :3, :3], T[0, :3, 3] = Ri, pi
    for i in range(model.n):
        pi = pi + Ri @ model._p_fixed[i]
        Ri = Ri @ R[i]
        T[i + 1, :3, :3], T[i + 1, :3, 3] = Ri, pi
    return T


def body_coms(model: RobotModel, q, transforms=None) -> np.ndarray:
    """Centres of mass of the bodies 0..n (payload merged into n) in {F}, (n + 1, 3), m."""
    T = link_transforms(model, q) if transforms is None else transforms
    return np.einsum("nij,nj->ni", T[:, :3, :3], model._coms) + T[:, :3, 3]


def _sym6(M) -> tuple:
    """(xx, yy, zz, xy, xz, yz) of a symmetric (3, 3) array as floats."""
    return (float(M[0, 0]), float(M[1, 1]), float(M[2, 2]), float(M[0, 1]), float(M[0, 2]),
            float(M[1, 2]))


def _mass_constants(model: RobotModel, bodies, ca, sa, p_fixed) -> tuple:
    """Constants of :func:`mass_properties_floats`, plain floats.

    Per body k in its frame: the first moment m_k c_k and the inertia about the frame
    origin, I_k + m_k (|c_k|^2 E - c_k c_k^T); per joint k (frame k in frame k-1): cos and
    sin of alpha_{k-1}, the origin P_k, and with M_k the mass of bodies k..n, M_k P_k and
    M_k (|P_k|^2 E - P_k P_k^T); the same for the base (frame 0 in {F}).
    """
    own = []
    for b in bodies:
        c = np.asarray(b.com, dtype=float)
        K = np.asarray(b.inertia, dtype=float) + b.mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        own.append(tuple(float(x) for x in b.mass * c) + _sym6(K))
    masses = [float(b.mass) for b in bodies]
    n = len(bodies) - 1

    def shift(M, P):
        P = np.asarray(P, dtype=float)
        return tuple(float(x) for x in M * P) + _sym6(M * (np.dot(P, P) * np.eye(3) - np.outer(P, P)))

    joints = tuple((float(ca[k]), float(sa[k]), *(float(x) for x in p_fixed[k]),
                    *shift(sum(masses[k + 1:]), p_fixed[k])) for k in range(n))
    R = np.asarray(model.base_rotation, dtype=float)
    base = (tuple(tuple(float(x) for x in row) for row in R), bool(np.array_equal(R, np.eye(3))),
            *(float(x) for x in model.base_origin), *shift(sum(masses), model.base_origin))
    return tuple(own), joints, base, float(model._masses.sum())


def _rotate_z_x(C, ct, st, ca, sa):
    """A composite (first moment, inertia about the origin) rotated by Rx(alpha) Rz(theta).

    Two planar rotations of the symmetric tensor instead of R K R^T: Rz on the xy block,
    then Rx on the yz block.
    """
    hx, hy, hz, a, b, c, d, e, f = C                    # K = [[a, d, e], [d, b, f], [e, f, c]]
    c2, s2, cs = ct * ct, st * st, ct * st
    a, b, d = c2 * a - 2.0 * cs * d + s2 * b, s2 * a + 2.0 * cs * d + c2 * b, cs * (a - b) + (c2 - s2) * d
    e, f = ct * e - st * f, st * e + ct * f
    hx, hy = ct * hx - st * hy, st * hx + ct * hy
    if sa != 0.0 or ca != 1.0:                          # Rx(0) = I exactly: nothing to do
        c2, s2, cs = ca * ca, sa * sa, ca * sa
        b, c, f = c2 * b - 2.0 * cs * f + s2 * c, s2 * b + 2.0 * cs * f + c2 * c, cs * (b - c) + (c2 - s2) * f
        d, e = ca * d - sa * e, sa * d + ca * e
        hy, hz = ca * hy - sa * hz, sa * hy + ca * hz
    return hx, hy, hz, a, b, c, d, e, f


def _shift(C, px, py, pz, mpx, mpy, mpz, sxx, syy, szz, sxy, sxz, syz):
    """A composite moved to a new origin, from which its old origin is at P: the first
    moment gains M P; the inertia 2 (P.h) E - (P h^T + h P^T) + M (|P|^2 E - P P^T)."""
    hx, hy, hz, a, b, c, d, e, f = C
    return (hx + mpx, hy + mpy, hz + mpz,
            a + 2.0 * (py * hy + pz * hz) + sxx, b + 2.0 * (px * hx + pz * hz) + syy,
            c + 2.0 * (px * hx + py * hy) + szz, d - (px * hy + py * hx) + sxy,
            e - (px * hz + pz * hx) + sxz, f - (py * hz + pz * hy) + syz)


def mass_properties_floats(model: RobotModel, q, cache=None):
    """:func:`mass_properties` on plain floats, optionally reusing an earlier call's work.

    Composite bodies inward (report eqs (B.1)-(B.3) summed as the composite-rigid-body
    recursion): the bodies k..n as one body in frame k, moved into frame k-1 by joint k
    and added to body k-1, down to frame 0 and {F}. The composite of bodies k..n depends
    only on q_{k+1}..q_n, so joints that hold keep theirs: with ``cache`` from the
    previous call only the composites beyond the last joint that moved are recomputed
    (for a robot turning its waist, one joint of six), with the same operations, so the
    results do not depend on the cache; when no joint moved, the previous results are
    returned as they are (what the same operations on the same composite give).

    Parameters
    ----------
    model : RobotModel
    q : sequence of n floats
        Joint angles, rad.
    cache : tuple or None
        The ``cache`` this function returned for the same model, or None.

    Returns
    -------
    mass : float
        kg.
    com : tuple of 3 floats
        Centre of mass in {F}, m (zeros for a massless robot).
    inertia : tuple of 6 floats
        (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about ``com``, axes of {F}, kg m^2.
    cache : tuple
        (model, q, composites, (mass, com, inertia)) for the next call.
    """
    own, joints, base, mass = model._mp
    n = len(joints)
    q = tuple(q)
    if cache is not None and cache[0] is model:
        _, qc, comps, previous = cache
        k = n
        while k > 0 and q[k - 1] == qc[k - 1]:
            k -= 1
        if k == 0:                  # no joint moved: the composites and what follows hold
            return (*previous, cache)
        comps = list(comps)
    else:
        k = n
        comps = [None] * n + [own[n]]
    off = model._ne[3]
    for j in range(k - 1, -1, -1):                      # composite j from composite j + 1
        ca, sa, px, py, pz, *sh = joints[j]
        th = q[j] + off[j]
        C = _shift(_rotate_z_x(comps[j + 1], math.cos(th), math.sin(th), ca, sa), px, py, pz, *sh)
        comps[j] = tuple(x + y for x, y in zip(C, own[j]))
    R, identity, bx, by, bz, *sh = base
    hx, hy, hz, a, b, c, d, e, f = comps[0]
    if not identity:
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
        # R K R^T: A = R K, then the six entries of A R^T
        a00, a01, a02 = r00 * a + r01 * d + r02 * e, r00 * d + r01 * b + r02 * f, r00 * e + r01 * f + r02 * c
        a10, a11, a12 = r10 * a + r11 * d + r12 * e, r10 * d + r11 * b + r12 * f, r10 * e + r11 * f + r12 * c
        a20, a21, a22 = r20 * a + r21 * d + r22 * e, r20 * d + r21 * b + r22 * f, r20 * e + r21 * f + r22 * c
        a, b, c = (a00 * r00 + a01 * r01 + a02 * r02, a10 * r10 + a11 * r11 + a12 * r12,
                   a20 * r20 + a21 * r21 + a22 * r22)
        d, e, f = (a00 * r10 + a01 * r11 + a02 * r12, a00 * r20 + a01 * r21 + a02 * r22,
                   a10 * r20 + a11 * r21 + a12 * r22)
        hx, hy, hz = (r00 * hx + r01 * hy + r02 * hz, r10 * hx + r11 * hy + r12 * hz,
                      r20 * hx + r21 * hy + r22 * hz)
    hx, hy, hz, a, b, c, d, e, f = _shift((hx, hy, hz, a, b, c, d, e, f), bx, by, bz, *sh)
    if mass > 0.0:
        cx, cy, cz = hx / mass, hy / mass, hz / mass
    else:
        cx = cy = cz = 0.0
    # about the centre of mass: minus M (|c|^2 E - c c^T)
    inertia = (a - mass * (cy * cy + cz * cz), b - mass * (cx * cx + cz * cz), c - mass * (cx * cx + cy * cy),
               d + mass * cx * cy, e + mass * cx * cz, f + mass * cy * cz)
    com = (cx, cy, cz)
    return mass, com, inertia, (model, q, tuple(comps), (mass, com, inertia))


def mass_properties(model: RobotModel, q):
    """Mass, centre of mass and inertia of the whole robot in the flange frame {F}.

    The robot is links 0..n and the payload (report 3: the mass matrix [M_1] of the
    robot at its centre of mass, eq (3.1)); computed by :func:`mass_properties_floats`.

    Parameters
    ----------
    model : RobotModel
    q : array_like, (n,)
        Joint angles, rad.

    Returns
    -------
    mass : float
        kg.
    com : ndarray, (3,)
        Centre of mass in {F}, m (zero for a massless robot).
    inertia : ndarray, (3, 3)
        Inertia tensor about ``com``, axes of {F}, kg m^2 (symmetric exactly).
    """
    q = _check_q(model, q)
    mass, com, inertia, _ = mass_properties_floats(model, q.tolist())
    return mass, np.array(com), inertia_from_vector(inertia)


_BUILTIN_MODELS: dict[str, RobotModel] = {}
_BUILTIN_MODELS.update({name: _load_file(name) for name in BUILTIN_ROBOTS})
