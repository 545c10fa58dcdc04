"""The whole-body QP: floating-base dynamics, foot contacts, torque limits and tasks, solved by DAQP.

Unknowns ``z = [beta, qdd]``: the pyramid coefficients of the ``2 k``
contact-point forces (``f_i = G beta_i``, :mod:`fri_mpc.wbc.contacts`) and
the ``nv`` joint accelerations (6 floating-base ones first). With
``B = sum_i J_i^T G`` the map from ``beta`` to generalised forces, ``M`` the
mass matrix and ``h`` MuJoCo's bias forces (Coriolis, gravity):

- **floating-base dynamics** (6 equalities): ``M_b qdd + h_b = B_b beta``;
  the actuated rows give the torques ``tau = M_a qdd + h_a - B_a beta``;
- **held feet** (6 equalities per held foot): ``J_foot qdd + Jdot qd =
  -K_d v_foot``; a foot not held has the row relaxed to ``+-inf``;
- **torque limits** (``na`` two-sided rows): ``|tau| <= effort``;
- **contact forces**: DAQP simple bounds ``0 <= beta`` (``<= 0`` too for a
  point that does not touch).

The cost is that of :mod:`fri_mpc.wbc.tasks`. What never changes is built
once (index maps, the constant diagonal of posture and regularisation, the
bounds' infinities, the pyramid edges); every step fills preallocated
buffers in place with MuJoCo's own functions (``mj_fullM``, ``mj_jac``,
``mj_jacBody``, ``mj_jacDot``) and hands ``H, f, A`` and the bounds to one
persistent ``daqp.Model`` (``update``: its workspace is allocated once, and
the previous active set is the warm start). A failed solve keeps the last
torques (counted in :attr:`WholeBodyQP.failures`).
"""

from __future__ import annotations

import daqp
import mujoco
import numpy as np

from ..humanoid.robot import RobotDescription
from .contacts import ContactState, pyramid_edges
from .tasks import CoMForceTask, CoPTask, OrientationTask, PostureTask

DAQP_INF = 1e30
#: DAQP's constraint sense bits: an equality is ACTIVE | IMMUTABLE
_EQ = 5
EDGES = 4


