"""Finite-element model of the SRMS arm in one configuration, and its modes.

Structure, from the orbiter out (docs/srms_model.md has the figure and the numbers):

    ground -[shoulder yaw]- shoulder link (rigid) -[shoulder pitch]- upper boom (beams)
    -[elbow pitch]- lower boom (beams) -[wrist pitch]- link (rigid) -[wrist yaw]- link
    (rigid) -[wrist roll]- end effector (rigid) - end-effector point (- payload, rigid)

Every node carries 6 displacements in {O} (ux, uy, uz [m], rx, ry, rz [rad], small
rotations). They are not all independent: the model's coordinates q are the booms' free
nodes (6 each) and one relative rotation per joint, and ``u_all = T q``. Master-slave
rows of T make a joint rigid in five directions and free about its axis (the slave's
rotation is the master's plus ``axis * q_joint``), and carry rigid links (``u = u_m +
theta_m x r``). This elimination is exact and adds no penalty stiffness, so K and M stay
well conditioned (Phi^T M Phi = I to 1e-12). The joint springs act on q directly.

K = T^T K_beams T + diag(k_joint), M = T^T M_all T (beams' consistent mass plus lumped
masses with their inertia tensors), and ``K phi = omega^2 M phi`` is solved with
``scipy.linalg.eigh``, whose eigenvectors are mass-normalised (report 3: Phi^T M Phi = I,
Phi^T K Phi = diag(omega^2), eq (3.9)).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import beam
from .arm import BASE_AXES, ArmParams

# The end-effector frame {E} in the end-effector link's frame (URDF B7: x along the roll
# axis): z_E = x_B7 (roll axis, outward), x_E = y_B7, y_E = z_B7.
E_IN_B7 = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def skew(v) -> np.ndarray:
    """[v]x, shape (3, 3): skew(v) @ w = v x w."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def axis_rotation(axis, angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about the unit vector ``axis`` (Rodrigues), (3, 3)."""
    k = skew(np.asarray(axis, float))
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


@dataclass(frozen=True)
class Kinematics:
    """The arm's geometry in one configuration, all in {O}.

    Attributes
    ----------
    joint_points_m : ndarray, shape (6, 3)
        Joint centres [m], shoulder yaw first.
    joint_axes : ndarray, shape (6, 3)
        Unit rotation axes of the joints [-].
    link_frames : ndarray, shape (6, 3, 3)
        Rotation {link i} -> {O} of the link each joint turns (shoulder, upper boom,
        lower boom, wrist pitch-yaw link, wrist yaw-roll link, end effector).
    ee_point_m : ndarray, shape (3,)
        End-effector point (the tip, where a robot's mounting flange sits) [m].
    ee_rotation : ndarray, shape (3, 3)
        Rotation {E} -> {O}; columns are x_E, y_E, z_E in {O}.
    """

    joint_points_m: np.ndarray
    joint_axes: np.ndarray
    link_frames: np.ndarray
    ee_point_m: np.ndarray
    ee_rotation: np.ndarray


def forward_kinematics(arm: ArmParams, q) -> Kinematics:
    """Joint centres, axes and link frames for joint angles ``q`` [rad], shape (6,)."""
    q = np.asarray(q, dtype=float)
    links = [np.array([0.0, 0.0, -arm.shoulder_yaw_to_pitch_m]),
             np.array([arm.booms["upper"].length_m, 0.0, 0.0]),
             np.array([arm.booms["lower"].length_m, 0.0, 0.0]),
             arm.links["wrist_pitch_yaw"].length_m * arm.links["wrist_pitch_yaw"].axis,
             arm.links["wrist_yaw_roll"].length_m * arm.links["wrist_yaw_roll"].axis,
             arm.links["end_effector"].length_m * arm.links["end_effector"].axis]
    rot, p = BASE_AXES.copy(), arm.shoulder_yaw_orbiter_m.copy()
    points, axes, frames = [], [], []
    for joint, qi, link in zip(arm.joints, q, links):
        points.append(p.copy())
        axes.append(rot @ joint.axis)
        rot = rot @ axis_rotation(joint.axis, qi)
        frames.append(rot.copy())
        p = p + rot @ link
    return Kinematics(np.array(points), np.array(axes), np.array(frames), p,
                      frames[-1] @ E_IN_B7)


