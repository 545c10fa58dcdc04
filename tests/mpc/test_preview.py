"""Kajita's preview controller: gains against independent derivations, tracking in closed loop."""

from __future__ import annotations

import numpy as np
import pytest
from mpc_helpers import MODEL, StepReference, controller, simulate

from fri_mpc.controllers.preview import cart_table, preview_gains
from fri_mpc.disturbance import Disturbance
from fri_mpc.errors import ParameterError
from fri_mpc.support import SupportPolygon

FREE = SupportPolygon.unbounded()


def test_gains_satisfy_the_riccati_identity():
    """P solves P = At'P At - At'P Bt (R + Bt'P Bt)^-1 Bt'P At + Qt to 1e-9 relative."""
    g = preview_gains(MODEL, 0.005, 200, 1.0, 1e-6, 0.0)
    P, At, Bt, Qt, R = g.riccati, g.At, g.Bt[:, None], g.Qt, g.R
    rhs = At.T @ P @ At - At.T @ P @ Bt @ np.linalg.solve(R + Bt.T @ P @ Bt, Bt.T @ P @ At) + Qt
    assert np.abs(P - rhs).max() <= 1e-9 * np.abs(P).max()
    assert np.max(np.abs(np.linalg.eigvals(g.closed_loop_matrix()))) < 1.0


def test_gains_match_a_batch_least_squares_solution():
    """Gi, Gx and Gp(1..NL) equal the first input of the long finite-horizon LQ problem solved by least squares."""
    T, NL, M, qe, r = 0.01, 40, 400, 1.0, 1e-6
    g = preview_gains(MODEL, T, NL, qe, r, 0.0)
    A, B, C = cart_table(MODEL, T)
    At = np.zeros((4, 4))
    At[0, 0], At[0, 1:], At[1:, 1:] = 1.0, C @ A, A
    Bt = np.concatenate([[C @ B], B])
    It = np.array([1.0, 0.0, 0.0, 0.0])
    # x_k = At^k x0 + sum_{j<k} At^(k-1-j) (Bt du_j - It dr_{j+1}); cost sum_{k=1..M} qe e_k^2 + r du^2
    powers = [np.eye(4)]
    for _ in range(M):
        powers.append(At @ powers[-1])
    Su, Sx, Sr = np.zeros((M, M)), np.zeros((M, 4)), np.zeros((M, M))
    for k in range(1, M + 1):
        Sx[k - 1] = powers[k][0]
        for j in range(k):
            Su[k - 1, j] = powers[k - 1 - j][0] @ Bt
            Sr[k - 1, j] = -(powers[k - 1 - j][0] @ It)  # column j is dr_{j+1}
    # least squares by QR of [sqrt(qe) Su; sqrt(r) I] (the normal equations lose digits)
    Q, Rq = np.linalg.qr(np.vstack([np.sqrt(qe) * Su, np.sqrt(r) * np.eye(M)]))
    L = np.sqrt(qe) * np.linalg.solve(Rq, Q[:M].T)[0]  # du_0 = -L (Sx x0 + Sr dr)
    K_batch = L @ Sx
    preview_batch = L @ Sr  # du_0 = ... - sum_j Gp(j) dr_j
    np.testing.assert_allclose(K_batch, np.concatenate([[g.integral], g.state]), rtol=1e-7)
    np.testing.assert_allclose(preview_batch[:NL], g.preview, rtol=1e-7, atol=1e-9 * abs(g.integral))


@pytest.mark.parametrize("name", ["preview", "preview_ude"])
def test_zmp_step_is_tracked_without_offset(name):
    """A ZMP step of (2, -1) cm is tracked to 1e-6 m (integral action, Kajita 2003), the CoM moving before it."""
    ref = StepReference(1.0, (0.02, -0.01))
    ctrl = controller(name, FREE, reference=ref)
    log = simulate(ctrl, FREE, Disturbance(), 4.0, reference=ref)
    err = log["fri_eq9_m"] - log["reference_fri_m"]
    assert np.abs(err[-500:]).max() <= 1e-6
    com_before = log["com_m"][log["time_s"] == 0.9][0]
    assert np.all(np.sign(com_before) == np.sign([0.02, -0.01])) and np.abs(com_before).min() > 1e-3  # preview


def test_estimate_removes_the_offset_of_a_constant_push():
    """Under a constant push d the preview FRI is off by d/w2 (the planned ZMP is the CoP); preview_ude is not."""
    ref = StepReference(0.5, (0.01, 0.0))
    d = np.array([0.5, -0.3])
    push = Disturbance(constant_mps2=tuple(d))
    offsets = {}
    for name in ("preview", "preview_ude"):
        ctrl = controller(name, FREE, reference=ref)
        log = simulate(ctrl, FREE, push, 4.0, reference=ref)
        offsets[name] = (log["fri_eq9_m"] - log["reference_fri_m"])[-1]
    np.testing.assert_allclose(offsets["preview"], -d / MODEL.omega2, rtol=1e-3)
    assert np.abs(offsets["preview_ude"]).max() <= 1e-6


def test_bad_weight_names_the_key():
    """A non-positive jerk weight raises ParameterError naming controller.preview_jerk_weight."""
    with pytest.raises(ParameterError, match="controller.preview_jerk_weight"):
        preview_gains(MODEL, 0.001, 10, 1.0, 0.0, 0.0)