class WholeBodyQP:
    """One robot's whole-body QP: :meth:`update` from the current ``MjData``, then :meth:`solve`.

    ``settings``: the ``[humanoid]`` settings (read by attribute: weights,
    gains, friction). ``posture_qpos``: the standing ``qpos`` the posture
    task returns to; ``height_m``: the CoM height the height task holds;
    ``omega2``: the LIPM's ``g / Zc`` [1/s^2]; ``mass_kg``: the model mass
    the force tasks divide by (the robot's without a payload).
    """

    def __init__(self, robot: RobotDescription, settings, posture_qpos: np.ndarray, height_m: float,
                 omega2: float, mass_kg: float, gravity_mps2: float) -> None:
        m = robot.model
        self.robot, self.model, self.settings = robot, m, settings
        self.nv = nv = int(m.nv)
        self.na = na = nv - 6
        self.k = k = int(robot.contact_points_m.shape[1])
        self.n_points = 2 * k
        self.n_beta = nb = self.n_points * EDGES
        self.n = n = nb + nv
        self.height_m, self.omega2, self.mass_kg, self.g = float(height_m), float(omega2), float(mass_kg), gravity_mps2
        self.G = pyramid_edges(settings.wbc_friction_coefficient)
        self.contacts = ContactState(k, settings.touch_height_m)
        # --- tasks (T z - t, scaled by sqrt(weight)) ---
        self.cop = CoPTask(settings.cop_weight, nb, EDGES, mass_kg, gravity_mps2)
        edges_sum = np.tile(self.G, self.n_points)  # (3, nb): total force per unit beta
        self.com = CoMForceTask(settings.com_weight, settings.height_weight, edges_sum, mass_kg, gravity_mps2,
                                tuple(settings.height_gains))
        upright = np.array([1.0, 0.0, 0.0, 0.0])
        self.orient = [OrientationTask(m, robot.root_body, settings.orientation_weight, tuple(settings.orientation_gains),
                                       nb, upright),
                       OrientationTask(m, robot.torso_body, settings.orientation_weight,
                                       tuple(settings.orientation_gains), nb, upright)]
        legs = np.array([("hip" in name or "knee" in name or "ankle" in name) for name in robot.hinge_names])
        w_post = np.where(legs, settings.posture_weight_legs, settings.posture_weight_upper)
        self.posture = PostureTask(w_post, tuple(settings.posture_gains), posture_qpos[7:])
        self._hinge_qpos = np.arange(7, m.nq)
        n_rows = CoPTask.rows + CoMForceTask.rows + OrientationTask.rows * len(self.orient)
        self.T = np.zeros((n_rows, n))
        self.t = np.zeros(n_rows)
        self._slices = []
        r = 0
        for rows in (CoPTask.rows, CoMForceTask.rows) + (OrientationTask.rows,) * len(self.orient):
            self._slices.append(slice(r, r + rows))
            r += rows
        self.H_const = np.zeros((n, n))
        diag = np.full(n, settings.regularisation_qdd)
        diag[:nb] = settings.regularisation_force
        diag[nb + 6 :] += w_post
        self.H_const[np.diag_indices(n)] = diag
        self._w_post = w_post
        # --- constraint buffers: rows [dynamics 6 | feet 12 | torques na] ---
        self.n_rows = 6 + 12 + na
        self.A = np.zeros((self.n_rows, n))
        self.bu = np.full(nb + self.n_rows, DAQP_INF)
        self.bl = np.full(nb + self.n_rows, -DAQP_INF)
        self.bl[:nb] = 0.0
        self.sense = np.zeros(nb + self.n_rows, dtype=np.int32)
        self.sense[nb : nb + 18] = _EQ
        self.effort = robot.effort_limit_Nm.copy()
        self.H = np.zeros((n, n))
        self.f = np.zeros(n)
        # --- MuJoCo buffers ---
        self.M = np.zeros((nv, nv))
        self.h_a = np.zeros(na)
        self.B = np.zeros((nv, nb))
        self.Jfoot = np.zeros((2, 6, nv))
        self.Jfoot_dot = np.zeros((2, 6, nv))
        self.points_w = np.zeros((self.n_points, 3))
        self._feet = np.array(robot.foot_bodies)
        self._points_local = np.ascontiguousarray(robot.contact_points_m)  # (2, k, 3), foot frames
        self._lever = np.zeros((2, k, 3))
        self._W = np.zeros((2, 6, k, EDGES))
        self._Bf = np.zeros((2, nv, k * EDGES))
        self.com_m = np.zeros(3)
        self.com_vel_mps = np.zeros(3)
        self._model_daqp = None
        #: last solution: torques [N m], accelerations, point forces (n_points, 3) [N]
        self.tau = np.zeros(na)
        self.z = np.zeros(n)
        self.forces_N = np.zeros((self.n_points, 3))
        self.failures = 0
        self.solves = 0
        self.kkt_solves = 0
        self.daqp_solves = 0
        #: an inequality this far violated sends the QP to DAQP (its own primal tolerance is 1e-6)
        self.feasibility_tol = 1e-7
        ne_max = 18 + nb
        self._K = np.zeros((n + ne_max, n + ne_max))
        self._rhs = np.zeros(n + ne_max)
        self.iterations: list[int] = []

    # -- per step --------------------------------------------------------

    def update(self, data: mujoco.MjData, cop_demand_m: np.ndarray) -> None:
        """Fill the QP for the state in ``data`` (after ``mj_step1`` or ``mj_forward``) and the CoP demand."""
        m, r, nb, nv = self.model, self.robot, self.n_beta, self.nv
        mujoco.mj_fullM(m, data, self.M)
        h = data.qfrc_bias
        qd = data.qvel
        # the feet's 6-D Jacobians (at the foot frames' origins) and the contact points in the world
        for i, b in enumerate(r.foot_bodies):
            J = self.Jfoot[i]
            mujoco.mj_jacBody(m, data, J[:3], J[3:], b)
        np.matmul(self._points_local, data.xmat[self._feet].reshape(2, 3, 3).transpose(0, 2, 1), out=self._lever)
        np.add(self._lever, data.xpos[self._feet][:, None, :], out=self.points_w.reshape(2, self.k, 3))
        # B = sum_i J_i^T G: per foot J6^T W, W the foot's wrench [f; r x f] per unit beta (r: point - origin)
        rx, ry, rz = (self._lever[..., j][..., None] for j in range(3))  # (2, k, 1)
        gx, gy, gz = self.G
        W = self._W  # (2, 6, k, edges)
        W[:, 0], W[:, 1], W[:, 2] = gx, gy, gz
        W[:, 3] = ry * gz - rz * gy
        W[:, 4] = rz * gx - rx * gz
        W[:, 5] = rx * gy - ry * gx
        np.matmul(self.Jfoot.transpose(0, 2, 1), W.reshape(2, 6, -1), out=self._Bf)  # (2, nv, k edges)
        self.B.reshape(nv, 2, -1)[...] = self._Bf.transpose(1, 0, 2)
        # contact state: which points touch, which feet are held
        changed = self.contacts.update(self.points_w[:, 2])
        if changed or self.solves == 0:
            ub = np.where(np.repeat(self.contacts.touching, EDGES), DAQP_INF, 0.0)
            self.bu[:nb] = ub
            for i in range(2):
                s = slice(nb + 6 + 6 * i, nb + 12 + 6 * i)
                self.sense[s] = _EQ if self.contacts.held[i] else 0
        # dynamics rows: M_b qdd - B_b beta = -h_b
        A = self.A
        A[:6, :nb] = -self.B[:6]
        A[:6, nb:] = self.M[:6]
        self.bu[nb : nb + 6] = -h[:6]
        self.bl[nb : nb + 6] = -h[:6]
        # held feet: J qdd = -Kd v - Jdot qd
        kd = self.settings.foot_damping_radps
        for i, b in enumerate(r.foot_bodies):
            J, Jd = self.Jfoot[i], self.Jfoot_dot[i]
            mujoco.mj_jacDot(m, data, Jd[:3], Jd[3:], data.xpos[b], b)
            rows = slice(6 + 6 * i, 12 + 6 * i)
            A[rows, nb:] = J
            rhs = -kd * (J @ qd) - Jd @ qd
            s = slice(nb + 6 + 6 * i, nb + 12 + 6 * i)
            if self.contacts.held[i]:
                self.bu[s] = rhs
                self.bl[s] = rhs
            else:
                self.bu[s] = DAQP_INF
                self.bl[s] = -DAQP_INF
        # torque rows: -effort <= M_a qdd + h_a - B_a beta <= effort
        A[18:, :nb] = -self.B[6:]
        A[18:, nb:] = self.M[6:]
        self.h_a[:] = h[6:]
        self.bu[nb + 18 :] = self.effort - h[6:]
        self.bl[nb + 18 :] = -self.effort - h[6:]
        # tasks
        mujoco.mj_subtreeVel(m, data)
        self.com_m[:] = data.subtree_com[r.root_body]
        self.com_vel_mps[:] = data.subtree_linvel[r.root_body]
        sl = self._slices
        self.cop.fill(self.T[sl[0]], self.t[sl[0]], self.points_w[:, :2], cop_demand_m)
        self.com.fill(self.T[sl[1]], self.t[sl[1]], self.omega2, self.com_m, self.com_vel_mps, cop_demand_m,
                      self.height_m)
        for task, s in zip(self.orient, sl[2:]):
            task.fill(self.T[s], self.t[s], data)
        np.matmul(self.T.T, self.T, out=self.H)
        self.H += self.H_const
        np.matmul(self.T.T, self.t, out=self.f)
        self.f *= -1.0
        a_post = self.posture.target(data.qpos[self._hinge_qpos], qd[6:])
        self.f[nb + 6 :] -= self._w_post * a_post

    def solve(self) -> np.ndarray:
        """Solve the QP filled by :meth:`update`; the hinge torques [N m] (the last ones if it fails).

        First the equality-constrained QP alone (its KKT system, one LAPACK
        solve): if its answer satisfies every inequality (``beta >= 0``, the
        torque limits) it is the optimum of the whole QP (the KKT conditions
        hold with zero multipliers on the inequalities), which is the common
        case while both feet are flat and the CoP is inside the soles. Else
        DAQP solves the whole QP in its persistent workspace, warm-started
        from its last active set.
        """
        self.solves += 1
        if self._solve_kkt():
            self.kkt_solves += 1
        elif not self._solve_daqp():
            self.failures += 1
            return self.tau
        nb = self.n_beta
        x = self.z
        beta, qdd = x[:nb], x[nb:]
        np.matmul(self.M[6:], qdd, out=self.tau)
        self.tau += self.h_a
        self.tau -= self.B[6:] @ beta
        np.matmul(beta.reshape(self.n_points, EDGES), self.G.T, out=self.forces_N)
        return self.tau

    def _solve_kkt(self) -> bool:
        nb, n = self.n_beta, self.n
        rows = np.flatnonzero(self.sense[nb:] == _EQ)
        off = np.flatnonzero(self.bu[:nb] <= 0.0)  # beta of points that do not touch: fixed at 0
        ne = len(rows) + len(off)
        K = self._K[: n + ne, : n + ne]
        K[:n, :n] = self.H
        Ae = K[n:, :n]
        Ae[: len(rows)] = self.A[rows]
        Ae[len(rows) :] = 0.0
        Ae[len(rows) + np.arange(len(off)), off] = 1.0
        K[:n, n:] = Ae.T
        K[n:, n:] = 0.0
        rhs = self._rhs[: n + ne]
        rhs[:n] = -self.f
        rhs[n : n + len(rows)] = self.bu[nb + rows]
        rhs[n + len(rows) :] = 0.0
        try:
            sol = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:
            return False
        z = sol[:n]
        tol = self.feasibility_tol
        if not (z[:nb].min() >= -tol):
            return False
        Az = self.A[18:] @ z
        if not (np.all(Az <= self.bu[nb + 18 :] + tol) and np.all(Az >= self.bl[nb + 18 :] - tol)):
            return False
        self.z[:] = z
        return True

    def _solve_daqp(self) -> bool:
        if self._model_daqp is None:
            self._model_daqp = daqp.Model()
            flag, _ = self._model_daqp.setup(self.H, self.f, self.A, self.bu, self.bl, self.sense)
        else:
            flag = self._model_daqp.update(H=self.H, f=self.f, A=self.A, bupper=self.bu, blower=self.bl,
                                           sense=self.sense)
        if flag < 0:
            self._model_daqp = None
            return False
        x, _, exitflag, info = self._model_daqp.solve()
        if exitflag < 1 or not np.all(np.isfinite(x)):
            self._model_daqp = None  # a fresh workspace next step (its active set may be the culprit)
            return False
        self.daqp_solves += 1
        self.iterations.append(int(info.get("iterations", 0)))
        self.z[:] = x
        return True

    # -- checks ----------------------------------------------------------

    def violations(self) -> dict[str, float]:
        """Largest violation of each constraint at the last solution (0 when satisfied), in their units."""
        nb, z = self.n_beta, self.z
        f = self.forces_N
        mu = self.settings.wbc_friction_coefficient
        Az = self.A @ z
        eq_rows = self.sense[nb:] == _EQ
        lo, hi = self.bl[nb:], self.bu[nb:]
        dyn = float(np.max(np.abs(Az[:6] - hi[:6])))
        feet = float(np.max(np.abs((Az - hi)[6:18][eq_rows[6:18]]), initial=0.0))
        tau_v = float(np.max(np.maximum(Az[18:] - hi[18:], lo[18:] - Az[18:]), initial=0.0))
        return {
            "dynamics_residual": dyn,
            "held_foot_residual": feet,
            "torque_limit_Nm": max(0.0, tau_v, float(np.max(np.abs(self.tau) - self.effort))),
            "normal_force_N": max(0.0, float(-f[:, 2].min())),
            "friction_N": max(0.0, float(np.max(np.abs(f[:, 0]) + np.abs(f[:, 1]) - mu * f[:, 2]))),
        }
