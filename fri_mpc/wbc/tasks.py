"""Tasks of the whole-body QP: each a weighted residual ``sqrt(w) (a z - b)`` with its own gains.

The QP's unknowns are ``z = [beta, qdd]`` (contact-force coefficients in the
pyramid basis, :mod:`fri_mpc.wbc.contacts`, then the joint accelerations).
A task fills rows of the formulation's task matrix ``T`` and vector ``t`` in
place; the cost is ``|T z - t|^2`` plus the constant diagonal terms
(posture, regularisation). Units of each residual are in the class
docstring; the weight's unit is its inverse square.

How the LIPM's CoP demand ``p`` is realised (docs/humanoid.md, "The
whole-body controller"): **directly on the contact forces**. Two residuals,
both linear in ``beta``:

- :class:`CoPTask`: ``sum_i (c_i - p) f_z,i / (m g)``, [m], the ground CoP
  of the contact forces minus ``p``, scaled by the weight over the total
  normal force (exact at ``sum f_z = m g``);
- :class:`CoMForceTask`: ``sum_i f_i / m - a_des``, [m/s^2], with
  ``a_des = (w2 (x - p), kp (z0 - z) - kd zd + g)``: the horizontal
  contact force the LIPM's pendulum would feel with its CoP at ``p`` (its
  CoM acceleration, since ``m xdd = sum f_xy`` plus the unknown push) and
  the CoM height PD.

Together the two make the contact wrench the LIPM's: its CoP at ``p`` and
no moment about the CoM. A large CoP weight keeps the measured CoP on the
demand (what the ankle-torque controllers command) at the price of
centroidal angular momentum when the body's inertia cannot follow; the CoM
force weight keeps ``xdd = w2 (x - p)`` (what the controllers' model
predicts) at the price of the CoP. The orientation tasks hold the pelvis and
torso upright (they fight the angular momentum a push injects), the posture
task returns the limbs to the standing angles (lower weights on the legs,
which must move the CoM), the regularisation makes the QP strictly convex.
"""

from __future__ import annotations

import mujoco
import numpy as np


class CoPTask:
    """Ground CoP of the contact forces minus the demand, [m] (2 rows: x, y)."""

    rows = 2

    def __init__(self, weight: float, mass_kg: float, gravity_mps2: float) -> None:
        self.scale = np.sqrt(weight) / (mass_kg * gravity_mps2)

    def fill_rows(self, rows: np.ndarray, points_xy: np.ndarray, cop_demand_m: np.ndarray) -> None:
        """The task's rows into ``rows`` (2, n_points, edges), a view of the task matrix's beta columns;
        ``points_xy``: the contact points' world x, y, shape (n_points, 2). Its target is 0 (the caller keeps it so)."""
        np.subtract(points_xy.T[:, :, None], cop_demand_m[:, None, None], out=rows)  # every edge alike
        rows *= self.scale


class CoMForceTask:
    """Contact force over the mass minus the demanded CoM acceleration (plus g in z), [m/s^2] (3 rows)."""

    rows = 3

    def __init__(self, weight_xy: float, weight_z: float, edges_sum: np.ndarray, mass_kg: float,
                 gravity_mps2: float, height_gains: tuple[float, float]) -> None:
        """``edges_sum``: (3, n_beta), the total contact force per unit beta (the stacked edge matrices)."""
        self.scale = np.sqrt(np.array([weight_xy, weight_xy, weight_z]))
        self.rows_const = edges_sum * (self.scale[:, None] / mass_kg)
        self.g = gravity_mps2
        self.kp, self.kd = height_gains

    def target(self, t: np.ndarray, omega2: float, com_m: np.ndarray, com_vel_mps: np.ndarray,
               cop_demand_m: np.ndarray, height_m: float) -> None:
        """The right-hand side into ``t``; the rows are constant, :attr:`rows_const` (the caller fills them once)."""
        t[0] = omega2 * (com_m[0] - cop_demand_m[0])
        t[1] = omega2 * (com_m[1] - cop_demand_m[1])
        t[2] = self.kp * (height_m - com_m[2]) - self.kd * com_vel_mps[2] + self.g
        t *= self.scale


