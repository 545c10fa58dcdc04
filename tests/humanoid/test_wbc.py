"""The whole-body QP's building blocks against independent routes."""

from __future__ import annotations

import mujoco
import numpy as np

from fri_mpc.config.settings import HumanoidSettings
from fri_mpc.disturbance import Disturbance
from fri_mpc.plants.humanoid import HumanoidPlant
from fri_mpc.wbc.contacts import pyramid_edges


def test_pyramid_edges_are_inside_the_cone():
    """Every nonnegative combination of the edges has f_z >= 0 and |f_x| + |f_y| <= mu f_z."""
    G = pyramid_edges(0.7)
    beta = np.random.default_rng(0).uniform(0, 1, size=(1000, 4))
    f = beta @ G.T
    assert np.all(f[:, 2] >= 0)
    assert np.all(np.abs(f[:, 0]) + np.abs(f[:, 1]) <= 0.7 * f[:, 2] + 1e-12)


def test_force_map_equals_point_jacobians():
    """B (from the feet's 6-D Jacobians and the wrench of each edge) is sum_i J_i^T G, J_i from mj_jac at the point."""
    plant = HumanoidPlant(HumanoidSettings(settle_s=0.05), Disturbance(), 0.001)
    qp, m, d = plant.qp, plant.robot.model, plant.data
    d.qpos[7:] += np.random.default_rng(1).normal(0, 0.05, m.nq - 7)  # a generic configuration
    mujoco.mj_forward(m, d)
    qp.update(d, np.zeros(2))
    jac = np.zeros((3, m.nv))
    for p in range(qp.n_points):
        foot = plant.robot.foot_bodies[p // qp.k]
        mujoco.mj_jac(m, d, jac, None, qp.points_w[p], foot)
        np.testing.assert_allclose(qp.B[:, 4 * p : 4 * p + 4], jac.T @ qp.G, atol=1e-12)


def test_kkt_and_daqp_agree():
    """Where the KKT answer is feasible it is DAQP's optimum too (the inequalities are inactive)."""
    plant = HumanoidPlant(HumanoidSettings(settle_s=0.05), Disturbance(), 0.001)
    qp = plant.qp
    qp.update(plant.data, np.array([0.01, 0.0]))
    assert qp._solve_kkt()
    z_kkt = qp.z.copy()
    assert qp._solve_daqp()
    # same optimum: the QP is strictly convex; DAQP stops at its own tolerances
    np.testing.assert_allclose(qp.z, z_kkt, atol=1e-5 * max(1.0, np.abs(z_kkt).max()))


def test_root_orientation_rows_equal_mujoco_jacobians():
    """The pelvis task's shortcut (Jacobian R on the free joint's angular dofs, Jdot qd = 0) is MuJoCo's."""
    from fri_mpc.wbc.tasks import OrientationTask

    plant = HumanoidPlant(HumanoidSettings(settle_s=0.0), Disturbance(), 0.001)
    m, d, b = plant.robot.model, plant.data, plant.robot.root_body
    rng = np.random.default_rng(2)
    d.qpos[3:7] = rng.normal(size=4) / 2 + np.array([1, 0, 0, 0])
    d.qpos[3:7] /= np.linalg.norm(d.qpos[3:7])
    d.qvel[:] = rng.normal(0, 1, m.nv)
    mujoco.mj_forward(m, d)
    task = OrientationTask(m, b, 4.0, (100.0, 20.0), 0, np.array([1.0, 0, 0, 0]))
    assert task.is_root
    T, t = np.zeros((3, m.nv)), np.zeros(3)
    task.fill(T, t, d)
    jr, jd = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacBody(m, d, None, jr, b)
    mujoco.mj_jacDot(m, d, None, jd, d.xpos[b], b)
    np.testing.assert_allclose(T, 2.0 * jr, atol=1e-12)
    task.is_root = False  # the general route, from MuJoCo's Jacobians
    T2, t2 = np.zeros((3, m.nv)), np.zeros(3)
    task.fill(T2, t2, d)
    np.testing.assert_allclose(t, t2, atol=1e-9)


def test_hessian_is_the_tasks_gram_matrix_plus_the_diagonal():
    """H, built from its moving blocks only, equals T^T T plus the regularisation and posture diagonal."""
    s = HumanoidSettings(settle_s=0.0)
    plant = HumanoidPlant(s, Disturbance(), 0.001)
    qp, m, d = plant.qp, plant.robot.model, plant.data
    rng = np.random.default_rng(3)
    d.qpos[3:7] = np.array([1.0, 0.05, -0.03, 0.02]) / np.linalg.norm([1.0, 0.05, -0.03, 0.02])  # a tilted pelvis
    d.qpos[7:] += rng.normal(0, 0.05, m.nq - 7)
    d.qvel[:] = rng.normal(0, 0.5, m.nv)
    mujoco.mj_forward(m, d)
    qp.update(d, np.array([0.02, -0.01]))
    nb = qp.n_beta
    diag = np.full(qp.n, s.regularisation_qdd)
    diag[:nb] = s.regularisation_force
    legs = np.array([("hip" in n or "knee" in n or "ankle" in n) for n in plant.robot.hinge_names])
    diag[nb + 6 :] += np.where(legs, s.posture_weight_legs, s.posture_weight_upper)
    np.testing.assert_allclose(qp.H, qp.T.T @ qp.T + np.diag(diag), rtol=1e-12, atol=1e-9)


def test_kkt_with_daqps_active_set_is_daqps_optimum():
    """Under a push that binds beta >= 0, the KKT system with DAQP's active set held gives DAQP's answer.

    The QP is strictly convex, so the KKT point of the whole QP is unique:
    DAQP's answer (an active set, multipliers of the right sign) and the KKT
    system solved with that set as equalities must agree to DAQP's
    tolerances; the multipliers the KKT check reads must have the signs
    DAQP's own have (H z + f + A^T lam = 0).
    """
    from fri_mpc.disturbance import Push

    from .conftest import dcm_drive

    push = Push.from_force(80.0, 0.0, 0.05, 0.1, 33.34)
    plant = HumanoidPlant(HumanoidSettings(settle_s=0.05), Disturbance(pushes=(push,)), 0.001)
    qp = plant.qp
    seen = []

    def check(k, out):
        if len(seen) >= 5:
            return
        if not qp._binding or qp._active is None:
            return
        # this step's QP again, through DAQP (its answer and active set), then through the KKT system
        assert qp._solve_daqp()
        if not qp._binding:
            return
        z_daqp = qp.z.copy()
        assert qp._solve_kkt()
        np.testing.assert_allclose(qp.z, z_daqp, atol=1e-5 * max(1.0, np.abs(z_daqp).max()))
        seen.append(len(qp._active[0]) + len(qp._active[1]) + len(qp._active[2]))

    dcm_drive(plant, 150, check)
    assert len(seen) == 5 and min(seen) > 0  # an inequality bound in each compared step
    assert qp.kkt_active_solves > 0


def test_kkt_refuses_an_active_set_with_a_wrong_signed_multiplier():
    """Standing, every beta of the KKT optimum is positive: holding one at 0 as if active needs a multiplier of the
    wrong sign (the cost would fall if it rose), so the KKT route refuses it and DAQP would decide."""
    plant = HumanoidPlant(HumanoidSettings(settle_s=0.05), Disturbance(), 0.001)
    qp = plant.qp
    qp.update(plant.data, np.zeros(2))
    assert qp._solve_kkt()
    i = int(np.argmax(qp.z[: qp.n_beta]))
    assert qp.z[i] > 1.0  # a loaded edge
    none = np.zeros(0, dtype=np.intp)
    qp._binding, qp._active = True, (np.array([i]), none, none)
    assert not qp._solve_kkt()
