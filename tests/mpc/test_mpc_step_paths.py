"""The cheap per-step paths of the MPC give the same numbers as the checked, recomputing ones.

The controller validates its arguments once at build and then calls
``MPCSolver.solve_step``; the window brings the QP's tightened offsets from
per-polygon tables (``CondensedQP.set_window``); the latency histogram bins in
bulk. Each is compared here with the route it replaces, exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from mpc_helpers import ESTIMATOR, MODEL, controller
from sim_helpers import nao_walk

from fri_mpc.config import validate
from fri_mpc.controllers import ControllerContext, Measurement, make_controller
from fri_mpc.controllers.mpc import ROUNDING_M
from fri_mpc.errors import ParameterError
from fri_mpc.mpc.qp import build_qp
from fri_mpc.mpc.timing import LatencyHistogram
from fri_mpc.support import nao_double_support
from fri_mpc.walking import WalkingReference, WalkingSchedule


def _walking_controller(horizon: int = 40):
    plan = nao_walk(n_steps=6)
    cfg = validate({"controller": {"name": "mpc_ude", "horizon": horizon, "deadline_s": 1.0}, "estimator": ESTIMATOR})
    ctx = ControllerContext(MODEL, WalkingReference(MODEL, plan), WalkingSchedule(plan), 1e-3, cfg.controller,
                            cfg.estimator)
    return make_controller("mpc_ude", ctx)


def test_buffered_histogram_bins_as_the_per_sample_rule():
    """3000 samples (two buffer flushes and a remainder) land in the bins of the rule floor(log(d / 0.1) / log(1.01))."""
    rng = np.random.default_rng(7)
    data = rng.lognormal(np.log(50.0), 1.0, 3000)
    h = LatencyHistogram()
    for d in data:
        h.add(float(d))
    expected = np.zeros_like(h._counts)
    for d in data:  # the rule of the module docstring, one sample at a time (math.log, not numpy)
        expected[min(int(math.log(max(d, 0.1) / 0.1) / math.log(1.01)), len(expected) - 1)] += 1
    assert h.count == 3000 and h.max_us == data.max()
    np.testing.assert_array_equal(h._counts, expected)
    # the share above 100 us is the share of the samples past 100 us's bin (to its 1 % width)
    assert abs(h.share_above(100.0) - np.mean(data > 100.0)) <= np.mean(np.abs(data / 100.0 - 1.0) < 0.011)


def test_solve_step_is_solve_without_the_checks():
    """Over a walk's first second, solve_step (the controller's route) and solve (checked, copying) give the same plan.

    Two identical controllers see the same sequence (a backend keeps its active set from step to step).
    """
    one, two = _walking_controller(), _walking_controller()
    rng = np.random.default_rng(1)
    for k in range(0, 1000, 37):
        t = k * 1e-3
        x0 = np.concatenate([rng.normal(0.0, 0.005, 2), rng.normal(0.0, 0.02, 2)])
        dhat, cop = rng.normal(0.0, 0.3, 2), rng.normal(0.0, 0.005, 2)
        a = one.solver.solve(t, x0, dhat, cop, one.window.at(t))
        b = two.solver.solve_step(t, x0[:2].copy(), x0[2:].copy(), dhat, cop, two.window.at(t))
        assert a.status == b.status and a.fast_path == b.fast_path
        np.testing.assert_array_equal(a.cops_m, b.cops_m)
        np.testing.assert_array_equal(a.capture_point_m, b.capture_point_m)
        assert a.slack_m == b.slack_m and a.objective == b.objective


def test_window_tables_give_the_offsets_set_polygons_computes():
    """set_window (tables of the window) and set_polygons (computed) give the same b, h, padding and G, on a walk."""
    ctrl = _walking_controller()
    fast, slow = build_qp(ctrl.problem), build_qp(ctrl.problem)
    for k in range(0, 2500, 53):
        w = ctrl.window.at(k * 1e-3)
        assert fast.set_window(w) == slow.set_polygons(w.poly_A, w.poly_b, w.poly_token, w.uniform, w.reserve_m)
        np.testing.assert_array_equal(fast.polygon_window[1], slow.polygon_window[1])
        rows = ctrl.problem.horizon * ctrl.problem.max_polygon_edges  # the polygon rows' h (the terminal ones: per step)
        np.testing.assert_array_equal(fast._h[:rows], slow._h[:rows])
        np.testing.assert_array_equal(fast.padded_rows(), slow.padded_rows())
        np.testing.assert_array_equal(fast.G_values(), slow.G_values())
        # equal polygon ids of two samples mean equal half-planes (what DAQP's runs rely on)
        ids = w.sample_ids
        same = ids[:, None] == ids[None, :]
        i, j = np.nonzero(same)
        np.testing.assert_array_equal(w.poly_A[i], w.poly_A[j])


def test_prepare_from_the_window_views_equals_prepare_from_arrays():
    """The per-axis stack built from the window's head and strided tail equals the one from the joined arrays."""
    ctrl = _walking_controller()
    qp = build_qp(ctrl.problem)
    w = ctrl.window.at(0.537)
    x0, dhat, cop = np.array([0.01, -0.02, 0.1, 0.05]), np.array([0.3, -0.2]), np.array([0.002, 0.001])
    a = qp.prepare(x0, dhat, cop, w.fri_ref_m, w.dcm_ref_m).copy()
    b = qp.prepare_window(x0[:2], x0[2:], dhat, cop, w)
    np.testing.assert_array_equal(a, b)


