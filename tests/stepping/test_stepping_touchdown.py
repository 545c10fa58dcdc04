"""The stepping MPC at and around touchdown: the cheap routes give what the old ones gave, and the deadline acts.

- The controller's stepping QP (the persistent DAQP workspace of fri_mpc/mpc/stepping_workspace.py, built before
  the run, one shape per count of samples before touchdown) is checked against the old per-step route
  (fri_mpc/mpc/stepping.py's solve_step, assembled afresh and solved through qpsolvers) on every tenth solve of
  pushed runs. Both are the same strictly convex QP, so they have one optimum; each solver stops at its primal
  tolerance (1e-6 on costs scaled 1e2-1e8), which moves the optimum by well under TOL_M = 2e-5 m (the tolerance of
  tests/stepping/test_stepping_qp.py).
- At touchdown the new double-support hull gets its CoP reserve without an LP when the reserve is at most half of a
  lower bound of its inradius; the reserve is then the one the LP route gives (min(r, inradius / 2) = r).
- The window after a touchdown (reference kept, polygons read again) is the one a new window samples afresh.
- A stepping solve that misses the deadline is recovered with the last plan of the swing and counted.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.mpc.polygons import (
    RESERVE_INRADIUS_FRACTION,
    halfplane_inradius,
    inradius_floor,
    padded_halfplanes,
    polygon_table,
)
from fri_mpc.mpc.stepping import solve_step
from fri_mpc.mpc.window import HorizonWindow
from fri_mpc.stepping.bounds import koolen_distance_m, pulse_bound_mps2
from fri_mpc.stepping.region import mirrored
from fri_mpc.stepping.support import Footstep
from fri_mpc.support import SupportPolygon, nao_sole

G1 = Path(__file__).resolve().parents[2] / "benchmarks" / "scenarios" / "capability" / "g1_stepping.toml"
TOL_M = 2e-5  # the two QP routes' answers (module docstring)
G1_SOLE = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03))


def _pushed_run(direction, fraction=0.85, *overrides):
    """G1 on its left sole (benchmarks/scenarios/capability/g1_stepping.toml), a 0.1 s push of ``fraction`` of the
    forward 1-step bound (Koolen's d_1 with the 0.12 m toe, docs/formulation.md section 16), forward or half of it
    to the right (the sole's edge is 0.03 m away there: a step too)."""
    w = math.sqrt(9.81 / 0.673)
    A = fraction * pulse_bound_mps2(w, koolen_distance_m(0.12, 0.4, w, 0.3, 1), 0.1)
    u = {"forward": (1.0, 0.0), "sideways": (0.0, -0.5)}[direction]
    return build_run(load_config(G1, [f"disturbance.pulse_mps2=[{A * u[0]!r}, {A * u[1]!r}]",
                                      "disturbance.pulse_start_s=0.05", "disturbance.pulse_duration_s=0.1",
                                      "simulation.duration_s=0.8", *overrides]))


@pytest.mark.parametrize("direction", ["forward", "sideways"])
def test_workspace_plans_equal_the_old_route_on_a_pushed_run(direction):
    """Every tenth stepping QP of a pushed run, solved again by solve_step in world frame: the same CoP, landing
    and slack to TOL_M."""
    run = _pushed_run(direction)
    ctrl = run.controller
    qp, calls = ctrl._step_qp, []
    inner = qp.solve

    def solve(*args, **kwargs):
        plan = inner(*args, **kwargs)
        assert kwargs == {"landing_fixed_m": None}  # the LIPM engine's default policy never fixes the landing
        calls.append((args, plan))
        return plan

    qp.solve = solve
    _, m = run.simulate()
    assert not m["fell"] and len(m["steps"]["taken"]) == 1
    # the 0.3 s swing at 1 kHz, one QP per period but the one that reads the touchdown window (it applies the last
    # plan: fri_mpc/controllers/mpc.py, _prepare_touchdown)
    assert len(calls) == 299
    for (ttd, q0, cop_prev, ankle, sole_rel, landed_rel, region_rel, _), plan in calls[::10]:
        ref = solve_step(qp.omega, qp.first_period_s, ttd, q0, cop_prev, ankle, sole_rel.transformed(ankle),
                         landed_rel, region_rel.transformed(ankle))
        assert plan.status == ref.status == "optimal"
        np.testing.assert_allclose(plan.cop_m, ref.cop_m, atol=TOL_M, rtol=0)
        np.testing.assert_allclose(plan.landing_m, ref.landing_m, atol=TOL_M, rtol=0)
        assert abs(plan.slack_m - ref.slack_m) <= TOL_M
        np.testing.assert_allclose(plan.cops_m, ref.cops_m, atol=TOL_M, rtol=0)  # the whole plan, for a miss


@pytest.mark.parametrize("landing", [(0.4, -0.06), (0.3, -0.06), (0.0, -0.35), (0.2, -0.2), (-0.3, -0.1)])
def test_the_hull_reserve_without_an_lp_is_the_lp_reserve(landing):
    """The double-support hull of the G1's soles: the floor is a lower bound of the LP's inradius, and the reserve
    polygon_table gives is min(r, inradius / 2) with the LP's inradius (to 1e-9 m, HiGHS's tolerance), for a
    reserve the floor settles (0.015 m, the default) and for one it does not (0.05 m: the LP decides)."""
    hull = SupportPolygon.hull_of([G1_SOLE, mirrored(G1_SOLE).transformed(landing)])
    A, b = padded_halfplanes(hull, 8)
    real = np.any(A != 0, axis=1)
    r_lp = halfplane_inradius(A, b)
    floor = inradius_floor(A[real], b[real])
    assert 0.03 - 1e-12 <= floor <= r_lp + 1e-12  # the hull holds the 0.06 m wide sole: inradius >= 0.03 m
    for wanted in (0.015, 0.05):
        reserve = polygon_table(A[None], b[None], wanted)[0][0]
        assert reserve == pytest.approx(min(wanted, RESERVE_INRADIUS_FRACTION * r_lp), abs=1e-9)
    assert polygon_table(A[None], b[None], 0.015)[0][0] == 0.015  # settled by the floor: exactly the reserve


def test_inradius_floor_is_a_lower_bound_on_random_polygons():
    """Hulls of random points: floor <= LP inradius, and on a box the floor is the half width (its centre)."""
    rng = np.random.default_rng(7)
    for _ in range(40):
        pts = rng.uniform(-0.2, 0.2, (8, 2))
        poly = SupportPolygon.from_vertices(pts[ConvexHull(pts).vertices])
        A, b = padded_halfplanes(poly, 8)
        real = np.any(A != 0, axis=1)
        assert inradius_floor(A[real], b[real]) <= halfplane_inradius(A, b) + 1e-9
    A, b = padded_halfplanes(nao_sole("left"), 4)
    assert inradius_floor(A, b) == pytest.approx(0.044, abs=1e-12)  # (0.050 + 0.038) / 2


def test_polygons_over_is_polygon_at_at_every_time():
    """After a step command the block read with one sorted search holds the same polygon objects as one query per
    time, on and off the phase boundaries."""
    run = _pushed_run("forward")
    st = run.support
    st.command_step(0.05, Footstep((0.3, -0.1), 0.35))
    times = np.concatenate([np.arange(0, 1200) * 1e-3, [0.35 - 1e-10, 0.35 + 1e-10, -0.1]])
    assert all(p is st.polygon_at(float(t)) for p, t in zip(st.polygons_over(times), times))


def test_the_window_after_a_touchdown_is_a_fresh_window():
    """A window that sampled the stance phase, told the schedule changed, equals a window built after the change,
    field by field, bit for bit (the same reference samples, the same polygons and reserves)."""
    run = _pushed_run("forward")
    ctrl, st = run.controller, run.support
    w0 = ctrl.window
    st.reset()

    def window():
        return HorizonWindow(w0.reference, st, w0.omega, w0.N, w0.T, w0.dt, w0.rows, w0._reserve,
                             first_period_s=w0.T0)

    old = window()
    old.at(0.04)  # the block before lift-off
    st.command_step(0.05, Footstep((0.32, -0.08), 0.35))
    old.invalidate()
    for t in (0.35, 0.351, 0.4):
        a, b = old.at(t), window().at(t)
        for field in ("fri_ref_m", "dcm_ref_m", "poly_A", "poly_b", "reserve_m", "poly_b_used", "padded"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
        assert a.current_polygon is b.current_polygon or np.array_equal(a.current_polygon.vertices_m,
                                                                      b.current_polygon.vertices_m)


def test_a_stepping_solve_that_misses_the_deadline_applies_the_last_plan():
    """Deadline enforced (0.5 s long, so that the machine's load makes no other miss); one swing step gets no time
    at all (its deadline already passed): it solves nothing, applies the last plan's CoP at its time and keeps the
    landing, and is the one miss of the run in both counters."""
    run = _pushed_run("forward", 0.85, "controller.enforce_deadline=true", "controller.deadline_s=0.5")
    ctrl = run.controller
    inner, seen = ctrl.step, {}

    def step(meas):
        swing_k = None if ctrl._touchdown_s is None else round((meas.time_s - (ctrl._touchdown_s - 0.3)) / 1e-3)
        if swing_k != 100:
            return inner(meas)
        t_plan, last = ctrl._step_plan
        before = (ctrl.deadline_misses, ctrl.step_qp_deadline_misses, ctrl.step_qp_solves)
        keep, ctrl._deadline_ns = ctrl._deadline_ns, -10**12  # the deadline is long gone when the step starts
        try:
            out = inner(meas)
        finally:
            ctrl._deadline_ns = keep
        seen.update(before=before, after=(ctrl.deadline_misses, ctrl.step_qp_deadline_misses, ctrl.step_qp_solves),
                    expected=last.cop_after(meas.time_s - t_plan), cop=ctrl._cop_prev.copy(),
                    footstep=out.footstep, landing=last.landing_m)
        return out

    ctrl.step = step
    _, m = run.simulate()
    b, a = seen["before"], seen["after"]
    assert a[0] == b[0] + 1 and a[1] == b[1] + 1 and a[2] == b[2]  # one miss each, no solve
    sole = run.support.stance(0.1)[1]
    ankle = run.support.stance(0.1)[0]
    np.testing.assert_allclose(seen["cop"], ankle + sole.project(seen["expected"] - ankle), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(seen["footstep"].landing_m, seen["landing"])
    assert m["mpc"]["stepping_qp"]["deadline_misses"] == 1 and m["mpc"]["deadline_misses"] == 1
    assert not m["fell"]


def test_a_microsecond_deadline_makes_every_swing_step_a_counted_miss():
    """controller.deadline_s = 1 us (any solve takes longer): all 300 steps of the 0.3 s swing are stepping-QP
    misses, none counted as a solver failure or an overrun."""
    run = _pushed_run("forward", 0.85, "controller.enforce_deadline=true", "controller.deadline_s=1e-6")
    _, m = run.simulate()
    qp = m["mpc"]["stepping_qp"]
    assert len(m["steps"]["taken"]) == 1
    assert qp["deadline_misses"] == 300 and qp["failures"] == 0 and qp["deadline_overruns"] == 0
    assert m["mpc"]["deadline_misses"] >= 300


@pytest.mark.parametrize("direction", ["forward", "sideways"])
def test_the_touchdown_step_is_prepared_in_the_swing_and_solves_the_same_qp(direction):
    """The landing stays fixed over the swing's last LANDING_COMMIT_S; the touchdown step then meets no new polygon
    window (the QP's G version is the one the warm-ups left) and its plan is the optimum a cold solver finds for the
    same inputs: one strictly convex QP, both DAQP answers at its primal tolerance (1e-6 m on rows in metres), so the
    CoPs agree to 1e-5 m (the observed gap is below 1e-12 m)."""
    from fri_mpc.controllers.mpc import LANDING_COMMIT_S
    from fri_mpc.mpc.solver import MPCSolver

    run = _pushed_run(direction)
    ctrl = run.controller
    inner_step, inner_solve = ctrl.step, ctrl.solver.solve_step
    seen, landings = {}, []

    def solve_step(*args):
        seen["args"] = args
        return inner_solve(*args)

    def step(meas):
        td = ctrl._touchdown_s
        if td is not None and meas.time_s >= td - 1e-9:
            version = ctrl.solver.qp.G_version
            out = inner_step(meas)
            seen.update(version=(version, ctrl.solver.qp.G_version), plan=ctrl.plan, t=meas.time_s,
                        td_args=seen["args"])
            return out
        out = inner_step(meas)
        if td is not None and td - meas.time_s <= LANDING_COMMIT_S + 1e-9 + 0.01:
            landings.append((td - meas.time_s, out.footstep.landing_m))
        return out

    ctrl.step, ctrl.solver.solve_step = step, solve_step
    _, m = run.simulate()
    assert not m["fell"]
    committed = [f for dt, f in landings if dt <= LANDING_COMMIT_S + 1e-9]
    assert len(committed) == round(LANDING_COMMIT_S / 1e-3) and len({tuple(f) for f in committed}) == 1
    before, after = seen["version"]
    assert before == after  # the window (and DAQP's rows) of the touchdown step were set up in the swing
    cold = MPCSolver(ctrl.problem, "daqp", "auto", 0.0, False)
    t, com, vel, dhat, cop_prev, window = seen["td_args"][:6]
    assert t == seen["t"]
    ref = cold.solve_step(t, com, vel, dhat, cop_prev, window)
    assert ref.ok and seen["plan"].ok
    np.testing.assert_allclose(seen["plan"].cops_m, ref.cops_m, atol=1e-5, rtol=0)


def test_a_time_limited_cold_start_on_the_hull_goes_on_from_call_to_call():
    """The touchdown QP after a forward step (the hull's 80 diagonal candidate rows), solved cold with a 50 us time
    limit (DAQP's smallest) call after call, as the swing's warm-ups do: every call adds rows or iterates from where
    the last stopped, so it ends within a few dozen calls, at the optimum of an unlimited cold solve (1e-5 m, as
    above)."""
    from fri_mpc.mpc.solver import MPCSolver

    run = _pushed_run("forward")
    ctrl = run.controller
    inner_step, inner_solve, seen = ctrl.step, ctrl.solver.solve_step, {}

    def solve_step(*args):
        seen["args"] = args
        return inner_solve(*args)

    def step(meas):
        td = ctrl._touchdown_s
        out = inner_step(meas)
        if td is not None and meas.time_s >= td - 1e-9:
            seen["td_args"] = seen["args"]
        return out

    ctrl.step, ctrl.solver.solve_step = step, solve_step
    run.simulate()
    args = seen["td_args"][:6]
    ref = MPCSolver(ctrl.problem, "daqp", "auto", 0.0, False).solve_step(*args)
    limited = MPCSolver(ctrl.problem, "daqp", "auto", 1e-6, False)
    assert limited.backend.general_polygon_rows == 0
    for calls in range(1, 101):
        plan = limited.solve_step(*args)
        if plan.ok:
            break
        assert plan.status == "time_limit"
    assert plan.ok and limited.backend.general_polygon_rows == 80 and calls <= 100
    np.testing.assert_allclose(plan.cops_m, ref.cops_m, atol=1e-5, rtol=0)
