"""The native actuators FMU against the Python one over a demanding run (native_support.SCHEDULE:
steps on every leg in both directions, D/A saturation, both end stops, 5600 ticks), for the
default filter placement (all three locations used) and a placement with cascades and Kd.

Metric: |a - b| <= tol * max(|b|, S_y), S_y the full scale of the quantity (see
native_support.full_scales).

- Quantization off: tol = 1e-12. Both implementations compute the same IEEE double
  operations in the same order except in three places: the matrix exponentials of the ZOH
  discretizations (scipy's Pade algorithm in double against ours in extended precision), the
  6x6 solves (LAPACK against our LU) and numpy's BLAS products in forward kinematics. Each
  differs by a few ulps per evaluation; the stable loop does not amplify them, and measured
  deviations stay below 5e-13 (the largest of them, in the cascade configuration, is scipy's
  own discretization error of the third-order reference filter, which our exponential does
  not share: see fmus/actuators_c/README.md). 1e-12 is the brief's bound; a physical change of
  one part in 1e10 of a gain exceeds it (test_the_metric_detects_a_1e_10_change_of_kp).
- Quantization on: integer counts and D/A words can only differ where a reading falls within
  round-off of a rounding threshold. The discrete outputs must agree within one count and one
  D/A digit; while they agree exactly, both runs feed the same words to the same linear
  dynamics, so the continuous outputs obey the 1e-12 bound above; after a first difference
  (none occurs in these runs) they obey the bounds derived in ``_loose_bounds``.
"""
from __future__ import annotations

import numpy as np
import pytest

from components import filters as flt
from components.units import INCH_M
from components.stewart.kinematics import inverse_jacobian, newton_raphson_jacobian
from ves_cosim import builders as build
from ves_cosim.builders import native

from native_support import (CONFIGS, DISCRETE, GEOM, NO_QUANTIZATION, SCHEDULE, drive, full_scales,
                            group_max, loop_constants, scaled_deviation, start_value, worst)

TOL = 1e-12
_cache: dict = {}


@pytest.fixture(scope="module")
def paths():
    return native.build_native_actuators(), build.ensure_built("actuators")


def run(paths, config: str, quantized: bool, which: str, **kw):
    key = (config, quantized, which, tuple(sorted(kw.items())))
    if key not in _cache:
        params = {**({} if quantized else NO_QUANTIZATION), **CONFIGS[config]}
        _cache[key] = drive(paths[0] if which == "c" else paths[1], params, **kw)
    return _cache[key]


def params_of(config: str, quantized: bool) -> dict:
    return {**({} if quantized else NO_QUANTIZATION), **CONFIGS[config]}


def _assert_demanding(b: dict) -> None:
    """The reference run really saturates the D/A, hits both end stops and moves every leg
    both ways (otherwise the agreement would prove less)."""
    for i in range(1, 7):
        w = b[f"leg.da_word[{i}]"]
        assert w.max() == 32767 and w.min() == -32767
        assert b[f"leg.length[{i}]"].max() == GEOM.leg_max_m and b[f"leg.length[{i}]"].min() == GEOM.leg_min_m
        v = b[f"leg.velocity[{i}]"]
        assert v.max() > 1.0 and v.min() < -0.7    # near the saturated 1.20 / 0.78 m/s


@pytest.mark.slow
@pytest.mark.parametrize("config", CONFIGS)
def test_unquantized_agrees_with_the_python_fmu_to_1e_12(paths, config):
    a, b = run(paths, config, False, "c"), run(paths, config, False, "py")
    _assert_demanding(b)
    dev = scaled_deviation(a, b, full_scales(params_of(config, False)))
    name, value = worst(dev)
    print(f"\n[{config}] worst scaled deviation {value:.2e} ({name}); per group "
          + ", ".join(f"{g} {v:.1e}" for g, v in group_max(dev).items()))
    assert value <= TOL, f"{name}: {value:.3e}"


def test_the_metric_detects_a_1e_10_change_of_kp(paths):
    """The comparison can fail: Kp changed by one part in 1e10 moves the outputs by more."""
    params = {**NO_QUANTIZATION, "kp": start_value("kp") * (1 + 1e-10)}
    a = drive(paths[0], params)
    b = run(paths, "default", False, "py")
    assert worst(scaled_deviation(a, b, full_scales(params)))[1] > 10 * TOL


def _l1_gain(config: str, location: str) -> float:
    """sum_k |h_k| of the ZOH filter cascade at ``location`` (1 without a filter): the bound
    of its output change for a bounded input change."""
    designs = [flt.FilterDesign(int(CONFIGS[config].get(f"filter{n}.order", start_value(f"filter{n}.order"))),
                                float(CONFIGS[config].get(f"filter{n}.cutoff", start_value(f"filter{n}.cutoff"))))
               for n in (1, 2, 3)
               if CONFIGS[config].get(f"filter{n}.location", start_value(f"filter{n}.location")) == location]
    if not designs:
        return 1.0
    f = flt.discretize_cascade(designs, 1 / 2900)
    x, total = f.B[:, 0].copy(), 0.0
    for _ in range(20000):   # 7 s at 2900 Hz: the 30 rad/s filters have long decayed
        total += abs(float(f.C[0] @ x))
        x = f.A @ x
    return total


