"""The filters' design and discretisation computed without scipy.signal give scipy.signal's
bits (components/filters.py computes them itself so that designing a filter does not
import scipy.signal, about a second of every start)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from components import filters
from components.stewart.servo_params import actuator_discretization

ORDERS = range(1, 9)
CUTOFFS = [1.0, 20.0, 30.0, 2 * np.pi * 20.0, 125.66370614359172, 1e3, 0.37]


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("order", ORDERS)
def test_butterworth_design_and_state_space_are_scipys_bits(order):
    for cutoff in CUTOFFS:
        design = filters.FilterDesign(order=order, cutoff_rad_s=cutoff)
        b, a = filters.analog_ba(design)
        sb, sa = signal.butter(order, cutoff, btype="low", analog=True, output="ba")
        assert same(b, sb) and same(a, sa), (order, cutoff)
        for ours, theirs in zip(filters._tf2ss(b, a), signal.tf2ss(sb, sa)):
            assert same(ours, theirs), (order, cutoff)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_zero_order_hold_is_scipys_bits(order):
    for cutoff in CUTOFFS:
        for dt in (1 / 2900, 1 / 100, 3 / 2900, 0.5):
            design = filters.FilterDesign(order=order, cutoff_rad_s=cutoff)
            ours = filters.discretize(design, dt)
            Ad, Bd, Cd, Dd, _ = signal.cont2discrete(signal.tf2ss(*signal.butter(
                order, cutoff, btype="low", analog=True, output="ba")), dt, method="zoh")
            for m, ref in zip((ours.A, ours.B, ours.C, ours.D), (Ad, Bd, Cd, Dd)):
                assert same(m, np.array(np.real_if_close(ref), dtype=float)), (order, cutoff, dt)


def test_a_cascade_and_the_actuator_discretisation_are_scipys_bits():
    designs = [filters.FilterDesign(order=2, cutoff_rad_s=30.0), filters.FilterDesign(order=3, cutoff_rad_s=30.0)]
    ours = filters.discretize_cascade(designs, 1 / 2900)
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete(filters.analog_cascade_ss(designs), 1 / 2900, method="zoh")
    assert same(ours.A, Ad) and same(ours.B, Bd)
    tau, dt = 0.0064, 1 / 2900
    A = np.array([[0.0, 1.0], [0.0, -1.0 / tau]])
    B = np.array([[0.0], [1.0 / tau]])
    sAd, sBd, *_ = signal.cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), dt, method="zoh")
    Ad, Bd = actuator_discretization(tau, dt)
    assert same(Ad, sAd) and same(Bd, sBd[:, 0])


def test_a_transfer_function_of_another_form_still_goes_to_scipy():
    # a numerator with a leading (near) zero: scipy trims it and warns; we hand it over
    with pytest.warns(signal.BadCoefficients):
        ours = filters._tf2ss([0.0, 1.0], [1.0, 2.0, 3.0])
    with pytest.warns(signal.BadCoefficients):
        theirs = signal.tf2ss([0.0, 1.0], [1.0, 2.0, 3.0])
    assert all(same(x, y) for x, y in zip(ours, theirs))
