"""The SRMS finite-element model (components/srms): elements, assembly, modes, data, checks.

Analytic references: Euler-Bernoulli cantilever frequencies, rigid-body motion of the
element stiffness, exact rigid-body mass properties of consistent mass, the joint-space
compliance J K^-1 J^T of an arm with rigid links, the modal expansion of the static
compliance. Published references ([SPAR], Smithsonian NASM.2014.0025 Table 4): the
tuned pair and the envelopes the untuned cases must fall in.
"""
import dataclasses
import math

import numpy as np
import pytest

from components.datafile import DataFileError
from components.srms import arm as arm_mod
from components.srms import beam, fe_model
from components.srms.arm import DEFAULT_ARM, INCH_M, load_arm

ARM_TEXT = arm_mod.ARM_FILE.read_text(encoding="utf-8")
CONFIGS = arm_mod.CONFIGURATIONS
UNTUNED = tuple(c for c in CONFIGS if c != DEFAULT_ARM.tuning["configuration"])


@pytest.fixture(scope="module")
def models():
    return {(c, p): fe_model.build_model(DEFAULT_ARM, c, payload=p)
            for c in CONFIGS for p in (False, True)}


@pytest.fixture(scope="module")
def first_modes(models):
    return {key: fe_model.solve_modes(m, 20) for key, m in models.items()}


# ---------------------------------------------------------------------------------------
# Beam element
# ---------------------------------------------------------------------------------------

def _rigid_modes(points):
    """Columns: 3 translations and 3 small rotations about the origin of all nodes."""
    r = np.zeros((6 * len(points), 6))
    for i, p in enumerate(points):
        r[6 * i:6 * i + 3, :3] = np.eye(3)
        r[6 * i:6 * i + 3, 3:] = -fe_model.skew(p)
        r[6 * i + 3:6 * i + 6, 3:] = np.eye(3)
    return r


def test_element_stiffness_has_exactly_the_six_rigid_body_modes():
    sec = DEFAULT_ARM.booms["upper"].section
    p1, p2 = np.array([1.0, -2.0, 0.5]), np.array([1.3, -1.4, 1.1])
    k, _ = beam.element_matrices(p1, p2, [0.0, 0.0, 1.0], sec, 9.0)
    r = _rigid_modes([p1, p2])
    assert np.abs(k @ r).max() < 1e-12 * np.abs(k).max()
    eig = np.linalg.eigvalsh(k)
    assert np.sum(np.abs(eig) < 1e-9 * eig.max()) == 6 and eig.min() > -1e-9 * eig.max()


def test_consistent_element_mass_has_exact_rigid_body_mass_properties():
    # a rigid motion is in the element's shape space, so its kinetic energy is exact
    mu, L, r2 = 7.5, 0.8, 0.036
    sec = beam.Section(1e-3, 1e-5, r2 * 1e-3, 7e10, 2.6e10)
    p1, p2 = np.zeros(3), np.array([L, 0.0, 0.0])
    _, m = beam.element_matrices(p1, p2, [0.0, 0.0, 1.0], sec, mu)
    rb = _rigid_modes([p1 - [L / 2, 0, 0], p2 - [L / 2, 0, 0]])   # about the centre
    m6 = rb.T @ m @ rb
    expected = np.diag([mu * L] * 3 + [mu * L * r2, mu * L ** 3 / 12, mu * L ** 3 / 12])
    np.testing.assert_allclose(m6, expected, atol=1e-12)


def _clamped_beam(n, length, section, mu):
    """Clamped-free straight beam along x: K, M of the free nodes' 6 DOF."""
    size = 6 * (n + 1)
    k, m = np.zeros((size, size)), np.zeros((size, size))
    for i in range(n):
        ke, me = beam.element_matrices([length * i / n, 0, 0], [length * (i + 1) / n, 0, 0],
                                       [0, 0, 1.0], section, mu)
        k[6 * i:6 * i + 12, 6 * i:6 * i + 12] += ke
        m[6 * i:6 * i + 12, 6 * i:6 * i + 12] += me
    return k[6:, 6:], m[6:, 6:]


