"""The SRMS FE model against OpenSees (openseespy), an established beam FE package.

Same mesh and the same physics in both: elasticBeamColumn 3-D elements with the booms'
section and consistent mass (``-cMass``, the same matrix as components/srms/beam.py,
twist inertia rho J/A included), node masses, rigid links (``rigidLink beam``) for the
shoulder and wrist bodies. What differs is how the joints are made, so this checks our
master-slave elimination: in OpenSees a joint is a zeroLength element oriented on the
joint axis with the joint spring about it and penalty springs in the five other
directions (1e13 N/m, 1e12 N m/rad: their compliance changes the frequencies by about
1e-6; stiffer penalties lose more to round-off in OpenSees' solver than they gain).

OpenSees node masses are diagonal in global axes, so a lumped inertia tensor I = sum
I_k e_k e_k^T is added as one "inertia element" per principal axis e_k: an
elasticBeamColumn of length 1 m along e_k to a fixed node, with no stiffness (E = G =
1e-20), a negligible mass per length (1e-10 kg/m) and J/A chosen so that its consistent
twist inertia at the free node, rho L J/(3 A), is I_k.

Tolerances (from the issue): first ten frequencies within 0.1 %, end-effector mode
shapes with MAC >= 0.99. The agreement found is about 1e-6 and 1 - 1e-11.
"""
import ctypes
import importlib.util
import os

import numpy as np
import pytest

from components.srms import fe_model
from components.srms.arm import DEFAULT_ARM


def _import_openseespy():
    # openseespylinux 3.7 bundles libblas.so.3 beside its liblapack.so.3 but does not
    # put it on the loader's path; preloading it is enough (a packaging slip, not ours).
    spec = importlib.util.find_spec("openseespylinux")
    if spec is not None and spec.origin:
        blas = os.path.join(os.path.dirname(spec.origin), "lib", "libblas.so.3")
        if os.path.exists(blas):
            ctypes.CDLL(blas, mode=ctypes.RTLD_GLOBAL)
    import openseespy.opensees as ops
    return ops


try:
    ops = _import_openseespy()
except Exception as exc:  # ImportError, or openseespy's RuntimeError on a broken install
    pytest.skip(f"openseespy is not importable ({exc}); pip install openseespy to run "
                "the OpenSees cross-check", allow_module_level=True)

PENALTY_TRANSLATION, PENALTY_ROTATION = 1e13, 1e12
N_MODES = 10


