"""DAQP's interface constants (fri_mpc.daqp_codes) against DAQP itself."""

import daqp
import numpy as np

from fri_mpc.daqp_codes import DAQP_INF, SENSE_EQUALITY, exit_status


def _solve(H, f, A, bu, bl, sense):
    x, _, exitflag, info = daqp.solve(H, f, A, bu, bl, sense)
    return x, exitflag, info


def test_an_infeasible_qp_is_reported_infeasible_and_an_unknown_flag_is_an_error():
    """x <= -1 and x >= 1 together (one general row twice) cannot hold: DAQP's flag maps to "infeasible"."""
    H, f = np.eye(1), np.zeros(1)
    A = np.array([[1.0], [1.0]])
    _, flag, _ = _solve(H, f, A, np.array([-1.0, DAQP_INF]), np.array([-DAQP_INF, 1.0]), np.zeros(2, dtype=np.int32))
    assert exit_status(flag) == "infeasible"
    assert exit_status(99) == "error"


def test_infinite_bounds_are_no_bounds_and_the_equality_sense_holds_its_row():
    """min (x - 1)^2 + (y - 2)^2: with +-DAQP_INF on both rows the optimum is the unconstrained (1, 2); with the
    equality sense on the row x + y = 1 (bu = bl = 1) it is the projection of (1, 2) onto that line, (0, 1), and the
    row is active (nonzero multiplier: 2 (x - 1) + lam = 0 at x = 0 gives lam = 2)."""
    H, f = 2 * np.eye(2), np.array([-2.0, -4.0])
    A = np.array([[1.0, 1.0]])
    x, flag, _ = _solve(H, f, A, np.array([DAQP_INF]), np.array([-DAQP_INF]), np.zeros(1, dtype=np.int32))
    assert exit_status(flag) == "optimal"
    np.testing.assert_allclose(x, [1.0, 2.0], atol=1e-12)
    x, flag, info = _solve(H, f, A, np.array([1.0]), np.array([1.0]), np.array([SENSE_EQUALITY], dtype=np.int32))
    assert exit_status(flag) == "optimal"
    np.testing.assert_allclose(x, [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(np.abs(info["lam"]), [2.0], atol=1e-12)