def test_cantilever_boom_against_euler_bernoulli():
    import scipy.linalg
    bm = DEFAULT_ARM.booms["upper"]
    s, mu, L = bm.section, bm.mass_per_length_kg_m, bm.length_m
    k, m = _clamped_beam(16, L, s, mu)
    f = np.sqrt(scipy.linalg.eigh(k, m, eigvals_only=True)) / (2 * np.pi)
    ei = s.youngs_modulus_Pa * s.inertia_m4
    bending = [(bl ** 2) / (2 * np.pi * L ** 2) * math.sqrt(ei / mu)
               for bl in (1.8751040687, 4.6940911330, 7.8547574382)]
    # torsion of a clamped-free shaft: (2k - 1)/(4 L) sqrt(G J / (mu J/A))
    torsion = 1.0 / (4 * L) * math.sqrt(s.shear_modulus_Pa * s.torsion_m4
                                        / (mu * s.polar_gyration_m2))
    for fb in bending:   # each bending frequency twice (y and z); consistent mass: from above
        close = f[np.argsort(np.abs(f - fb))[:2]]
        assert np.all(close >= fb * (1 - 1e-12)) and np.all(close < fb * (1 + 1e-4)), (fb, close)
    assert np.min(np.abs(f / torsion - 1)) < 1e-3


# ---------------------------------------------------------------------------------------
# Assembly
# ---------------------------------------------------------------------------------------

def test_model_size_of_the_order_of_the_reports_132_dof(models):
    m = models[("capture", False)]
    n = DEFAULT_ARM.elements_per_boom
    assert m.n_dof == 12 * n + 6 == 138          # 22 free nodes x 6 + 6 joint rotations
    assert m.n_free_nodes == 22 and len(m.elements) == 2 * n
    assert m.K.shape == m.M.shape == (138, 138)


def test_assembled_beams_have_no_stiffness_in_rigid_motion(models):
    m = models[("deploy", True)]
    r = _rigid_modes(m.node_points_m)
    assert np.abs(m.K_beams @ r).max() < 1e-9 * np.abs(m.K_beams).max()


def _data_mass_properties(arm, model):
    """Mass, centre of mass and inertia about it [SI] summed from the arm data."""
    kin, items = model.kinematics, []   # (mass, position, inertia about own centre)
    for name, j in (("shoulder", 0), ("wrist_pitch_yaw", 3), ("wrist_yaw_roll", 4),
                    ("end_effector", 5)):
        lk, fr = arm.links[name], kin.link_frames[j]
        items.append((lk.mass_kg, kin.joint_points_m[j] + fr @ lk.com_m,
                      fr @ lk.inertia_kgm2 @ fr.T))
    for name, j in (("upper", 1), ("lower", 2)):
        bm, fr = arm.booms[name], kin.link_frames[j]
        a, ex = kin.joint_points_m[j], fr[:, 0]
        mt = bm.mass_per_length_kg_m * bm.length_m
        tube = fr @ np.diag([mt * bm.section.polar_gyration_m2, mt * bm.length_m ** 2 / 12,
                             mt * bm.length_m ** 2 / 12]) @ fr.T
        items += [(mt, a + ex * bm.length_m / 2, tube), (bm.end_mass_kg, a, np.zeros((3, 3))),
                  (bm.end_mass_kg, a + ex * bm.length_m, np.zeros((3, 3)))]
    if model.payload:
        pl, r = arm.payload, kin.ee_rotation
        items.append((pl.mass_kg, kin.ee_point_m + r[:, 2] * pl.centre_offset_m,
                      r @ np.diag([pl.inertia_transverse_kgm2] * 2 + [pl.inertia_axial_kgm2]) @ r.T))
    mass = sum(it[0] for it in items)
    com = sum(it[0] * it[1] for it in items) / mass
    inertia = sum(it[2] + it[0] * ((it[1] - com) @ (it[1] - com) * np.eye(3)
                                   - np.outer(it[1] - com, it[1] - com)) for it in items)
    return mass, com, inertia