@dataclass(frozen=True)
class FEModel:
    """Assembled model of one configuration.

    Attributes
    ----------
    K, M : ndarray, shape (n, n)
        Stiffness [N/m, N, N m/rad] and mass [kg, kg m, kg m^2] in the coordinates q.
    T : ndarray, shape (6 N, n)
        All nodes' displacements in {O} from q: ``u_all = T q``.
    node_points_m : ndarray, shape (N, 3)
        Node positions in {O} [m] (joint nodes come in coincident pairs).
    K_beams, M_all : ndarray, shape (6 N, 6 N)
        Beam stiffness and all mass before the elimination (for checks).
    elements : tuple of (int, int)
        Node pairs of the beam elements.
    ee_node : int
        Node of the end-effector point.
    ee_transform : ndarray, shape (6, n)
        End-effector translation [m] and small rotation [rad] in {E} from q.
    joint_dofs : tuple of int
        Index in q of each joint's rotation, shoulder yaw first.
    n_free_nodes : int
        Nodes with six independent DOF (the booms' nodes other than their first).
    kinematics : Kinematics
    payload : bool
        Whether the payload cylinder is attached.
    """

    K: np.ndarray
    M: np.ndarray
    T: np.ndarray
    node_points_m: np.ndarray
    K_beams: np.ndarray
    M_all: np.ndarray
    elements: tuple
    ee_node: int
    ee_transform: np.ndarray
    joint_dofs: tuple
    n_free_nodes: int
    kinematics: Kinematics
    payload: bool

    @property
    def n_dof(self) -> int:
        return self.K.shape[0]

    @property
    def n_nodes(self) -> int:
        return self.node_points_m.shape[0]


class _Builder:
    """Nodes and their rows of T, created in chain order."""

    def __init__(self, n_dof: int):
        self.points: list[np.ndarray] = []
        self.rows: list[np.ndarray] = []
        self.n_dof, self.next_dof = n_dof, 0

    def _add(self, point, rows) -> int:
        self.points.append(np.asarray(point, float))
        self.rows.append(rows)
        return len(self.points) - 1

    def fixed(self, point) -> int:
        return self._add(point, np.zeros((6, self.n_dof)))

    def free(self, point) -> int:
        rows = np.zeros((6, self.n_dof))
        rows[:, self.next_dof:self.next_dof + 6] = np.eye(6)
        self.next_dof += 6
        return self._add(point, rows)

    def joint(self, master: int, axis) -> tuple[int, int]:
        """A node at the master's point turned by a new DOF about ``axis`` (in {O})."""
        rows = self.rows[master].copy()
        rows[3:, self.next_dof] += axis
        self.next_dof += 1
        return self._add(self.points[master], rows), self.next_dof - 1

    def rigid(self, master: int, point) -> int:
        """A node rigidly attached to ``master``: u = u_m + theta_m x r."""
        s = np.eye(6)
        s[:3, 3:] = -skew(np.asarray(point, float) - self.points[master])
        return self._add(point, s @ self.rows[master])


def _inertia6(mass: float, inertia) -> np.ndarray:
    m = np.zeros((6, 6))
    m[:3, :3] = mass * np.eye(3)
    m[3:, 3:] = inertia
    return m


