"""The stepping QP's persistent DAQP workspace (fri_mpc/mpc/stepping_workspace.py) against its per-step assembly.

The independent route is fri_mpc/mpc/stepping.py's solve_step: the same QP assembled afresh in world frame and
solved through qpsolvers. Both are strictly convex QPs with one optimum, so the answers must agree to the
solvers' tolerances, over a swing (every shape) and from states on both sides of the sole.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fri_mpc.mpc.stepping import STEP_QP_PERIOD_S, solve_step
from fri_mpc.mpc.stepping_workspace import SteppingQP, samples_before_touchdown
from fri_mpc.stepping.bounds import koolen_distance_m
from fri_mpc.stepping.region import ReachableRegion, mirrored
from fri_mpc.support import SupportPolygon, nao_sole

G1_W = math.sqrt(9.81 / 0.673)
NAO_W = math.sqrt(9.81 / 0.32)
FIRST_S = 0.005
TOL_M = 2e-5  # DAQP and the qpsolvers route stop at their own primal tolerances (1e-6 on a cost scaled 1e2-1e8)


def _compare(omega, sole_rel, region_rel, ankle, q0, cop_prev, ttd):
    qp = SteppingQP(omega, FIRST_S)
    ws = qp.solve(ttd, q0, cop_prev, ankle, sole_rel, mirrored(sole_rel), region_rel)
    ref = solve_step(omega, FIRST_S, ttd, q0, cop_prev, ankle, sole_rel.transformed(ankle), mirrored(sole_rel),
                     region_rel.transformed(ankle))
    assert ws.status == ref.status == "optimal"
    np.testing.assert_allclose(ws.cop_m, ref.cop_m, atol=TOL_M, rtol=0)
    np.testing.assert_allclose(ws.landing_m, ref.landing_m, atol=TOL_M, rtol=0)
    assert abs(ws.slack_m - ref.slack_m) <= TOL_M
    return ws


@pytest.mark.parametrize("ttd", [0.3, 0.2975, 0.21, 0.1, 0.02, 0.005])
def test_workspace_matches_the_assembled_qp_over_a_g1_swing(ttd):
    """G1 sole and 0.4 m reach, q_0 at 0.9 d_1 forward (Koolen), the stance ankle away from the origin."""
    sole = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03))
    region = ReachableRegion(0.4, 0.06, 0.4).polygon("right")
    ankle = np.array([0.3, -0.1])
    q0 = ankle + np.array([0.9 * koolen_distance_m(0.12, 0.4, G1_W, 0.3, 1), 0.02])
    ws = _compare(G1_W, sole, region, ankle, q0, np.array([0.31, -0.1]), ttd)
    assert ws.landing_m[0] > ankle[0] + 0.1  # a forward push: the foot lands ahead


@pytest.mark.parametrize("q_rel", [(0.15, -0.12), (-0.1, -0.2), (0.05, 0.1), (0.3, 0.0)])
def test_workspace_matches_the_assembled_qp_on_the_nao(q_rel):
    """NAO left sole, right foot to step (0.19 m reach, 0.09-0.19 m to the side), capture points all around."""
    sole = nao_sole("left")
    region = ReachableRegion(0.19, 0.09, 0.19).polygon("right")
    _compare(NAO_W, sole, region, np.zeros(2), np.array(q_rel), np.array([0.01, 0.0]), 0.2)


def test_shapes_are_built_once_before_the_swing():
    """A 0.3 s swing at T = 1 ms: the count of samples before touchdown goes from ceil((0.3 - 0.005) / 0.02) + 1 = 16
    down to 1; prepare() builds those 16 shapes and two whole swings then set nothing up."""
    sole = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03))
    region = ReachableRegion(0.4, 0.06, 0.4).polygon("right")
    qp = SteppingQP(G1_W, FIRST_S)
    qp.prepare(0.3, sole, mirrored(sole), region)
    n = math.ceil((0.3 - FIRST_S) / STEP_QP_PERIOD_S) + 1
    assert qp.setups == n == 16
    counts = set()
    for _ in range(2):
        for k in range(300):
            ttd = 0.3 - k * 0.001
            counts.add(samples_before_touchdown(FIRST_S, ttd))
            # a fresh mirrored sole each call, as the controller's stance query makes: same half-planes, same shape
            plan = qp.solve(ttd, np.array([0.2, 0.0]), np.zeros(2), np.zeros(2), sole, mirrored(sole), region)
            assert plan.status == "optimal"
    assert counts == set(range(1, n + 1))
    assert qp.setups == n
