"""The condensed QP: numeric maps against the CasADi formulation, fast path, slack."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from mpc_helpers import MODEL, SMALL, StepReference, constant_window, make_problem

from fri_mpc.errors import ParameterError
from fri_mpc.mpc.problem import MPCProblem, MPCWeights
from fri_mpc.mpc.qp import build_qp
from fri_mpc.mpc.solver import MPCSolver
from fri_mpc.support import SupportPolygon, SupportSchedule, nao_double_support, nao_sole

RNG = np.random.default_rng(7)


def _random_step(qp, polygons):
    N, R = qp.horizon, qp.rows
    from fri_mpc.mpc.polygons import padded_halfplanes

    A = np.empty((N + 1, R, 2))
    b = np.empty((N + 1, R))
    for k in range(N + 1):
        A[k], b[k] = padded_halfplanes(polygons[k % len(polygons)], R)
    qp.set_polygons(A, b, reserve_m=RNG.uniform(0.0, 0.01, N + 1))
    x0 = RNG.normal(0, 0.05, 4)
    dhat = RNG.normal(0, 1.0, 2)
    cop = RNG.normal(0, 0.03, 2)
    fri = RNG.normal(0, 0.03, (N, 2))
    dcm = RNG.normal(0, 0.03, (N, 2))
    qp.prepare(x0, dhat, cop, fri, dcm)
    return qp.theta(x0, dhat, cop, fri, dcm)


def test_numeric_maps_equal_the_casadi_functions():
    """g, h, G of the per-step update equal the CasADi Functions of the formulation (to rounding)."""
    qp = build_qp(SMALL)
    polys = [nao_sole("left"), nao_sole("right").transformed((0.05, 0.02), 0.3), nao_double_support(), SupportPolygon.unbounded()]
    for _ in range(3):
        theta = _random_step(qp, polys)
        upd = qp.update()
        f = qp.functions
        np.testing.assert_allclose(upd.g, np.array(f["g"](theta).full()).ravel(), rtol=1e-11, atol=1e-9)
        np.testing.assert_allclose(upd.h, np.array(f["h"](theta).full()).ravel(), rtol=1e-11, atol=1e-12)
        np.testing.assert_array_equal(qp.G_csc().toarray(), np.array(f["G"](theta).full()))
        # the numpy rows a backend builds from the half-planes are the same rows (terminal: to rounding)
        rows = np.arange(qp.m)
        np.testing.assert_allclose(upd.constraints.dense_rows(rows), qp.G_csc().toarray(), rtol=1e-13, atol=0)


def test_quadratic_model_reproduces_the_objective():
    """0.5 z'Hz + g'z + J(0) equals the CasADi objective J(z) at random z (H constant, g affine)."""
    qp = build_qp(SMALL)
    theta = _random_step(qp, [nao_sole("left")])
    upd = qp.update()
    J0 = qp.objective(np.zeros(qp.n), theta)
    for _ in range(3):
        z = RNG.normal(0, 0.05, qp.n)
        z[-1] = abs(z[-1])
        model = 0.5 * z @ qp.H @ z + upd.g @ z + J0
        assert model == pytest.approx(qp.objective(z, theta), rel=1e-10)


def test_hessian_is_positive_definite_and_axis_block_diagonal():
    """H > 0 with two identical axis blocks (the cost is a sum over axes), so it is factored once."""
    qp = build_qp(SMALL)
    N = qp.horizon
    assert np.linalg.eigvalsh(qp.H).min() > 0
    np.testing.assert_array_equal(qp.H[:N, :N], qp.H[N : 2 * N, N : 2 * N])
    assert not np.any(qp.H[:N, N:])


def test_reserve_tightens_only_the_planned_samples():
    """b of samples 1..N-1 is lowered by the reserve; sample 0 (applied) and the terminal keep the polygon."""
    qp = build_qp(SMALL)
    win = constant_window(SMALL, nao_sole("left"))
    qp.set_polygons(win.poly_A, win.poly_b, reserve_m=np.full(SMALL.horizon + 1, 0.01))
    _, b = qp.polygon_window
    foot = nao_sole("left")
    np.testing.assert_array_equal(b[0, :4], foot.b)
    np.testing.assert_array_equal(b[-1, :4], foot.b)
    np.testing.assert_allclose(b[1:-1, :4], np.broadcast_to(foot.b - 0.01, (SMALL.horizon - 1, 4)))
    np.testing.assert_array_equal(b[:, 4:], 1.0)  # padding rows untouched


def test_a_small_polygon_is_tightened_to_half_its_inradius_not_to_nothing():
    """A 1 cm square (inradius 5 mm) under the 15 mm default reserve keeps a 2.5 mm square.

    Tightening every edge by the full reserve would put each offset at
    0.005 - 0.015 < 0: an empty polygon, an infeasible QP. The reserve is capped
    at half the inradius (mpc/polygons.py), so each offset of samples 1..N-1 is
    0.005 - 0.0025; the horizon window's table and set_polygons give the same rows.
    """
    from fri_mpc.mpc.polygons import halfplane_inradius
    from fri_mpc.mpc.window import HorizonWindow

    square = SupportPolygon.from_vertices([[-0.005, -0.005], [0.005, -0.005], [0.005, 0.005], [-0.005, 0.005]])
    assert SMALL.cop_reserve_m == pytest.approx(0.015)  # the default reserve, three times the inradius
    qp = build_qp(SMALL)
    win = constant_window(SMALL, square)
    qp.set_polygons(win.poly_A, win.poly_b)  # no reserve given: the problem's, capped per polygon
    A, b = qp.polygon_window
    np.testing.assert_allclose(b[1:-1, :4], 0.0025, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(b[0, :4], square.b)
    for k in range(1, SMALL.horizon):  # a disc of half the inradius still fits
        assert halfplane_inradius(A[k], b[k]) == pytest.approx(0.0025, abs=1e-12)
    hw = HorizonWindow(StepReference(0.0, (0.0, 0.0)), SupportSchedule(square), MODEL.omega, SMALL.horizon,
                       SMALL.period_s, SMALL.period_s, SMALL.max_polygon_edges, SMALL.cop_reserve_m)
    np.testing.assert_array_equal(hw.at(0.0).poly_b_used, b)


def test_fast_path_is_the_constrained_optimum_when_feasible():
    """When the unconstrained minimiser is feasible the fast path takes it, and DAQP finds the same point."""
    win = constant_window(SMALL, nao_double_support())
    args = (0.0, [0.005, 0.0, 0.0, 0.01], [0.2, -0.1], [0.0, 0.0], win)
    fast = MPCSolver(SMALL, "daqp", solver="auto", time_limit_s=0.0, fast_path=True)
    slow = MPCSolver(SMALL, "daqp", solver="auto", time_limit_s=0.0, fast_path=False)
    p_fast, p_slow = fast.solve(*args), slow.solve(*args)
    assert p_fast.fast_path and not p_slow.fast_path and fast.fast_path_steps == 1
    np.testing.assert_allclose(p_fast.cops_m, p_slow.cops_m, atol=1e-10)
    assert p_fast.objective == pytest.approx(p_slow.objective, rel=1e-9)


def test_fast_path_declines_when_the_minimiser_leaves_the_polygon():
    """A state whose unconstrained plan leaves the foot is handed to the backend (fast path not taken)."""
    win = constant_window(SMALL, nao_sole("left"))
    s = MPCSolver(SMALL, "daqp", solver="auto", time_limit_s=0.0, fast_path=True)
    plan = s.solve(0.0, [0.0, 0.0, 0.0, 0.3], [0.0, 1.0], [0.0, 0.0], win)
    assert not plan.fast_path and s.backend_solves == 1
    assert nao_sole("left").signed_margin(plan.cops_m).max() <= 1e-9


def test_terminal_slack_is_the_present_time_shortfall():
    """With the CoP pinned at the edge the slack is e^{-wNT} (q_N - edge) = the capture point's excess now."""
    problem = make_problem(horizon=40, mpc_period_s=0.01, cop_reserve_m=0.0)
    foot = nao_sole("left")
    win = constant_window(problem, foot)
    edge = foot.b[1]  # front edge x = 0.110 m (normal +x)
    delta = 0.004
    x, v = 0.09, 0.0
    dhat_x = (edge + delta - x - v / MODEL.omega) * MODEL.omega2  # capture point x + v/w + d/w2 = edge + delta
    plan = MPCSolver(problem, "daqp", solver="auto", time_limit_s=0.0, fast_path=False).solve(0.0, [x, 0.03, v, 0.0], [dhat_x, 0.0], [x, 0.03], win)
    np.testing.assert_allclose(plan.cops_m[:, 0], edge, atol=1e-12)
    assert plan.slack_m == pytest.approx(delta, rel=1e-9)
    growth = math.exp(MODEL.omega * problem.horizon_s)
    assert plan.capture_point_m[0] - edge == pytest.approx(growth * delta, rel=1e-9)