def test_a_fast_path_plan_needs_no_polygon_guard():
    """The controller skips the guard on fast-path plans: their first CoP passed the same rows, A_0 p_0 <= b_0."""
    ctrl = controller("mpc_ude", nao_double_support(), horizon=40)
    ctrl.reset(Measurement(0.0, np.zeros(2), np.zeros(2)))
    rng = np.random.default_rng(4)
    fast = near = 0
    for k in range(300):
        t = k * 1e-3
        scale = 10.0 ** rng.uniform(-3.0, -1.0)  # from deep inside the hull to well beyond its edges
        ctrl.solver.reset()  # no skipping of the fast path after an active solve
        plan = ctrl.solver.solve(t, rng.normal(0.0, scale, 4), rng.normal(0.0, 20.0 * scale, 2),
                                 rng.normal(0.0, scale, 2), ctrl.window.at(t))
        if plan.fast_path:
            fast += 1
            w = ctrl.window.at(t)
            margin = (w.poly_A[0] @ plan.first_cop_m - w.poly_b[0]).max()
            assert margin <= ROUNDING_M
            near += margin > -0.01  # first CoP within 1 cm of an edge
    assert fast > 0 and near > 0 and fast < 300  # the sample exercised the fast path, near edges, and the backend


def test_solve_takes_the_predictors_forecast_shape():
    """The harmonic predictor's forecast is (N + 1, 2) (samples 0..N-1 and d_term); solve accepts it, and a held forecast
    of the same value gives the plan of the held estimate (the QP broadcasts a (2,) estimate to those N + 1 rows)."""
    ctrl = controller("mpc_ude", nao_double_support(), horizon=20, disturbance_model="harmonic")
    forecast = ctrl.predictor.forecast(np.array([0.4, -0.3]))
    assert forecast.shape == (21, 2)
    w = ctrl.window.at(0.0)
    held = np.array([0.4, -0.3])
    a = ctrl.solver.solve(0.0, np.zeros(4), np.broadcast_to(held, (21, 2)), np.zeros(2), w)
    b = ctrl.solver.solve(0.0, np.zeros(4), held, np.zeros(2), w)
    assert a.ok and b.ok
    np.testing.assert_array_equal(a.cops_m, b.cops_m)
    with pytest.raises(ParameterError, match=r"^dhat = \(20, 2\)"):
        ctrl.solver.solve(0.0, np.zeros(4), np.zeros((20, 2)), np.zeros(2), w)
