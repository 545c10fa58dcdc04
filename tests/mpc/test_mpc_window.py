"""The horizon window: cached lattice sampling equals direct sampling; polygons follow the schedule."""

from __future__ import annotations

import numpy as np
import pytest
from mpc_helpers import MODEL
from sim_helpers import nao_walk

from fri_mpc.mpc.polygons import inradius
from fri_mpc.mpc.window import HorizonWindow
from fri_mpc.reference import PaperReference
from fri_mpc.support import SupportSchedule, nao_double_support, nao_sole
from fri_mpc.walking import WalkingReference, WalkingSchedule


def _windows(reference, schedule, t):
    cached = HorizonWindow(reference, schedule, MODEL.omega, 50, 0.01, 0.001, 8, reserve_m=0.015)
    direct = HorizonWindow(reference, schedule, MODEL.omega, 50, 0.01, 0.001, 8, reserve_m=0.015)
    direct.stride = 0  # force direct sampling
    return cached.at(t), direct.at(t)


@pytest.mark.parametrize("t", [0.0, 0.537, 1.999, 3.2])
def test_lattice_cache_equals_direct_sampling(t):
    """On the control lattice the cached window equals sampling the walking reference and schedule afresh."""
    plan = nao_walk(n_steps=6)
    ref, sch = WalkingReference(MODEL, plan), WalkingSchedule(plan)
    a, b = _windows(ref, sch, t)
    np.testing.assert_allclose(a.fri_ref_m, b.fri_ref_m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.dcm_ref_m, b.dcm_ref_m, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.poly_A, b.poly_A)
    np.testing.assert_array_equal(a.poly_b, b.poly_b)
    assert a.poly_token == b.poly_token and a.uniform == b.uniform
    np.testing.assert_array_equal(a.reserve_m, b.reserve_m)


def test_window_samples_the_reference_at_the_mpc_grid():
    """fri_ref[k] is the reference FRI at t + k T and dcm_ref[k] the reference DCM at t + (k + 1) T."""
    ref = PaperReference(MODEL)
    w = HorizonWindow(ref, SupportSchedule(nao_sole("left")), MODEL.omega, 20, 0.01, 0.001, 8, 0.0).at(0.25)
    s = ref.sample(0.25 + 0.01 * np.arange(21))
    np.testing.assert_allclose(w.fri_ref_m, s.fri_m[:-1], atol=1e-15)
    np.testing.assert_allclose(w.dcm_ref_m, (s.com_m + s.com_velocity_mps / MODEL.omega)[1:], atol=1e-15)


def test_polygon_window_changes_at_phase_boundaries_only():
    """The token changes when a phase boundary enters the horizon and stays equal otherwise."""
    plan = nao_walk(n_steps=6)
    win = HorizonWindow(WalkingReference(MODEL, plan), WalkingSchedule(plan), MODEL.omega, 50, 0.01, 0.001, 8, 0.0)
    tokens = [win.at(k * 0.001).poly_token for k in range(2000)]
    changes = sum(a != b for a, b in zip(tokens, tokens[1:]))
    starts = [ph.start_s for ph in plan.phases if ph.start_s < 2.5]
    assert 0 < changes <= 10 * 50 * len(starts)  # a boundary moves one grid cell per 10 control steps
    assert tokens[0] != tokens[-1]


def test_inradius_of_a_box_is_half_its_short_side():
    """The Chebyshev radius of the NAO sole (0.157 x 0.088 m) is 0.044 m; double support 0.0785 m."""
    assert inradius(nao_sole("left")) == pytest.approx(0.044, abs=1e-9)
    assert inradius(nao_double_support()) == pytest.approx(0.0785, abs=1e-9)