def build_model(arm: ArmParams, configuration, elements_per_boom: int | None = None,
                payload: bool = False) -> FEModel:
    """Assemble K and M of the arm in a configuration.

    Parameters
    ----------
    arm : ArmParams
    configuration : str or array_like, shape (6,)
        A configuration's name or joint angles [rad].
    elements_per_boom : int, optional
        Beam elements per boom (the mesh parameter); default ``arm.elements_per_boom``.
    payload : bool
        Attach ``arm.payload`` rigidly at the end effector.

    Returns
    -------
    FEModel
    """
    n_el = arm.elements_per_boom if elements_per_boom is None else int(elements_per_boom)
    if n_el < 1:
        raise ValueError(f"elements_per_boom must be at least 1, got {n_el}")
    kin = forward_kinematics(arm, arm.joint_angles(configuration))
    b = _Builder(6 + 12 * n_el)
    lumps: list[tuple[int, float, np.ndarray]] = []   # (node, mass, inertia in {O})
    elements: list[tuple[int, int, beam.Section, float, np.ndarray]] = []
    joint_dofs = []

    def body_lump(ref: int, link_name: str, frame: np.ndarray) -> None:
        link = arm.links[link_name]
        node = b.rigid(ref, b.points[ref] + frame @ link.com_m)
        lumps.append((node, link.mass_kg, frame @ link.inertia_kgm2 @ frame.T))

    def boom(start: int, name: str, frame: np.ndarray) -> int:
        bm = arm.booms[name]
        p0, ex = b.points[start], frame[:, 0]
        nodes = [start] + [b.free(p0 + ex * bm.length_m * (i + 1) / n_el) for i in range(n_el)]
        for i, j in zip(nodes, nodes[1:]):
            elements.append((i, j, bm.section, bm.mass_per_length_kg_m, frame[:, 2]))
        lumps.extend([(nodes[0], bm.end_mass_kg, np.zeros((3, 3))),
                      (nodes[-1], bm.end_mass_kg, np.zeros((3, 3)))])
        return nodes[-1]

    pts, axes, frames = kin.joint_points_m, kin.joint_axes, kin.link_frames
    ground = b.fixed(pts[0])
    node, dof = b.joint(ground, axes[0])                      # shoulder yaw
    joint_dofs.append(dof)
    body_lump(node, "shoulder", frames[0])
    node, dof = b.joint(b.rigid(node, pts[1]), axes[1])       # shoulder pitch
    joint_dofs.append(dof)
    node, dof = b.joint(boom(node, "upper", frames[1]), axes[2])  # elbow pitch
    joint_dofs.append(dof)
    node, dof = b.joint(boom(node, "lower", frames[2]), axes[3])  # wrist pitch
    joint_dofs.append(dof)
    body_lump(node, "wrist_pitch_yaw", frames[3])
    node, dof = b.joint(b.rigid(node, pts[4]), axes[4])       # wrist yaw
    joint_dofs.append(dof)
    body_lump(node, "wrist_yaw_roll", frames[4])
    node, dof = b.joint(b.rigid(node, pts[5]), axes[5])       # wrist roll
    joint_dofs.append(dof)
    body_lump(node, "end_effector", frames[5])
    ee = b.rigid(node, kin.ee_point_m)
    if payload:
        pl, re = arm.payload, kin.ee_rotation
        inertia = re @ np.diag([pl.inertia_transverse_kgm2, pl.inertia_transverse_kgm2,
                                pl.inertia_axial_kgm2]) @ re.T
        lumps.append((b.rigid(node, kin.ee_point_m + re[:, 2] * pl.centre_offset_m),
                      pl.mass_kg, inertia))
    assert b.next_dof == b.n_dof

    n_all = 6 * len(b.points)
    k_beams, m_all = np.zeros((n_all, n_all)), np.zeros((n_all, n_all))
    for i, j, section, mu, vecxz in elements:
        ke, me = beam.element_matrices(b.points[i], b.points[j], vecxz, section, mu)
        idx = np.r_[6 * i:6 * i + 6, 6 * j:6 * j + 6]
        k_beams[np.ix_(idx, idx)] += ke
        m_all[np.ix_(idx, idx)] += me
    for node_i, mass, inertia in lumps:
        m_all[6 * node_i:6 * node_i + 6, 6 * node_i:6 * node_i + 6] += _inertia6(mass, inertia)

    t = np.vstack(b.rows)
    k = t.T @ k_beams @ t
    for joint, d in zip(arm.joints, joint_dofs):
        k[d, d] += joint.stiffness_Nm_per_rad
    m = t.T @ m_all @ t
    r6 = np.kron(np.eye(2), kin.ee_rotation.T)   # {O} -> {E} for translation and rotation
    return FEModel(
        K=0.5 * (k + k.T), M=0.5 * (m + m.T), T=t, node_points_m=np.array(b.points),
        K_beams=k_beams, M_all=m_all, elements=tuple((i, j) for i, j, *_ in elements),
        ee_node=ee, ee_transform=r6 @ t[6 * ee:6 * ee + 6], joint_dofs=tuple(joint_dofs),
        n_free_nodes=2 * n_el, kinematics=kin, payload=payload)


