"""Workspace study of the Stewart geometry: derives the limits in geometry.toml.

Prints, for the geometry file (default ``components/stewart/geometry.toml``):

1. home leg lengths, joint angles and adjacent-leg distances;
2. the same at the 12 single-axis workspace extremes (+-0.305 m, +-30 deg about
   home; report C, Motion Limits);
3. their distribution over a dense uniform random sample of the full workspace
   box (all six axes at once);
4. the limits the numbers suggest (leg end stops with a margin, LegOffset =
   leg_min, joint limits and leg diameter with margins) and the transducer
   counter check (report eq (2.7b), report C.13, 14-bit counter of report 2.4);
5. a check of the limits actually in the file: every single-axis extreme must
   pass, clearly unreachable poses must fail, and the pass rate of the random
   sample per check.

Usage::

    python analysis/stewart_workspace.py [--geometry FILE] [--samples N] [--seed S]

Exit status 1 if the file's limits fail the checks of item 5.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from components.stewart import kinematics as kin
from components.stewart.geometry import load_geometry
from components.units import INCH_M

AXES = ("x", "y", "z", "alpha", "beta", "gamma")

# Margins used for the suggested limits (the file records the chosen values).
LEG_MARGIN_M = 0.02
JOINT_MARGIN_DEG = 5.0

# Poses no real 6-6 platform of this size reaches: (label, offset from home,
# the check expected to refuse it).
UNREACHABLE = (
    ("z -0.5 m", (0, 0, -0.5, 0, 0, 0), "universal"),
    ("z +0.4 m", (0, 0, 0.4, 0, 0, 0), "legs"),
    ("x +0.6 m", (0.6, 0, 0, 0, 0, 0), "universal"),
    ("roll 40 deg", (0, 0, 0, math.radians(40), 0, 0), "spherical"),
    ("pitch 40 deg", (0, 0, 0, 0, math.radians(40), 0), "spherical"),
    ("yaw 60 deg", (0, 0, 0, 0, 0, math.radians(60)), "universal"),
    ("yaw 120 deg", (0, 0, 0, 0, 0, math.radians(120)), "collide"),
)


def measures(geom, pose):
    """Leg lengths (6,), universal and spherical angles in deg (6,), distances (6,)."""
    L = kin.inverse_kinematics(geom, pose)
    u, s = kin.joint_angles(geom, pose)
    d = kin.adjacent_leg_distances(geom, pose)
    return L, np.degrees(u), np.degrees(s), d


def checks(geom, pose):
    """Which geometric safety checks a pose fails (dict name -> bool passed)."""
    L, u, s, d = measures(geom, pose)
    return {
        "legs": bool(np.all((L >= geom.leg_min_m) & (L <= geom.leg_max_m))),
        "universal": bool(np.max(u) <= math.degrees(geom.universal_joint_max_rad)),
        "spherical": bool(np.max(s) <= math.degrees(geom.spherical_joint_max_rad)),
        "collide": bool(np.min(d) >= geom.leg_diameter_m),
    }


def single_axis_poses(geom):
    home = geom.home_pose
    out = []
    for ax in range(6):
        amp = geom.workspace_translation_m if ax < 3 else geom.workspace_rotation_rad
        for sign in (-1.0, 1.0):
            pose = home.copy()
            pose[ax] += sign * amp
            out.append((f"{AXES[ax]} {'+' if sign > 0 else '-'}", pose))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--geometry", default=None, help="geometry TOML (default: package file)")
    ap.add_argument("--samples", type=int, default=50000, help="random workspace poses")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    geom = load_geometry(args.geometry)
    print(f"geometry: {geom.source}")
    home = geom.home_pose
    L, u, s, d = measures(geom, home)
    print(f"home pose {home.tolist()}")
    print(f"  leg lengths      {np.round(L, 6).tolist()} m")
    print(f"  universal angles {np.round(u, 3).tolist()} deg")
    print(f"  spherical angles {np.round(s, 3).tolist()} deg")
    print(f"  adjacent dist.   {np.round(d, 4).tolist()} m (legs 1-2, 2-3, ..., 6-1)")

    print("\nsingle-axis workspace extremes (about home):")
    print(f"  {'pose':10s} {'L min':>8s} {'L max':>8s} {'univ max':>9s} {'sph max':>8s} {'dist min':>9s}")
    sa = []
    for label, pose in single_axis_poses(geom):
        L, u, s, d = measures(geom, pose)
        sa.append((L.min(), L.max(), u.max(), s.max(), d.min()))
        print(
            f"  {label:10s} {L.min():8.4f} {L.max():8.4f} {u.max():9.2f} {s.max():8.2f} {d.min():9.4f}"
        )
    sa = np.array(sa)
    sa_lmin, sa_lmax = sa[:, 0].min(), sa[:, 1].max()
    sa_u, sa_s, sa_d = sa[:, 2].max(), sa[:, 3].max(), sa[:, 4].min()
    print(
        f"  envelope: L {sa_lmin:.4f} .. {sa_lmax:.4f} m, universal <= {sa_u:.2f} deg, "
        f"spherical <= {sa_s:.2f} deg, distance >= {sa_d:.4f} m"
    )

    rng = np.random.default_rng(args.seed)
    span = np.array([geom.workspace_translation_m] * 3 + [geom.workspace_rotation_rad] * 3)
    n = args.samples
    Lmin = np.empty(n)
    Lmax = np.empty(n)
    umax = np.empty(n)
    smax = np.empty(n)
    dmin = np.empty(n)
    for k in range(n):
        pose = home + rng.uniform(-1.0, 1.0, 6) * span
        L, u, s, d = measures(geom, pose)
        Lmin[k], Lmax[k], umax[k], smax[k], dmin[k] = L.min(), L.max(), u.max(), s.max(), d.min()
    print(f"\nrandom sample of the full workspace box: {n} poses, seed {args.seed}")
    print(f"  {'quantity':22s} {'min':>8s} {'1%':>8s} {'50%':>8s} {'99%':>8s} {'max':>8s}")
    for name, arr in (
        ("shortest leg [m]", Lmin),
        ("longest leg [m]", Lmax),
        ("max universal [deg]", umax),
        ("max spherical [deg]", smax),
        ("min distance [m]", dmin),
    ):
        q = np.quantile(arr, [0.0, 0.01, 0.5, 0.99, 1.0])
        print(f"  {name:22s} " + " ".join(f"{v:8.4g}" for v in q))
    print(
        "  (the box corners combine all six extremes; many are outside any leg limits"
        " that contain the single-axis extremes)"
    )

    scale = INCH_M / geom.counts_per_inch
    top = geom.counter_max_counts
    sug_min = math.floor((sa_lmin - LEG_MARGIN_M) * 100) / 100
    sug_max = math.ceil((sa_lmax + LEG_MARGIN_M) * 100) / 100
    print("\nsuggested limits:")
    print(
        f"  legs {sug_min:.2f} .. {sug_max:.2f} m (single-axis envelope with >= {LEG_MARGIN_M*1000:.0f} mm),"
        f" LegOffset = {sug_min:.2f} m"
    )
    print(
        f"  universal <= {math.ceil(sa_u + JOINT_MARGIN_DEG):.0f} deg,"
        f" spherical <= {math.ceil(sa_s + JOINT_MARGIN_DEG):.0f} deg,"
        f" leg diameter < {sa_d:.4f} m"
    )
    print(
        f"  LegScale = 0.0254 / {geom.counts_per_inch} = {scale:.6e} m/count;"
        f" {geom.counter_bits}-bit counter: {top} counts = {top*scale:.4f} m"
    )

    print("\nlimits in the file:")
    print(
        f"  legs {geom.leg_min_m} .. {geom.leg_max_m} m, LegOffset {geom.leg_offset_m} m,"
        f" universal {math.degrees(geom.universal_joint_max_rad):.2f} deg,"
        f" spherical {math.degrees(geom.spherical_joint_max_rad):.2f} deg,"
        f" leg diameter {geom.leg_diameter_m} m"
    )
    ok = True
    c_lo = (geom.leg_min_m - geom.leg_offset_m) / scale
    c_hi = (geom.leg_max_m - geom.leg_offset_m) / scale
    c_home = (kin.inverse_kinematics(geom, home) - geom.leg_offset_m) / scale
    stroke = geom.leg_max_m - geom.leg_min_m
    print(
        f"  stroke {stroke:.4f} m = {stroke/INCH_M:.2f} in = {c_hi - c_lo:.1f} counts;"
        f" counts {c_lo:.1f} .. {c_hi:.1f} (counter 0 .. {top}); home {c_home.min():.1f} counts"
    )
    if c_lo < 0 or c_hi > top:
        print("  FAIL: the counter does not cover the stroke")
        ok = False
    margins = (
        ("leg_min margin [m]", sa_lmin - geom.leg_min_m),
        ("leg_max margin [m]", geom.leg_max_m - sa_lmax),
        ("universal margin [deg]", math.degrees(geom.universal_joint_max_rad) - sa_u),
        ("spherical margin [deg]", math.degrees(geom.spherical_joint_max_rad) - sa_s),
        ("distance margin [m]", sa_d - geom.leg_diameter_m),
    )
    for name, m in margins:
        print(f"  {name:24s} {m:8.4f}")
        if m <= 0:
            print("  FAIL: a single-axis extreme violates this limit")
            ok = False
    for label, pose in single_axis_poses(geom):
        res = checks(geom, pose)
        if not all(res.values()):
            print(f"  FAIL: single-axis extreme {label} fails {res}")
            ok = False
    print("  clearly unreachable poses:")
    for label, offset, expected in UNREACHABLE:
        res = checks(geom, home + np.asarray(offset, dtype=float))
        failed = [k for k, v in res.items() if not v]
        flag = "ok" if expected in failed else "FAIL"
        print(f"    {label:14s} fails {failed} (expected {expected}) {flag}")
        ok &= expected in failed
    passes = {
        "legs": (Lmin >= geom.leg_min_m) & (Lmax <= geom.leg_max_m),
        "universal": umax <= math.degrees(geom.universal_joint_max_rad),
        "spherical": smax <= math.degrees(geom.spherical_joint_max_rad),
        "collide": dmin >= geom.leg_diameter_m,
    }
    allp = np.logical_and.reduce(list(passes.values()))
    print("  random box sample pass rate: " + ", ".join(
        f"{k} {100*v.mean():.1f}%" for k, v in passes.items()) + f", all {100*allp.mean():.1f}%")
    legs_ok = passes["legs"]
    if legs_ok.any():
        print(
            "  of the poses within the leg limits: "
            + ", ".join(
                f"{k} refuses {100*(~passes[k][legs_ok]).mean():.1f}%"
                for k in ("universal", "spherical", "collide")
            )
        )
    print("\nresult:", "limits consistent" if ok else "LIMITS INCONSISTENT")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
