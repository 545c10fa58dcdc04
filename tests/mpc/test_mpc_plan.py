"""The MPC's plan: which sample holds at a time, what may be applied, failed plans."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fri_mpc.mpc.plan import Plan


def _plan(first_period_s=0.0, status="optimal", slack=0.0):
    cops = np.arange(10, dtype=float).reshape(5, 2)  # sample k holds (2k, 2k + 1)
    return Plan(2.0, 0.01, cops, slack, status, 3, False, "daqp", "daqp", first_period_s=first_period_s)


@pytest.mark.parametrize("t,k", [(2.0, 0), (2.0099, 0), (2.01, 1), (2.0249, 2), (2.04, 4), (9.0, 4), (1.0, 0)])
def test_uniform_grid_sample_k_holds_over_k_T_to_k_plus_1_T(t, k):
    """cop_at(start + tau) = cops[floor(tau / T)], clamped to the horizon (the last sample is held past it)."""
    np.testing.assert_array_equal(_plan().cop_at(t), [2 * k, 2 * k + 1])


@pytest.mark.parametrize("t,k", [(2.0, 0), (2.0009, 0), (2.001, 1), (2.0109, 1), (2.011, 2), (2.031, 4)])
def test_a_short_first_sample_shifts_the_grid(t, k):
    """With sample 0 lasting T0 = 1 ms, sample k >= 1 starts at start + T0 + (k - 1) T."""
    np.testing.assert_array_equal(_plan(first_period_s=0.001).cop_at(t), [2 * k, 2 * k + 1])


def test_only_an_optimal_plan_with_finite_values_may_be_applied():
    assert _plan().ok
    assert not _plan(status="max_iter").ok
    assert not _plan(slack=math.nan).ok
    failed = Plan.failed("deadline", 2.0, 0.01, 5, "daqp", "daqp")
    assert not failed.ok and failed.cops_m.shape == (5, 2) and np.all(np.isnan(failed.cops_m))
    assert math.isnan(failed.objective)  # no objective for a plan that was not solved
