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