@pytest.mark.parametrize("configuration", CONFIGS)
@pytest.mark.parametrize("payload", [False, True])
def test_total_mass_centre_of_mass_and_inertia_of_the_assembled_mass_matrix(models, configuration,
                                                                             payload):
    model = models[(configuration, payload)]
    mass, com, inertia = _data_mass_properties(DEFAULT_ARM, model)
    rb = _rigid_modes(model.node_points_m - com)   # rigid motions about the centre of mass
    m6 = rb.T @ model.M_all @ rb
    np.testing.assert_allclose(m6[:3, :3], mass * np.eye(3), rtol=1e-12, atol=1e-9)
    assert np.abs(m6[:3, 3:]).max() < 1e-9 * mass      # no first moment about the CoM
    np.testing.assert_allclose(m6[3:, 3:], inertia, rtol=1e-10, atol=1e-8)
    # the URDF's moving links: 421.76 kg less the 63.24 kg shoulder base on the orbiter
    urdf = 32.12 + 139.35 + 87.42 + 8.48 + 45.94 + 45.21
    assert mass == pytest.approx(urdf + (14500.0 if payload else 0.0), rel=1e-12)


def test_stowed_arm_reaches_the_published_end_effector_station():
    # [SSV]: end effector at Xo 1282.5 in with the arm stowed along +Xo (all angles 0)
    kin = fe_model.forward_kinematics(DEFAULT_ARM, np.zeros(6))
    np.testing.assert_allclose(kin.ee_point_m[0] / INCH_M, 1282.5, atol=1e-9)
    np.testing.assert_allclose(kin.ee_point_m[1:], DEFAULT_ARM.shoulder_pitch_orbiter_m[1:],
                               atol=1e-12)
    np.testing.assert_allclose(kin.ee_rotation[:, 2], [1.0, 0.0, 0.0], atol=1e-15)  # z_E aft
    np.testing.assert_allclose(kin.joint_points_m[2, 0] / INCH_M, 930.55, atol=1e-9)


@pytest.mark.parametrize("configuration", CONFIGS)
def test_end_effector_frame_is_a_rotation_with_z_along_the_roll_axis(configuration):
    kin = fe_model.forward_kinematics(DEFAULT_ARM, DEFAULT_ARM.joint_angles(configuration))
    r = kin.ee_rotation
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0)
    out = kin.ee_point_m - kin.joint_points_m[5]            # from the roll joint outward
    np.testing.assert_allclose(r[:, 2], out / np.linalg.norm(out), atol=1e-14)
    np.testing.assert_allclose(r[:, 2], kin.joint_axes[5], atol=1e-14)   # the roll axis


def _stiff_booms(arm, factor):
    booms = {n: dataclasses.replace(b, section=dataclasses.replace(
        b.section, youngs_modulus_Pa=b.section.youngs_modulus_Pa * factor,
        shear_modulus_Pa=b.section.shear_modulus_Pa * factor)) for n, b in arm.booms.items()}
    return dataclasses.replace(arm, booms=booms)


def _ee_compliance(arm, configuration):
    """Static compliance of the end-effector point in {O}, (6, 6) [m/N, rad/(N m)...]."""
    model = fe_model.build_model(arm, configuration)
    t6 = model.T[6 * model.ee_node:6 * model.ee_node + 6]
    return t6 @ np.linalg.solve(model.K, t6.T), model.kinematics


@pytest.mark.parametrize("configuration", ["deploy", "capture"])
def test_joints_are_springs_about_their_axes_and_rigid_otherwise(configuration):
    # With rigid booms the end-effector compliance is the joint-space one, J K^-1 J^T,
    # J_i = [e_i x (p_ee - p_i); e_i]: each joint only turns about its own axis. A serial
    # chain is statically determinate, so the booms' share is exactly proportional to
    # 1/E (E and G scaled together): extrapolating booms 10 and 100 times stiffer to
    # infinite stiffness removes it, without an ill-conditioned K (1e-8 round-off left).
    c10, kin = _ee_compliance(_stiff_booms(DEFAULT_ARM, 10.0), configuration)
    c100, _ = _ee_compliance(_stiff_booms(DEFAULT_ARM, 100.0), configuration)
    rigid = (10.0 * c100 - c10) / 9.0
    jac = np.vstack([np.concatenate([np.cross(e, kin.ee_point_m - p), e])
                     for p, e in zip(kin.joint_points_m, kin.joint_axes)]).T
    expected = jac @ np.diag([1 / j.stiffness_Nm_per_rad for j in DEFAULT_ARM.joints]) @ jac.T
    np.testing.assert_allclose(rigid, expected, rtol=0, atol=1e-7 * np.abs(expected).max())
    # and the real booms add a compliance of their own (20 % or so of the largest entry)
    c1, _ = _ee_compliance(DEFAULT_ARM, configuration)
    assert np.abs(c1 - expected).max() > 0.05 * np.abs(expected).max()