def test_polygon_with_too_many_edges_is_refused():
    """A support polygon with more edges than max_polygon_edges raises ParameterError naming the key."""
    octagon = SupportPolygon.from_vertices([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 9)[:-1]])
    with pytest.raises(ParameterError, match="controller.max_polygon_edges"):
        constant_window(make_problem(horizon=5, max_polygon_edges=6), octagon)


@pytest.mark.parametrize(
    "kwargs,key",
    [
        ({"horizon": 1}, "controller.horizon"),
        ({"period_s": 0.0}, "controller.mpc_period_s"),
        ({"max_polygon_edges": 2}, "controller.max_polygon_edges"),
        ({"cop_reserve_m": -0.01}, "controller.cop_reserve_m"),
    ],
)
def test_problem_validation_names_the_key(kwargs, key):
    """Bad problem parameters raise ParameterError whose message names the configuration key."""
    with pytest.raises(ParameterError, match=key):
        dataclasses.replace(SMALL, **kwargs)


def test_weight_validation_names_the_key():
    """A negative weight raises ParameterError naming controller.fri_weight."""
    with pytest.raises(ParameterError, match="controller.fri_weight"):
        dataclasses.replace(SMALL.weights, fri_per_m2=-1.0)


def test_a_horizon_beyond_three_seconds_is_refused():
    """N T = 4 s would make the condensed Hessian numerically singular (e^(w N T) ~ 4e9): refused by name."""
    with pytest.raises(ParameterError, match="controller.horizon"):
        dataclasses.replace(SMALL, horizon=100, period_s=0.04)
    assert dataclasses.replace(SMALL, horizon=100, period_s=0.03).horizon_s == pytest.approx(3.0)


