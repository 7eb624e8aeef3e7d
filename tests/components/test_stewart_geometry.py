"""Tests of components/stewart/geometry.py and the default geometry.toml.

References: the analytic joint coordinates and home leg length of DESIGN
section 8, the 120 deg symmetry of the design, report eq (2.7b) and C.13, and
malformed files written here.
"""

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from components import frames as fr
from components.stewart import kinematics as kin
from components.stewart.geometry import (
    DEFAULT_GEOMETRY_FILE,
    GeometryError,
    StewartGeometry,
    load_geometry,
)

GEOM = load_geometry()
DEG = math.pi / 180.0


def _polar(radius, angles_deg):
    a = np.radians(angles_deg)
    return np.column_stack([radius * np.cos(a), radius * np.sin(a), np.zeros(len(a))])


def test_default_file_is_package_file():
    assert DEFAULT_GEOMETRY_FILE == Path(kin.__file__).with_name("geometry.toml")
    assert GEOM.source == str(DEFAULT_GEOMETRY_FILE)
    assert isinstance(GEOM, StewartGeometry)


def test_joint_coordinates_and_leg_numbering():
    # DESIGN section 8; legs numbered in increasing base angle from -10 deg.
    base = _polar(1.0, [-10, 10, 110, 130, 230, 250])
    plat = _polar(0.6, [310, 50, 70, 170, 190, 290])
    np.testing.assert_allclose(GEOM.base_joints, base, rtol=0, atol=1e-15)
    np.testing.assert_allclose(GEOM.platform_joints, plat, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(GEOM.home_pose, [0, 0, 1.0, 0, 0, 0])


def test_home_legs_analytic_length():
    # Every leg spans 40 deg of azimuth between radii 1.0 and 0.6 and rises 1.0 m:
    # d^2 = 1 + 0.36 - 2*0.6*cos(40 deg), L = sqrt(d^2 + 1) = 1.200311 m.
    # Tolerance 1e-14: a few roundings of O(1) numbers.
    d2 = 1.0 + 0.36 - 2 * 0.6 * math.cos(40 * DEG)
    L = kin.inverse_kinematics(GEOM, GEOM.home_pose)
    np.testing.assert_allclose(L, math.sqrt(d2 + 1.0), rtol=0, atol=1e-14)
    assert L[0] == pytest.approx(1.2003, abs=5e-5)


def test_120_degree_symmetry():
    """Rotating the whole configuration 120 deg about z of {I} maps leg i to leg i+2.

    The joints satisfy Q B_i = B_{i+2} and Q P_i = P_{i+2} with Q = Rz(120 deg),
    so the rotated pose p' = Q p, R' = Q R Q^T has the leg lengths rolled by two
    (for R a pure yaw, R' = R: a yaw keeps L_i = L_{i+2}). Tolerance 1e-14
    (rounding only).
    """
    Q = fr.rotation_z(120 * DEG)
    np.testing.assert_allclose(GEOM.base_joints @ Q.T, np.roll(GEOM.base_joints, -2, axis=0), atol=1e-15)
    np.testing.assert_allclose(
        GEOM.platform_joints @ Q.T, np.roll(GEOM.platform_joints, -2, axis=0), atol=1e-15
    )
    rng = np.random.default_rng(0)
    for _ in range(100):
        x = GEOM.home_pose + rng.uniform(-1, 1, 6) * np.r_[[0.305] * 3, [30 * DEG] * 3]
        y = np.concatenate([Q @ x[:3], fr.angles_from_rotation(Q @ fr.rotation_xyz(x[3:]) @ Q.T)])
        np.testing.assert_allclose(
            kin.inverse_kinematics(GEOM, y), np.roll(kin.inverse_kinematics(GEOM, x), 2), atol=1e-14
        )
    for gamma in np.radians([-30.0, -7.0, 12.0, 30.0, 120.0]):
        x = GEOM.home_pose + np.array([0, 0, 0.1, 0, 0, gamma])
        L = kin.inverse_kinematics(GEOM, x)
        np.testing.assert_allclose(L, np.roll(L, 2), atol=1e-14)


def test_transducer_scale_and_offset():
    # report eq (2.7b): 363.6 counts/in; report C.13 LegScale = 0.0254 / 363.6 m/count.
    assert GEOM.counts_per_inch == 363.6
    assert GEOM.leg_scale_m == pytest.approx(0.0254 / 363.6, rel=1e-15)
    # LegOffset = leg_min: count 0 at full retraction.
    assert GEOM.leg_offset_m == GEOM.leg_min_m
    # The 14-bit counter (report 2.4) covers the whole stroke.
    assert GEOM.counter_max_counts == 16383
    assert (GEOM.leg_max_m - GEOM.leg_offset_m) / GEOM.leg_scale_m <= 16383


def test_limits_in_si_units():
    assert GEOM.workspace_translation_m == 0.305
    assert GEOM.workspace_rotation_rad == pytest.approx(30 * DEG, rel=1e-15)
    assert GEOM.leg_min_m < 1.2003 < GEOM.leg_max_m


def _single_axis_extremes():
    for ax in range(6):
        amp = GEOM.workspace_translation_m if ax < 3 else GEOM.workspace_rotation_rad
        for sign in (-1, 1):
            x = GEOM.home_pose.copy()
            x[ax] += sign * amp
            yield x


def _passes(x):
    L = kin.inverse_kinematics(GEOM, x)
    uj, sj = kin.joint_angles(GEOM, x)
    return {
        "legs": bool(L.min() >= GEOM.leg_min_m and L.max() <= GEOM.leg_max_m),
        "universal": bool(uj.max() <= GEOM.universal_joint_max_rad),
        "spherical": bool(sj.max() <= GEOM.spherical_joint_max_rad),
        "collide": bool(kin.adjacent_leg_distances(GEOM, x).min() >= GEOM.leg_diameter_m),
    }


def test_every_single_axis_extreme_passes_every_limit():
    for x in _single_axis_extremes():
        assert all(_passes(x).values()), x
    # DESIGN section 8 expects legs of about 0.96-1.47 m over these extremes.
    lengths = np.array([kin.inverse_kinematics(GEOM, x) for x in _single_axis_extremes()])
    assert 0.95 < lengths.min() < 0.97 and 1.46 < lengths.max() < 1.48


@pytest.mark.parametrize(
    "offset, check",
    [
        ((0, 0, -0.5, 0, 0, 0), "universal"),
        ((0, 0, 0.4, 0, 0, 0), "legs"),
        ((0.6, 0, 0, 0, 0, 0), "universal"),
        ((0, 0, 0, 40 * DEG, 0, 0), "spherical"),
        ((0, 0, 0, 0, 40 * DEG, 0), "spherical"),
        ((0, 0, 0, 0, 0, 60 * DEG), "universal"),
        ((0, 0, 0, 0, 0, 120 * DEG), "collide"),
    ],
)
def test_clearly_unreachable_poses_fail(offset, check):
    assert not _passes(GEOM.home_pose + np.asarray(offset, dtype=float))[check]


def test_arrays_are_read_only():
    with pytest.raises(ValueError):
        GEOM.base_joints[0, 0] = 5.0
    with pytest.raises(Exception):
        GEOM.leg_min_m = 0.0  # frozen dataclass


# ---------------------------------------------------------------- malformed files

DEFAULT_TEXT = DEFAULT_GEOMETRY_FILE.read_text()


def _write(tmp_path, text, name="geom.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _without_line(key):
    lines = [ln for ln in DEFAULT_TEXT.splitlines() if not re.match(rf"\s*{key}\s*=", ln)]
    assert len(lines) == len(DEFAULT_TEXT.splitlines()) - 1
    return "\n".join(lines) + "\n"


def _replace_value(key, value):
    out, n = re.subn(rf"(?m)^(\s*{key}\s*=\s*)[^#\n]*", rf"\g<1>{value} ", DEFAULT_TEXT)
    assert n == 1
    return out


def _refused(path, *fields):
    with pytest.raises(GeometryError) as info:
        load_geometry(path)
    msg = str(info.value)
    assert str(path) in msg
    for f in fields:
        assert f in msg, (f, msg)
    return msg


def test_default_text_round_trips(tmp_path):
    g = load_geometry(_write(tmp_path, DEFAULT_TEXT))
    np.testing.assert_array_equal(g.base_joints, GEOM.base_joints)
    assert g.leg_max_m == GEOM.leg_max_m


def test_missing_field_refused(tmp_path):
    _refused(_write(tmp_path, _without_line("leg_max_m")), "limits.leg_max_m", "missing")


def test_missing_design_field_refused(tmp_path):
    _refused(_write(tmp_path, _without_line("platform_radius_m")), "design.platform_radius_m")


def test_wrong_shape_refused(tmp_path):
    text = _replace_value("pair_centres_deg", "[0.0, 120.0]")
    _refused(_write(tmp_path, text), "design.pair_centres_deg", "3")
    rows = ", ".join(["[1.0, 0.0, 0.0]"] * 5)
    text = DEFAULT_TEXT + f"\n[explicit]\nbase_joints_m = [{rows}]\n"
    _refused(_write(tmp_path, text, "g2.toml"), "explicit.base_joints_m", "(6, 3)")


def test_min_above_max_refused(tmp_path):
    text = _replace_value("leg_min_m", "1.6")
    text = re.sub(r"(?m)^(leg_offset_m\s*=\s*)[^#\n]*", r"\g<1>1.6 ", text)
    _refused(_write(tmp_path, text), "limits.leg_min_m", "leg_max_m")


def test_non_numeric_and_non_positive_refused(tmp_path):
    _refused(_write(tmp_path, _replace_value("counts_per_inch", '"363.6"')), "transducer.counts_per_inch")
    _refused(_write(tmp_path, _replace_value("leg_diameter_m", "-0.1"), "g2.toml"), "limits.leg_diameter_m", "positive")
    _refused(_write(tmp_path, _replace_value("base_radius_m", "true"), "g3.toml"), "design.base_radius_m")
    _refused(_write(tmp_path, _replace_value("home_height_m", "nan"), "g4.toml"), "design.home_height_m")


def test_all_problems_reported_together(tmp_path):
    text = _without_line("leg_max_m")
    text = re.sub(r"(?m)^(base_radius_m\s*=\s*)[^#\n]*", r'\g<1>"one" ', text)
    msg = _refused(_write(tmp_path, text), "limits.leg_max_m", "design.base_radius_m")
    assert "2 problem" in msg


def test_unknown_field_refused(tmp_path):
    text = DEFAULT_TEXT.replace("leg_diameter_m =", "leg_diametre_m =")
    _refused(_write(tmp_path, text), "limits.leg_diametre_m", "unknown", "limits.leg_diameter_m")


def test_counter_overflow_refused(tmp_path):
    # 16383 counts * 0.0254/363.6 m = 1.1445 m of stroke at most.
    text = _replace_value("leg_max_m", "2.2")
    _refused(_write(tmp_path, text), "limits.leg_max_m", "16383")


def test_offset_above_min_refused(tmp_path):
    text = _replace_value("leg_offset_m", "1.0")
    _refused(_write(tmp_path, text), "limits.leg_offset_m")


def test_home_outside_limits_refused(tmp_path):
    text = _replace_value("home_height_m", "0.5")
    _refused(_write(tmp_path, text), "leg_min_m")


def test_invalid_toml_and_missing_file_refused(tmp_path):
    _refused(_write(tmp_path, DEFAULT_TEXT + "\n[limits\n"))
    missing = tmp_path / "nope.toml"
    _refused(missing)


def test_explicit_joints_override_design(tmp_path):
    # Explicit lists replace the design parameters; here the default joints
    # perturbed, written out in full with the [design] section removed.
    rng = np.random.default_rng(1)
    base = GEOM.base_joints + np.c_[rng.uniform(-0.01, 0.01, (6, 2)), np.zeros(6)]
    plat = GEOM.platform_joints + np.c_[rng.uniform(-0.01, 0.01, (6, 2)), np.zeros(6)]
    data = tomllib.loads(DEFAULT_TEXT)
    lines = []
    lines.append("[explicit]")
    lines.append("base_joints_m = " + repr(base.tolist()))
    lines.append("platform_joints_m = " + repr(plat.tolist()))
    lines.append("home_position_m = [0.0, 0.0, 1.0]")
    lines.append("home_angles_deg = [0.0, 0.0, 0.0]")
    for section in ("limits", "transducer"):
        lines.append(f"[{section}]")
        lines += [f"{k} = {v!r}" for k, v in data[section].items()]
    g = load_geometry(_write(tmp_path, "\n".join(lines) + "\n"))
    np.testing.assert_array_equal(g.base_joints, base)
    np.testing.assert_array_equal(g.platform_joints, plat)
    # Partial override: only the platform explicit, base from [design].
    text = DEFAULT_TEXT + "\n[explicit]\nplatform_joints_m = " + repr(plat.tolist()) + "\n"
    g2 = load_geometry(_write(tmp_path, text, "g2.toml"))
    np.testing.assert_array_equal(g2.platform_joints, plat)
    np.testing.assert_allclose(g2.base_joints, GEOM.base_joints, atol=0)
    # Overridden design fields are still validated.
    text = _replace_value("base_radius_m", '"one"') + (
        "\n[explicit]\nbase_joints_m = " + repr(base.tolist())
        + "\nplatform_joints_m = " + repr(plat.tolist()) + "\n"
    )
    _refused(_write(tmp_path, text, "g3.toml"), "design.base_radius_m")


def test_explicit_without_design_needs_home(tmp_path):
    data = tomllib.loads(DEFAULT_TEXT)
    lines = ["[explicit]", "base_joints_m = " + repr(GEOM.base_joints.tolist()),
             "platform_joints_m = " + repr(GEOM.platform_joints.tolist())]
    for section in ("limits", "transducer"):
        lines.append(f"[{section}]")
        lines += [f"{k} = {v!r}" for k, v in data[section].items()]
    _refused(_write(tmp_path, "\n".join(lines) + "\n"), "design.home_height_m")


def test_an_unreadable_file_is_refused_as_a_data_file_error(tmp_path):
    """The geometry file is read by the project's one data-file reader: a folder or bytes
    that are not UTF-8 give the same one-message error as any other data file."""
    from components.datafile import DataFileError
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe[limits]\n")
    for path, why in ((binary, "not UTF-8"), (tmp_path, "cannot read")):
        with pytest.raises(DataFileError) as info:
            load_geometry(path)
        assert isinstance(info.value, GeometryError) and info.value.path == str(path)
        assert why in str(info.value)