def test_modal_expansion_gives_the_static_end_effector_compliance(models):
    # sum_i phi_i phi_i^T / omega_i^2 over all modes = ee K^-1 ee^T (Phi, omega consistent)
    model = models[("low_hover", False)]
    modes = fe_model.solve_modes(model)
    modal = (modes.phi_ee / modes.omega_rad_s ** 2) @ modes.phi_ee.T
    static = model.ee_transform @ np.linalg.solve(model.K, model.ee_transform.T)
    np.testing.assert_allclose(modal, static, rtol=0, atol=1e-9 * np.abs(static).max())


# ---------------------------------------------------------------------------------------
# Modes
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("configuration", CONFIGS)
@pytest.mark.parametrize("payload", [False, True])
def test_modes_are_mass_normalised_and_stiffness_orthogonal(models, first_modes, configuration,
                                                            payload):
    model, modes = models[(configuration, payload)], first_modes[(configuration, payload)]
    phi, w2 = modes.phi_full, modes.omega_rad_s ** 2
    assert np.abs(phi.T @ model.M @ phi - np.eye(phi.shape[1])).max() < 1e-9
    assert np.abs(phi.T @ model.K @ phi - np.diag(w2)).max() < 1e-9 * w2.max()
    np.testing.assert_allclose(modes.phi_ee, model.ee_transform @ phi, rtol=0, atol=1e-15)
    assert np.all(np.diff(modes.frequencies_hz) >= 0) and modes.frequencies_hz[0] > 0


def test_frequencies_converge_as_the_mesh_is_refined():
    nested = (1, 2, 4, 8, 16, 32)
    f = np.array([fe_model.modes(DEFAULT_ARM, "capture", 10, n).frequencies_hz for n in nested])
    # consistent mass on nested meshes is Rayleigh-Ritz on growing spaces: never upward
    # (to round-off, 1e-8 relative at 32 elements per boom)
    assert np.all(np.diff(f, axis=0) <= 1e-8 * f[1:]), np.diff(f, axis=0)
    # the boom-bending modes do move with the mesh (so the check above can fail) ...
    assert f[0, 7] / f[-1, 7] - 1 > 0.05
    # ... and the model's own mesh (11 per boom) is converged to 1e-4 in all ten
    f11 = fe_model.modes(DEFAULT_ARM, "capture", 10).frequencies_hz
    np.testing.assert_allclose(f11, f[-1], rtol=1e-4)


def test_tuned_configuration_matches_the_published_pair(first_modes):
    # [SPAR] unloaded pair the springs were tuned to (arm.toml [tuning]), within 5 %;
    # the values written to arm.toml are rounded to 4 digits, so it is met to 0.1 %.
    t = DEFAULT_ARM.tuning
    f = first_modes[(t["configuration"], False)].frequencies_hz[:2]
    np.testing.assert_allclose(f, t["target_hz"], rtol=0.05)
    np.testing.assert_allclose(f, t["target_hz"], rtol=1e-3)


def test_arm_file_springs_are_the_result_of_the_cited_tuning():
    # arm.toml cites `python analysis/srms_fe.py --tune`; its values are that result
    # rounded to 4 digits (so the re-run starts at the solution and takes a few steps)
    from conftest import load_analysis
    result = load_analysis("srms_fe").tune(DEFAULT_ARM)
    in_file = [j.stiffness_Nm_per_rad for j in DEFAULT_ARM.joints]
    np.testing.assert_allclose(in_file, result.stiffness_Nm_per_rad, rtol=5e-4)
    np.testing.assert_allclose(result.frequencies_hz, DEFAULT_ARM.tuning["target_hz"], rtol=1e-9)
    assert result.c_pitch / result.c_other == pytest.approx(1.107, abs=1e-3)