def _loose_bounds(config: str, b: dict) -> dict[str, float]:
    """Bounds on |a - b| per output group once the discrete outputs differ (by at most one
    count and one D/A digit).

    - length: both readings round the true length half up, |(L - L0) c - s| <= 1/2, so
      |dL| c <= |ds| + 1 <= 2 (c = counts per metre);
    - velocity: per tick v' = e v + (1 - e) K i (e = exp(-h/tau)) is a convex combination, so
      |dv| <= max |d(K i)| <= K_max * (one digit in mA);
    - acceleration (K i - v)/tau: twice that over tau;
    - pose, first order through forward kinematics, dX = J_NR^-1 2 L dL, doubled for the
      second-order terms; platform velocity and acceleration: the filtered leg bounds (times
      the L1 gain of the filter at that location) through the forward velocity map J^-1,
      plus the change of that map with the pose (relative dL / L_min of the peak), doubled.
    """
    c = loop_constants(params_of(config, True))
    cpm = GEOM.counts_per_inch / INCH_M
    dL = 2.0 / cpm
    dv = c["k_max"] * c["digit_mA"]
    da = 2.0 * dv / c["tau"]
    legs = np.column_stack([b[f"leg.length[{i}]"] for i in range(1, 7)])
    poses = np.column_stack([b[f"platform.pose[{i}]"] for i in range(1, 7)])
    rows = range(0, len(poses), 7)
    g_pose = max(np.linalg.norm(np.linalg.solve(newton_raphson_jacobian(GEOM, poses[k]),
                                                np.diag(2 * legs[k])), np.inf) for k in rows)
    g_rate = max(np.linalg.norm(np.linalg.inv(inverse_jacobian(GEOM, poses[k])), np.inf) for k in rows)
    rel = dL / GEOM.leg_min_m
    peak = lambda g: max(np.max(np.abs(b[f"{g}[{i}]"])) for i in range(1, 7))  # noqa: E731
    return {
        "leg.length": dL, "leg.velocity": dv, "leg.acceleration": da,
        "platform.pose": 2 * g_pose * dL,
        "platform.velocity": 2 * (g_rate * _l1_gain(config, "velocity") * dv + rel * peak("platform.velocity")),
        "platform.acceleration": 2 * (g_rate * _l1_gain(config, "acceleration") * da
                                      + rel * peak("platform.acceleration")),
    }


def _check_quantized(a: dict, b: dict, config: str) -> int:
    """Returns the number of communication points with identical discrete outputs."""
    digit = loop_constants(params_of(config, True))["digit_mA"]
    for i in range(1, 7):
        assert np.max(np.abs(a[f"leg.counts[{i}]"] - b[f"leg.counts[{i}]"])) <= 1.0
        assert np.max(np.abs(a[f"leg.da_word[{i}]"] - b[f"leg.da_word[{i}]"])) <= 1.0
        assert np.max(np.abs(a[f"leg.current[{i}]"] - b[f"leg.current[{i}]"])) <= digit * (1 + 1e-12)
    n = len(b["leg.counts[1]"])
    differ = np.zeros(n, dtype=bool)
    for g in DISCRETE:
        for i in range(1, 7):
            differ |= a[f"{g}[{i}]"] != b[f"{g}[{i}]"]
    k0 = int(np.argmax(differ)) if differ.any() else n
    scales = full_scales(params_of(config, True))
    name, value = worst(scaled_deviation(a, b, scales, slice(0, k0)))
    assert value <= TOL, f"{name}: {value:.3e} while the discrete outputs agree exactly"
    if k0 < n:
        bounds = _loose_bounds(config, b)
        for g, bound in bounds.items():
            for i in range(1, 7):
                d = np.max(np.abs(a[f"{g}[{i}]"][k0:] - b[f"{g}[{i}]"][k0:]))
                assert d <= bound, f"{g}[{i}]: {d:.3e} > {bound:.3e} after the first discrete difference"
    print(f"\n[{config}] discrete outputs identical at {k0} of {n} points; worst scaled deviation "
          f"{value:.2e} ({name})")
    return k0


@pytest.mark.slow
@pytest.mark.parametrize("config", CONFIGS)
def test_quantized_within_one_count_and_one_digit(paths, config):
    a, b = run(paths, config, True, "c"), run(paths, config, True, "py")
    _assert_demanding(b)
    assert all(np.all(b[f"leg.counts[{i}]"] == np.round(b[f"leg.counts[{i}]"])) for i in range(1, 7))
    _check_quantized(a, b, config)


def test_loose_bounds_have_the_derived_sizes(paths):
    """Two counts of length (0.14 mm), one digit of valve speed (1.18 in/s/mA x 1.22e-3 mA =
    3.7e-5 m/s), and platform bounds of the same order through the kinematics."""
    b = run(paths, "default", True, "py")
    bounds = _loose_bounds("default", b)
    assert bounds["leg.length"] == pytest.approx(2 * 0.0254 / 363.6)
    assert bounds["leg.velocity"] == pytest.approx(1.18 * 0.0254 * 40 / 32767, rel=1e-4)
    assert 1e-5 < bounds["platform.pose"] < 1e-2


def _aligned(step: int) -> dict:
    return {(k // step) * step: v for k, v in SCHEDULE.items()}


def test_a_step_of_29_ticks_is_29_single_ticks(paths):
    """An FMU step of d/2900 s runs d servo ticks (with forward kinematics after each): the
    29-tick run equals the single-tick run at every shared point, bit for bit, and agrees with
    the Python FMU stepped the same way."""
    schedule = _aligned(29)
    one = drive(paths[0], {}, schedule=schedule, n_ticks=29 * 138)
    many = drive(paths[0], {}, schedule=schedule, n_ticks=29 * 138, step_ticks=29)
    for name in one:
        assert np.array_equal(one[name][::29], many[name]), name
    python = drive(paths[1], {}, schedule=schedule, n_ticks=29 * 138, step_ticks=29)
    _check_quantized(many, python, "default")
