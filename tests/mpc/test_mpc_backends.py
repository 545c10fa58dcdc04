"""Every installed backend solves the same QP to the same answer; names are checked."""

from __future__ import annotations

import numpy as np
import pytest
from mpc_helpers import SMALL, constant_window

from fri_mpc.errors import UnknownNameError
from fri_mpc.mpc.backends import BACKENDS, INSTALL_HINT, backend_names, check_backend
from fri_mpc.mpc.solver import MPCSolver
from fri_mpc.support import nao_sole

#: tight tolerances so that first-order solvers reach 1e-5 relative agreement
TIGHT = {
    ("osqp", "osqp"): {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 200000, "polishing": True},
    ("qpsolvers", "osqp"): {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 200000, "polishing": True},
    ("qpsolvers", "clarabel"): {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12},
    ("qpsolvers", "proxqp"): {"eps_abs": 1e-8, "eps_rel": 0.0, "max_iter": 100000},
    ("qpsolvers", "piqp"): {"eps_abs": 1e-12, "eps_rel": 1e-12},
    ("casadi", "osqp"): {"osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10}},
}
PAIRS = [(b, s) for b, cls in sorted(BACKENDS.items()) for s in cls.installed_solvers()]

#: (polygon, state [x, y, xdot, ydot], dhat): constraints active; the rotated sole couples x and y
CASES = {
    "box_active": (nao_sole("left"), [0.02, 0.0, 0.1, 0.075], [0.5, 1.0]),
    "rotated_active": (nao_sole("left").transformed((0.01, 0.0), 0.4), [0.02, 0.0, 0.1, 0.2], [0.5, 1.0]),
    "box_slack": (nao_sole("left"), [0.02, 0.0, 0.1, 0.3], [0.5, 1.0]),
}


def _solve(backend, solver, case):
    poly, x0, dhat = CASES[case]
    win = constant_window(SMALL, poly, fri_ref=(0.01, 0.02), dcm_ref=(0.01, 0.02))
    s = MPCSolver(SMALL, backend, solver, time_limit_s=0.0, fast_path=False, backend_options=TIGHT.get((backend, solver)))
    return s.solve(0.0, x0, dhat, [0.03, 0.04], win)


@pytest.fixture(scope="module")
def reference_plans():
    return {case: _solve("daqp", "daqp", case) for case in CASES}


def test_cases_have_active_constraints(reference_plans):
    """Each comparison case has active polygon rows, and the rotated one has rows coupling x and y."""
    for case, plan in reference_plans.items():
        poly = CASES[case][0]
        margins = plan.cops_m @ poly.A.T - poly.b
        assert np.sum(margins > -1e-4) >= 1, case
    rot = CASES["rotated_active"][0]
    active = (reference_plans["rotated_active"].cops_m @ rot.A.T - rot.b) > -1e-4
    assert np.all(np.abs(rot.A[np.any(active, axis=0)]) > 0.1)  # active edges have both normal components
    assert reference_plans["box_slack"].slack_m > 1e-3


@pytest.mark.parametrize("backend,solver", PAIRS, ids=[f"{b}-{s}" for b, s in PAIRS])
@pytest.mark.parametrize("case", list(CASES))
def test_backends_agree(backend, solver, case, reference_plans):
    """First CoP, objective and slack agree with DAQP (relative 1e-5) for every installed backend."""
    plan = _solve(backend, solver, case)
    ref = reference_plans[case]
    assert plan.ok, plan.status
    scale = np.max(np.abs(ref.first_cop_m))
    np.testing.assert_allclose(plan.first_cop_m, ref.first_cop_m, rtol=0, atol=1e-5 * scale)
    assert plan.objective == pytest.approx(ref.objective, rel=1e-5)
    assert plan.slack_m == pytest.approx(ref.slack_m, rel=1e-5, abs=1e-9)


def test_unknown_backend_lists_the_installed_ones():
    """An unknown backend raises UnknownNameError on controller.backend listing the installed backends."""
    with pytest.raises(UnknownNameError) as err:
        check_backend("gurobi_magic", "auto")
    assert err.value.name == "controller.backend"
    assert err.value.known == backend_names()
    assert INSTALL_HINT in str(err.value)


def test_unknown_solver_lists_the_installed_ones():
    """A solver the backend cannot use raises UnknownNameError on controller.solver with the choices."""
    with pytest.raises(UnknownNameError) as err:
        check_backend("qpsolvers", "no_such_solver")
    assert err.value.name == "controller.solver"
    assert "daqp" in err.value.known and "auto" in err.value.known
    with pytest.raises(UnknownNameError, match="controller.solver"):
        check_backend("osqp", "daqp")


def test_auto_resolves_to_each_backends_default():
    """solver = "auto" gives the backend's default: qpoases (casadi), osqp, daqp, daqp (qpsolvers)."""
    assert check_backend("casadi", "auto") == ("casadi", "qpoases")
    assert check_backend("osqp", "auto") == ("osqp", "osqp")
    assert check_backend("daqp", "auto") == ("daqp", "daqp")
    assert check_backend("qpsolvers", "auto") == ("qpsolvers", "daqp")


@pytest.mark.parametrize("solver", ["proxqp", "clarabel", "piqp"])
def test_optional_solver_is_usable_or_refused_cleanly(solver):
    """An optional solver is offered by qpsolvers when installed, else refused with the install hint."""
    try:
        installed = solver in __import__("qpsolvers").available_solvers
    except ImportError:  # pragma: no cover
        pytest.skip("qpsolvers missing")
    if installed:
        assert check_backend("qpsolvers", solver) == ("qpsolvers", solver)
    else:
        with pytest.raises(UnknownNameError, match="fri-mpc\\[solvers\\]"):
            check_backend("qpsolvers", solver)


def test_daqp_split_of_a_polygon_into_bounds_and_general_rows():
    """Axis-aligned half-planes become bounds equal to the polygon's extent (the NAO left sole spans
    x in [-0.047, 0.110], y in [-0.038, 0.050]); a yawed sole has no axis-aligned edge, so every real row
    is general and the bounds stay infinite; padding rows (0 p <= 1) are neither; of two rows on one side
    the tighter bounds."""
    import math

    from fri_mpc.daqp_codes import DAQP_INF
    from fri_mpc.mpc.backends.daqp_ import split_polygon
    from fri_mpc.mpc.polygons import padded_halfplanes
    from fri_mpc.support import SupportPolygon, nao_sole

    sole = nao_sole("left")
    A, b = padded_halfplanes(sole, 8)
    lo, up, gen = split_polygon(A, b)
    np.testing.assert_allclose(lo, sole.vertices_m.min(axis=0), atol=1e-15)
    np.testing.assert_allclose(up, sole.vertices_m.max(axis=0), atol=1e-15)
    assert not gen.any() and gen.shape == (8,)

    c, s = math.cos(0.3), math.sin(0.3)
    yawed = SupportPolygon.from_vertices(sole.vertices_m @ np.array([[c, s], [-s, c]]))
    A, b = padded_halfplanes(yawed, 8)
    lo, up, gen = split_polygon(A, b)
    assert np.all(lo == -DAQP_INF) and np.all(up == DAQP_INF)
    assert gen.sum() == 4 and not gen[4:].any()  # four edges, then padding

    A = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 0.0]])
    lo, up, gen = split_polygon(A, np.array([0.2, 0.1, 0.05, 1.0]))
    assert up.tolist() == [0.1, DAQP_INF] and lo.tolist() == [-DAQP_INF, -0.05] and not gen.any()