class OrientationTask:
    """Angular acceleration of a body minus a PD towards its upright orientation, [rad/s^2] (3 rows)."""

    rows = 3

    def __init__(self, model: mujoco.MjModel, body: int, weight: float, gains: tuple[float, float], n_beta: int,
                 reference_quat: np.ndarray) -> None:
        self.model, self.body = model, int(body)
        self.scale = float(np.sqrt(weight))
        self.kp, self.kd = gains
        self.n_beta = n_beta
        self.ref = np.array(reference_quat, dtype=float)
        self.jacr = np.zeros((3, model.nv))
        self.jacr_dot = np.zeros((3, model.nv))
        self._err = np.zeros(3)
        self._w_kd = np.zeros(3)
        self._views = None  # (data, R, quat, root angular velocity) of the MjData last filled from
        #: the root of a floating base: its angular velocity is R qd[3:6] (MuJoCo's free joint turns in the body
        #: frame), so its Jacobian is R on those dofs and Jdot qd = R [w]x w = 0; no mj_jacBody / mj_jacDot needed
        self.is_root = int(model.jnt_type[model.body_jntadr[body]]) == int(mujoco.mjtJoint.mjJNT_FREE)

    def fill(self, T: np.ndarray, t: np.ndarray, data: mujoco.MjData) -> None:
        m, b = self.model, self.body
        views = self._views
        if views is None or views[0] is not data:  # MjData's arrays are views of its memory: made once
            views = self._views = (data, data.xmat[b].reshape(3, 3), data.xquat[b], data.qvel[3:6])
        _, R, quat, w_root = views
        err = self._err
        mujoco.mju_subQuat(err, self.ref, quat)  # body frame: rotate by err to reach ref
        nb = self.n_beta
        if self.is_root:
            # omega = R qd[3:6]: t = s R (kp err - kd qd[3:6]), all in the body frame first
            err *= self.kp
            np.multiply(w_root, self.kd, out=self._w_kd)
            err -= self._w_kd
            err *= self.scale
            np.matmul(R, err, out=t)
            np.multiply(R, self.scale, out=T[:, nb + 3 : nb + 6])  # the other columns stay zero
            return
        mujoco.mj_jacBody(m, data, None, self.jacr, b)
        mujoco.mj_jacDot(m, data, None, self.jacr_dot, data.xpos[b], b)
        # t = s (kp R err - kd J qd - Jdot qd) = s (kp R err - (kd J + Jdot) qd)
        jd = self.jacr_dot
        jd += self.kd * self.jacr
        np.matmul(R, err, out=t)
        t *= self.kp
        t -= jd @ data.qvel
        t *= self.scale
        np.multiply(self.jacr, self.scale, out=T[:, nb:])  # no beta part: T's zeros there stay


class PostureTask:
    """Hinge accelerations minus a PD towards the standing angles, [rad/s^2]: constant diagonal weights."""

    def __init__(self, weights: np.ndarray, gains: tuple[float, float], qpos_ref: np.ndarray) -> None:
        self.weights = np.asarray(weights, dtype=float)
        self.kp, self.kd = gains
        self.q_ref = np.asarray(qpos_ref, dtype=float)

    def target(self, hinge_q: np.ndarray, hinge_qd: np.ndarray) -> np.ndarray:
        return self.kp * (self.q_ref - hinge_q) - self.kd * hinge_qd


class SwingFootTask:
    """Spatial acceleration of the swing foot's frame minus a PD around its reference with feed-forward, [m/s^2]
    and [rad/s^2] (6 rows: linear, then angular, world frame); zero rows while no foot swings.

    ``a = a_ref + kp (p_ref - p) + kd (v_ref - v)`` for the frame's origin and
    ``alpha = alpha_ref + kp e + kd (w_ref - w)`` for its orientation, ``e``
    the rotation vector from the foot to the reference (roll and pitch zero:
    a flat sole; the yaw of :class:`~fri_mpc.wbc.gait.SwingProfile`). The
    foot's 6-D Jacobian ``J`` and ``Jdot qd`` are the formulation's own.
    """

    rows = 6

    def __init__(self, weight: float, gains: tuple[float, float], n_beta: int) -> None:
        self.scale = float(np.sqrt(weight))
        self.kp, self.kd = gains
        self.n_beta = n_beta
        self._quat = np.zeros(4)
        self._ref_quat = np.zeros(4)
        self._err = np.zeros(3)
        self._v = np.zeros(6)
        self.active = False

    def clear(self, T: np.ndarray, t: np.ndarray) -> None:
        if self.active:
            T[:] = 0.0
            t[:] = 0.0
            self.active = False

    def fill(self, T: np.ndarray, t: np.ndarray, J6: np.ndarray, Jdot_qd: np.ndarray, qd: np.ndarray,
             pos_m: np.ndarray, xmat: np.ndarray, reference) -> None:
        """``reference``: ``(foot, position, velocity, acceleration, yaw, yaw rate, yaw acceleration)`` of the gait."""
        _, p_ref, v_ref, a_ref, yaw, wz, az = reference
        kp, kd, s = self.kp, self.kd, self.scale
        np.matmul(J6, qd, out=self._v)
        t[:3] = a_ref + kp * (p_ref - pos_m) + kd * (v_ref - self._v[:3])
        self._ref_quat[:] = (np.cos(0.5 * yaw), 0.0, 0.0, np.sin(0.5 * yaw))
        mujoco.mju_mat2Quat(self._quat, xmat)
        mujoco.mju_subQuat(self._err, self._ref_quat, self._quat)  # in the foot frame
        R = xmat.reshape(3, 3)
        t[3:] = kp * (R @ self._err) + kd * (np.array([0.0, 0.0, wz]) - self._v[3:])
        t[5] += az
        t -= Jdot_qd
        t *= s
        np.multiply(J6, s, out=T[:, self.n_beta :])
        self.active = True