@dataclass(frozen=True)
class Modes:
    """Natural modes, lowest first.

    Attributes
    ----------
    frequencies_hz : ndarray, shape (n,)
    phi_full : ndarray, shape (n_dof, n)
        Mass-normalised mode shapes in q: phi_full.T @ M @ phi_full = I.
    phi_ee : ndarray, shape (6, n)
        End-effector rows: translations [m/sqrt(kg)], small rotations [rad/sqrt(kg)],
        in {E}. Sign: each mode's largest end-effector entry is positive.
    """

    frequencies_hz: np.ndarray
    phi_full: np.ndarray
    phi_ee: np.ndarray

    @property
    def omega_rad_s(self) -> np.ndarray:
        return 2.0 * np.pi * self.frequencies_hz


def solve_modes(model: FEModel, n_modes: int | None = None) -> Modes:
    """The lowest ``n_modes`` modes (all if None) of ``K phi = omega^2 M phi``.

    Raises
    ------
    ValueError
        A non-positive eigenvalue (a mechanism: a joint spring of zero stiffness).
    """
    n_dof = model.n_dof
    n = n_dof if n_modes is None else int(n_modes)
    if not 1 <= n <= n_dof:
        raise ValueError(f"n_modes must be in 1..{n_dof}, got {n}")
    # Solved as M v = (1/omega^2) K v for the largest 1/omega^2: LAPACK then factors K,
    # not M, whose tiny rotary terms of short elements would amplify round-off in the
    # lowest modes (1e-4 relative at 64 elements per boom with eigh(K, M); 1e-8 this way).
    try:
        _, v = scipy.linalg.eigh(model.M, model.K, subset_by_index=(n_dof - n, n_dof - 1))
    except np.linalg.LinAlgError:
        raise ValueError("K is not positive definite: the model is a mechanism "
                         "(a joint spring of zero stiffness?)") from None
    # Rayleigh-Ritz on that subspace: Phi^T M Phi = I and Phi^T K Phi = diag(omega^2) to
    # round-off of the small n x n problem (report eq (3.9)).
    w2, c = scipy.linalg.eigh(v.T @ model.K @ v, v.T @ model.M @ v)
    phi = v @ c
    # A mechanism's zero eigenvalue comes out as round-off of order eps |K| / |M|.
    if w2[0] <= 1e-12 * np.abs(model.K).max() / np.abs(model.M).max():
        raise ValueError(f"eigenvalue {w2[0]:.3g} (rad/s)^2 is zero to round-off: the model "
                         "is a mechanism (a joint spring of zero stiffness?)")
    ee = model.ee_transform @ phi
    sign = np.sign(ee[np.argmax(np.abs(ee), axis=0), np.arange(n)])
    sign[sign == 0] = 1.0
    return Modes(np.sqrt(w2) / (2.0 * np.pi), phi * sign, ee * sign)


def modes(arm: ArmParams, configuration, n_modes: int | None = None,
          elements_per_boom: int | None = None, payload: bool = False) -> Modes:
    """``solve_modes(build_model(...))`` in one call."""
    return solve_modes(build_model(arm, configuration, elements_per_boom, payload), n_modes)
