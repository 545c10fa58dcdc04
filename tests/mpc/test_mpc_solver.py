"""The MPC solver: arguments of the wrong shape are refused by name; the equilibrium plan is the origin."""

from __future__ import annotations

import numpy as np
import pytest
from mpc_helpers import controller

from fri_mpc.errors import ParameterError
from fri_mpc.mpc.window import HorizonWindow
from fri_mpc.support import nao_double_support


def _solver_and_window(horizon=20):
    ctrl = controller("mpc_ude", nao_double_support(), horizon=horizon)
    return ctrl, ctrl.solver, ctrl.window.at(0.0)


@pytest.mark.parametrize(
    "arg,value",
    [("x0", np.zeros(3)), ("dhat", np.zeros(3)), ("cop_prev", np.zeros((2, 1)))],
)
def test_a_wrong_shape_is_refused_naming_the_argument(arg, value):
    _, solver, window = _solver_and_window()
    args = {"x0": np.zeros(4), "dhat": np.zeros(2), "cop_prev": np.zeros(2)}
    args[arg] = value
    with pytest.raises(ParameterError, match=rf"^{arg} = "):
        solver.solve(0.0, args["x0"], args["dhat"], args["cop_prev"], window)


def test_a_window_for_another_horizon_is_refused():
    ctrl, solver, _ = _solver_and_window(horizon=20)
    other = HorizonWindow(ctrl.context.reference, ctrl.context.support, ctrl.model.omega, 30, 0.01, 1e-3, 8, 0.015)
    with pytest.raises(ParameterError, match=r"^window = .*30 samples.*horizon, 20 samples"):
        solver.solve(0.0, np.zeros(4), np.zeros(2), np.zeros(2), other.at(0.0))


def test_at_equilibrium_the_plan_is_the_origin():
    """At rest at the origin with a zero reference and no disturbance every cost term vanishes at p = 0.

    (The paper's reference from rest starts at the origin with zero FRI; C1 = -C2 makes its
    first samples' FRI ramp tiny, so the plan is within that of the origin.) The unconstrained
    minimiser is then inside the double-support hull: the fast path answers.
    """
    ctrl, solver, window = _solver_and_window()
    plan = solver.solve(0.0, np.zeros(4), np.zeros(2), np.zeros(2), window)
    assert plan.ok and plan.fast_path and plan.cops_m.shape == (20, 2)
    ramp = np.max(np.abs(window.fri_ref_m))  # the reference's own FRI over the horizon
    assert np.max(np.abs(plan.cops_m)) <= 2 * ramp + 1e-9