def test_workspaces_share_constants_and_keep_their_own_window():
    """Two QPs of one problem share the read-only constant part but not the polygon window.

    Each build is a new workspace on the cached :class:`QPStructure`; setting a
    polygon on one must leave the other's update (the only thing a backend
    reads) untouched, and the update's constraint window is a new object
    exactly when the polygons change.
    """
    a, b = build_qp(SMALL), build_qp(SMALL)
    assert a.structure is b.structure and a is not b
    for shared in (a.H, a.lb, a.ub, a.G_indices):
        assert not shared.flags.writeable
    win_l = constant_window(SMALL, nao_sole("left"))
    win_d = constant_window(SMALL, nao_double_support())
    a.set_polygons(win_l.poly_A, win_l.poly_b, "left", True, win_l.reserve_m)
    b.set_polygons(win_d.poly_A, win_d.poly_b, "double", True, win_d.reserve_m)
    for qp in (a, b):
        qp.prepare(np.zeros(4), np.zeros(2), np.zeros(2), win_l.fri_ref_m, win_l.dcm_ref_m)
    ua, ub = a.update(), b.update()
    assert ua.constraints is not ub.constraints
    # the h of sample 0 is each workspace's own polygon offsets (left sole vs. both soles)
    np.testing.assert_array_equal(ua.h[:4], nao_sole("left").b)
    np.testing.assert_array_equal(ub.h[: len(nao_double_support().b)], nao_double_support().b)
    assert a.update().constraints is ua.constraints  # unchanged window: same object, same version
    a.set_polygons(win_d.poly_A, win_d.poly_b, "double", True, win_d.reserve_m)
    ua2 = a.update()
    assert ua2.G_version == ua.G_version + 1 and ua2.constraints is not ua.constraints
    np.testing.assert_array_equal(ua2.G_csc(a.structure).toarray(), ub.G_csc(b.structure).toarray())