def test_short_first_sample_shifts_every_later_sample():
    """With T_0 = 1 ms the window samples t, t + T_0, t + T_0 + T, ...; cached (lattice) and direct sampling agree."""
    plan = nao_walk(n_steps=4)
    ref, sched = WalkingReference(MODEL, plan), WalkingSchedule(plan)
    cached = HorizonWindow(ref, sched, MODEL.omega, 50, 0.01, 0.001, 8, reserve_m=0.015, first_period_s=0.001)
    t = 0.537
    w = cached.at(t)
    times = t + np.concatenate([[0.0], 0.001 + 0.01 * np.arange(50)])  # samples 0..N
    s = ref.sample(times)
    np.testing.assert_allclose(w.fri_ref_m, s.fri_m[:-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(w.dcm_ref_m, (s.com_m + s.com_velocity_mps / MODEL.omega)[1:], rtol=0, atol=1e-12)
    direct = cached._direct(t)
    np.testing.assert_array_equal(w.poly_A, direct.poly_A)
    np.testing.assert_array_equal(w.poly_b, direct.poly_b)


def test_a_window_marched_across_block_refills_equals_a_fresh_fill_bit_for_bit():
    """Stepping every few control periods refills the cache every block_s keeping the overlap; each window
    equals, exactly, the window of a new cache filled whole at that time (the kept samples were computed at
    (j + k) dt with the same integer j + k), and direct sampling to rounding; a window handed out before a
    refill keeps its numbers (it views the old block, which is not reused)."""
    plan = nao_walk(n_steps=6)
    ref, sch = WalkingReference(MODEL, plan), WalkingSchedule(plan)

    def window(**kw):
        return HorizonWindow(ref, sch, MODEL.omega, 40, 0.025, 0.001, 8, reserve_m=0.015, first_period_s=0.001, **kw)

    cached, direct = window(block_s=0.05), window()
    direct.stride = 0  # force direct sampling
    first = cached.at(0.0)
    kept = (np.array(first.fri_ref_m), np.array(first.dcm_ref_m))
    blocks = set()
    for j in range(0, 1500, 7):  # 7 ms apart: most windows fall inside a block, some start a refill
        a, fresh, b = cached.at(j * 0.001), window(block_s=0.05).at(j * 0.001), direct.at(j * 0.001)
        blocks.add(cached._j0)
        np.testing.assert_array_equal(a.fri_ref_m, fresh.fri_ref_m)
        np.testing.assert_array_equal(a.dcm_ref_m, fresh.dcm_ref_m)
        np.testing.assert_array_equal(a.poly_b, fresh.poly_b)
        assert a.poly_token == fresh.poly_token
        np.testing.assert_allclose(a.fri_ref_m, b.fri_ref_m, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.poly_b, b.poly_b)
    assert len(blocks) > 20  # 1.5 s in 50 ms blocks: the overlap path ran many times
    np.testing.assert_array_equal(first.fri_ref_m, kept[0])
    np.testing.assert_array_equal(first.dcm_ref_m, kept[1])


@pytest.mark.parametrize("plan", ["constant", "walk"])
def test_invalidated_window_refills_once_per_block(plan, monkeypatch):
    """After invalidate() the next window refills the block, and the ones after it read the cache.

    Marching 1000 control steps of 1 ms with the default 0.05 s block is 1000 / 50 = 20 block fills, plus the
    one after each invalidate(); a constant support used to stay stale and refill at every step (1000 fills).
    """
    if plan == "constant":
        ref, sched = PaperReference(MODEL), SupportSchedule(nao_sole("left"))
    else:
        walk = nao_walk(n_steps=4)
        ref, sched = WalkingReference(MODEL, walk), WalkingSchedule(walk)
    win = HorizonWindow(ref, sched, MODEL.omega, 50, 0.01, 0.001, 8, reserve_m=0.015)
    fills = []
    original = win._fill_block
    monkeypatch.setattr(win, "_fill_block", lambda j: (fills.append(j), original(j)))
    win.invalidate()
    for k in range(1000):
        win.at(k * 0.001)
    assert len(fills) == 20
    win.invalidate()
    win.at(0.5)
    win.at(0.501)
    assert len(fills) == 21