@pytest.mark.parametrize("configuration", UNTUNED)
def test_untuned_configurations_fall_in_the_published_envelope(first_modes, configuration):
    # [SPAR] unloaded sets: first modes 0.346-0.709 Hz, second 0.461-0.881 Hz
    f = first_modes[(configuration, False)].frequencies_hz
    assert 0.33 <= f[0] <= 0.75 and 0.44 <= f[1] <= 0.93, f[:2]


@pytest.mark.parametrize("configuration", CONFIGS)
def test_heavy_payload_first_mode(first_modes, configuration):
    # 14 500 kg cylinder 4.3 m x 9 m, centre 5 m out on the roll axis; [SPAR] heavy-payload
    # first modes 0.027-0.047 Hz, check range 0.02-0.06 Hz
    f = first_modes[(configuration, True)].frequencies_hz
    assert 0.02 <= f[0] <= 0.06, f[:3]


def test_payload_lowers_every_configurations_first_mode_by_an_order_of_magnitude(first_modes):
    for c in CONFIGS:
        assert first_modes[(c, True)].frequencies_hz[0] < 0.1 * first_modes[(c, False)].frequencies_hz[0]


def test_a_zero_stiffness_joint_is_refused_as_a_mechanism():
    k = [j.stiffness_Nm_per_rad for j in DEFAULT_ARM.joints]
    k[0] = 0.0
    with pytest.raises(ValueError, match="mechanism"):
        fe_model.modes(DEFAULT_ARM.with_stiffness(k), "capture", 3)


# ---------------------------------------------------------------------------------------
# Arm data file
# ---------------------------------------------------------------------------------------

def test_arm_file_numbers_and_derived_boom_split():
    a = DEFAULT_ARM
    up, lo = a.booms["upper"], a.booms["lower"]
    assert up.length_m == pytest.approx((930.55 - 679.5) * INCH_M)      # [SSV]
    assert lo.length_m == pytest.approx((1208.5 - 930.55) * INCH_M)
    assert a.links["end_effector"].length_m == pytest.approx(0.6604)    # [URDF]
    for bm in (up, lo):   # the split reproduces the URDF mass and Iyy about the centre
        L = bm.length_m
        assert bm.mass_per_length_kg_m * L + 2 * bm.end_mass_kg == pytest.approx(bm.mass_kg)
        assert bm.mass_per_length_kg_m * L ** 3 / 12 + 2 * bm.end_mass_kg * L ** 2 / 4 == \
            pytest.approx(bm.inertia_transverse_kgm2)
    assert up.section.area_m2 == pytest.approx(math.pi * (0.381 * 0.0025 - 0.0025 ** 2))
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.damping_ratio = 0.1
    assert a.damping_ratio == 0.02                                        # report 4.3
    assert load_arm(arm_mod.ARM_FILE) is DEFAULT_ARM


def test_configurations_lie_within_the_joint_ranges():
    for name in CONFIGS:
        q = DEFAULT_ARM.joint_angles(name)
        for j, qi in zip(DEFAULT_ARM.joints, q):
            assert j.lower_rad <= qi <= j.upper_rad, (name, j.name)


def test_a_user_arm_file_overrides_numbers_and_bad_fields_are_all_named(tmp_path):
    good = tmp_path / "arm.toml"
    good.write_text(ARM_TEXT.replace("mass_scale = 1.0", "mass_scale = 0.97212"), "utf-8")
    light = load_arm(good)
    assert light.links["end_effector"].mass_kg == pytest.approx(45.21 * 0.97212)
    assert light.sha256 != DEFAULT_ARM.sha256
    bad = tmp_path / "bad.toml"
    text = ARM_TEXT.replace("joint_angles_deg = [-14.0, 64.0", "joint_angles_deg = [-14.0, 164.0")
    text = text.replace("inertia_transverse_kgm2 = 632.9", "inertia_transverse_kgm2 = 100.0")
    text = text.replace('axis = "x"', 'axis = "w"')
    bad.write_text(text, "utf-8")
    with pytest.raises(DataFileError) as exc:
        load_arm(bad)
    msg = str(exc.value)
    assert str(bad) in msg and len(exc.value.problems) == 3
    for field in ("configurations.capture.joint_angles_deg[2]", "booms.lower.inertia_transverse_kgm2",
                  "joints.wrist_roll.axis"):
        assert field in msg