def test_the_blocks_below_the_config_hold_no_defaults_of_their_own():
    """MPCProblem, MPCWeights, MPCSolver and LIPMParameters take every setting from their caller.

    A default written in a block as well as in the settings drifts (MPCSolver
    once defaulted to OSQP while the settings said DAQP), so the blocks have
    none and ``from_settings`` is the route from a configuration: the default
    [controller] section plans N = 40 samples of T = 0.025 s, the same 1 s
    horizon as the first release's 100 x 0.01 s.
    """
    import inspect

    from fri_mpc.config import MPCSettings, PlantSettings
    from fri_mpc.model import LIPMParameters

    for cls in (MPCWeights, LIPMParameters):
        assert all(f.default is dataclasses.MISSING for f in dataclasses.fields(cls)), cls
    problem_defaults = {f.name for f in dataclasses.fields(MPCProblem) if f.default is not dataclasses.MISSING}
    assert problem_defaults == {"first_period_s"}  # 0 = a uniform grid, not a setting (from_settings resolves it)
    def defaults(fn) -> set[str]:
        return {n for n, p in inspect.signature(fn).parameters.items() if p.default is not p.empty}

    from fri_mpc.mpc.backends import check_backend, make_backend
    from fri_mpc.mpc.window import HorizonWindow

    assert defaults(MPCSolver) == {"backend_options"}
    assert defaults(check_backend) == set() and defaults(make_backend) == {"options"}
    assert "reserve_m" not in defaults(HorizonWindow)  # 0 would silently drop the settings' 15 mm reserve
    c = MPCSettings()
    p = MPCProblem.from_settings(LIPMParameters.from_settings(PlantSettings()), c)
    assert (p.horizon, p.period_s) == (c.horizon, c.mpc_period_s) == (40, 0.025)
    assert p.horizon * p.period_s == pytest.approx(1.0)
    # each sample is a whole number of 1 ms control periods, so the window stays on its lattice
    assert round(p.period_s / 1e-3) * 1e-3 == pytest.approx(p.period_s, abs=1e-15)
    w = p.weights
    assert (w.fri_per_m2, w.dcm_per_m2, w.cop_rate_per_m2) == (c.fri_weight, c.dcm_weight, c.cop_rate_weight)
    assert p.cop_reserve_m == c.cop_reserve_m and p.max_polygon_edges == c.max_polygon_edges
    assert MPCSolver.from_settings(p, c).backend_name == c.backend == "daqp"


def test_the_problem_refuses_exactly_the_ranges_the_settings_accept():
    """MPCProblem's range checks are the [controller] specs: the bounds pass, one step beyond is refused alike.

    For each key the settings' Spec gives the range; a problem built in Python
    accepts its end points and refuses the value just past them with the same
    ``expected ...`` text a configuration file gets.
    """
    from fri_mpc.config import MPCSettings
    from fri_mpc.config.settings import field_spec

    fields = {"horizon": "horizon", "max_polygon_edges": "max_polygon_edges", "cop_reserve_m": "cop_reserve_m",
              "mpc_period_s": "period_s"}  # [controller] key -> MPCProblem field
    for key, name in fields.items():
        spec = field_spec(MPCSettings, key)
        step = 1 if spec.kind == "int" else 1e-9
        # a grid whose N T stays within the 3 s limit at either end of the range tested
        base = {"horizon": dataclasses.replace(SMALL, period_s=0.001), "mpc_period_s": dataclasses.replace(SMALL, horizon=2)}
        base = base.get(key, SMALL)
        for ok in ([spec.high] if spec.low_open else [spec.low, spec.high]):
            dataclasses.replace(base, **{name: ok})
        bad = [spec.high + step, spec.low if spec.low_open else spec.low - step]
        for value in bad:
            with pytest.raises(ParameterError) as err:
                dataclasses.replace(base, **{name: value})
            assert str(err.value) == f"controller.{key} = {value!r}: expected {spec.expected()}"
            with pytest.raises(ParameterError) as cfg_err:
                MPCSettings(**{key: value})
            assert str(cfg_err.value) == str(err.value)