def _perpendicular(e):
    t = np.array([1.0, 0.0, 0.0]) if abs(e[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    v = np.cross(e, t)
    return v / np.linalg.norm(v)


class _OpenSeesArm:
    """The arm built in OpenSees from the arm data and the kinematics."""

    def __init__(self, arm, configuration, elements_per_boom, payload):
        ops.wipe()
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        self.arm, self.tags = arm, {"node": 0, "ele": 0, "mat": 0, "transf": 0}
        self.kin = kin = fe_model.forward_kinematics(arm, arm.joint_angles(configuration))
        self.n_el = elements_per_boom
        p, e, f = kin.joint_points_m, kin.joint_axes, kin.link_frames
        self.mat_t, self.mat_r = self.material(PENALTY_TRANSLATION), self.material(PENALTY_ROTATION)
        k = [j.stiffness_Nm_per_rad for j in arm.joints]
        ground = self.node(p[0])
        ops.fix(ground, 1, 1, 1, 1, 1, 1)
        node = self.joint(ground, p[0], e[0], k[0])
        self.body(node, p[0], "shoulder", f[0])
        node = self.joint(self.rigid(node, p[1]), p[1], e[1], k[1])
        node = self.joint(self.boom(node, p[1], "upper", f[1]), p[2], e[2], k[2])
        node = self.joint(self.boom(node, p[2], "lower", f[2]), p[3], e[3], k[3])
        self.body(node, p[3], "wrist_pitch_yaw", f[3])
        node = self.joint(self.rigid(node, p[4]), p[4], e[4], k[4])
        self.body(node, p[4], "wrist_yaw_roll", f[4])
        node = self.joint(self.rigid(node, p[5]), p[5], e[5], k[5])
        self.body(node, p[5], "end_effector", f[5])
        self.ee = self.rigid(node, kin.ee_point_m)
        if payload:
            pl, r = arm.payload, kin.ee_rotation
            centre = kin.ee_point_m + r[:, 2] * pl.centre_offset_m
            inertia = r @ np.diag([pl.inertia_transverse_kgm2] * 2 + [pl.inertia_axial_kgm2]) @ r.T
            self.lump(self.rigid(node, centre), centre, pl.mass_kg, inertia)

    def new(self, kind):
        self.tags[kind] += 1
        return self.tags[kind]

    def node(self, p):
        tag = self.new("node")
        ops.node(tag, *map(float, p))
        return tag

    def material(self, k):
        tag = self.new("mat")
        ops.uniaxialMaterial("Elastic", tag, float(k))
        return tag

    def joint(self, a, p, axis, k):
        b, mat = self.node(p), self.material(k)
        ops.element("zeroLength", self.new("ele"), a, b,
                    "-mat", self.mat_t, self.mat_t, self.mat_t, mat, self.mat_r, self.mat_r,
                    "-dir", 1, 2, 3, 4, 5, 6, "-orient", *axis, *_perpendicular(axis))
        return b

    def rigid(self, master, p):
        slave = self.node(p)
        ops.rigidLink("beam", master, slave)
        return slave

    def lump(self, node, p, mass, inertia):
        ops.mass(node, mass, mass, mass, 0.0, 0.0, 0.0)
        rho, length = 1e-10, 1.0
        moments, axes = np.linalg.eigh(inertia)
        for moment, axis in zip(moments, axes.T):
            if moment <= 0.0:
                continue
            aux = self.node(p + axis * length)
            ops.fix(aux, 1, 1, 1, 1, 1, 1)
            transf = self.new("transf")
            ops.geomTransf("Linear", transf, *_perpendicular(axis))
            ops.element("elasticBeamColumn", self.new("ele"), node, aux, 1.0, 1e-20, 1e-20,
                        3.0 * moment / (rho * length), 1e-20, 1e-20, transf,
                        "-mass", rho, "-cMass")

    def body(self, ref, p_ref, name, frame):
        link = self.arm.links[name]
        p = p_ref + frame @ link.com_m
        self.lump(self.rigid(ref, p), p, link.mass_kg, frame @ link.inertia_kgm2 @ frame.T)

    def boom(self, start, p0, name, frame):
        bm, transf = self.arm.booms[name], self.new("transf")
        s = bm.section
        ops.geomTransf("Linear", transf, *frame[:, 2])
        prev = start
        for i in range(self.n_el):
            nxt = self.node(p0 + frame[:, 0] * bm.length_m * (i + 1) / self.n_el)
            ops.element("elasticBeamColumn", self.new("ele"), prev, nxt, s.area_m2,
                        s.youngs_modulus_Pa, s.shear_modulus_Pa, s.torsion_m4, s.inertia_m4,
                        s.inertia_m4, transf, "-mass", bm.mass_per_length_kg_m, "-cMass")
            prev = nxt
        for n in (start, prev):
            ops.mass(n, bm.end_mass_kg, bm.end_mass_kg, bm.end_mass_kg, 0.0, 0.0, 0.0)
        return prev

    def modes(self, n):
        """Frequencies [Hz], shape (n,), and end-effector shapes in {E}, shape (6, n)."""
        ops.constraints("Transformation")
        ops.numberer("RCM")
        ops.system("BandGeneral")
        ops.algorithm("Linear")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.analysis("Transient")
        freq = np.sqrt(np.array(ops.eigen(n))) / (2.0 * np.pi)
        r6 = np.kron(np.eye(2), self.kin.ee_rotation.T)
        shapes = np.column_stack([r6 @ np.array(ops.nodeEigenvector(self.ee, i + 1))
                                  for i in range(n)])
        return freq, shapes


def _mac(a, b):
    return (a @ b) ** 2 / ((a @ a) * (b @ b))


@pytest.mark.parametrize("payload", [False, True])
@pytest.mark.parametrize("configuration", ["unberth", "low_hover", "deploy", "capture"])
def test_frequencies_and_end_effector_shapes_agree_with_opensees(configuration, payload):
    # every configuration, unloaded and with the payload cylinder (a 14.5 t rigid body
    # on a rigid link); about 0.1 s each
    model = _OpenSeesArm(DEFAULT_ARM, configuration, DEFAULT_ARM.elements_per_boom, payload)
    f_ops, phi_ops = model.modes(N_MODES)
    ours = fe_model.modes(DEFAULT_ARM, configuration, N_MODES, payload=payload)
    rel = np.abs(f_ops / ours.frequencies_hz - 1.0)
    mac = [_mac(phi_ops[:, i], ours.phi_ee[:, i]) for i in range(N_MODES)]
    assert rel.max() < 1e-3, (f_ops, ours.frequencies_hz)
    assert min(mac) >= 0.99, mac
    # what was found when this was written (docs/srms_model.md quotes it)
    assert rel.max() < 1e-5 and min(mac) > 1.0 - 1e-9
