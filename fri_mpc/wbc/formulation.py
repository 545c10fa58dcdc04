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
  point that does not touch, and for every point of a walk's swing foot);
  while standing (no gait), ``beta >= f_min / 4`` at the touching points of a
  held foot (``[humanoid] min_point_force_N``): each such point presses with
  at least ``f_min``, inside its pyramid.

On a walk (:attr:`WholeBodyQP.gait` set) the swing foot's 6 rows of
:class:`~fri_mpc.wbc.tasks.SwingFootTask` join the cost (zero rows while
both feet stand), and the pelvis and torso hold the gait's heading; the
unknowns and the constraint rows are those of standing, only bounds and
senses change with the contact state.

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
from scipy.linalg import lapack

from ..daqp_codes import DAQP_INF, SENSE_EQUALITY
from ..errors import ConfigError
from ..humanoid.robot import RobotDescription
from .contacts import ContactState, pyramid_edges
from .tasks import CoMForceTask, CoPTask, OrientationTask, PostureTask, SwingFootTask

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
        self.cop = CoPTask(settings.cop_weight, mass_kg, gravity_mps2)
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
        self.swing = SwingFootTask(settings.swing_weight, tuple(settings.swing_gains), nb)
        #: the walk's gait (fri_mpc.wbc.gait.Gait), None while standing: which feet may carry force, the swing task
        self.gait = None
        n_rows = CoPTask.rows + CoMForceTask.rows + OrientationTask.rows * len(self.orient) + SwingFootTask.rows
        self.T = np.zeros((n_rows, n))
        self.t = np.zeros(n_rows)
        self._slices = []
        r = 0
        for rows in (CoPTask.rows, CoMForceTask.rows) + (OrientationTask.rows,) * len(self.orient) + (
                SwingFootTask.rows,):
            self._slices.append(slice(r, r + rows))
            r += rows
        # the CoM task's rows are constant (the total force per unit beta): filled once, its target every step
        self.T[self._slices[1], : nb] = self.com.rows_const
        self._cop_rows = self.T[self._slices[0], :nb].reshape(2, self.n_points, EDGES)  # the CoP rows' view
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
        self.sense[nb : nb + 18] = SENSE_EQUALITY
        f_min = float(settings.min_point_force_N)
        if 2 * k * f_min >= mass_kg * gravity_mps2:
            raise ConfigError("humanoid.min_point_force_N", f_min,
                              f"below the robot's weight over its {2 * k} contact points, "
                              f"{mass_kg * gravity_mps2 / (2 * k):.1f} N")
        self._beta_min = f_min / EDGES
        self._standing = True  # no gait: the bounds above hold (the gait, set at a walk's time 0, lifts them)
        self.effort = robot.effort_limit_Nm.copy()
        self.H = np.zeros((n, n))
        self.f = np.zeros(n)
        # --- MuJoCo buffers ---
        self.M = np.zeros((nv, nv))
        self.h_a = np.zeros(na)
        self.Jfoot = np.zeros((2, 6, nv))
        self.Jfoot_dot = np.zeros((2, 6, nv))
        self.points_w = np.zeros((self.n_points, 3))
        self._feet = np.array(robot.foot_bodies)
        self._points_local = np.ascontiguousarray(robot.contact_points_m)  # (2, k, 3), foot frames
        self._lever = np.zeros((2, k, 3))
        #: minus each foot's wrench per unit beta, [-f; -(r x f)] (2, 6, k, edges): A holds -B, so -W is built
        #: (negation is exact: -(a b - c d) is c d - a b bit for bit); the force rows are constant
        self._W = np.zeros((2, 6, k, EDGES))
        self._W[:, :3] = -self.G[:, None, :]
        # r x g, component a = r_i g_j - r_j g_i for (a, i, j) in (x, y, z), (y, z, x), (z, x, y): the six products
        # r_i g_j in one multiply, (2, k, 6, edges), then one subtraction (the second product minus the first)
        self._cross_r = np.array([2, 0, 1, 1, 2, 0])  # r_z, r_x, r_y | r_y, r_z, r_x
        self._cross_g = self.G[[1, 2, 0, 2, 0, 1]]     # g_y, g_z, g_x | g_z, g_x, g_y
        self._cross = np.zeros((2, k, 6, EDGES))
        self._cross_lo = self._cross[:, :, :3].transpose(0, 2, 1, 3)  # (2, 3, k, edges) views
        self._cross_hi = self._cross[:, :, 3:].transpose(0, 2, 1, 3)
        self._foot_rhs = np.zeros(12)
        self._neg_effort = -robot.effort_limit_Nm
        self._Bf = np.zeros((2, nv, k * EDGES))  # -B per foot
        # -B's dynamics and torque rows written straight into A (views of A's beta columns, per foot)
        self._A_dyn_beta = self.A[:6, :nb].reshape(6, 2, k * EDGES)
        self._A_tau_beta = self.A[18:, :nb].reshape(na, 2, k * EDGES)
        self._Bf_rows = self._Bf.transpose(1, 0, 2)  # (nv, 2, k edges)
        # MuJoCo's Jacobian outputs, as views made once: (body, J_pos, J_rot, Jdot_pos, Jdot_rot)
        self._jac_views = [(int(b), self.Jfoot[i, :3], self.Jfoot[i, 3:], self.Jfoot_dot[i, :3], self.Jfoot_dot[i, 3:])
                           for i, b in enumerate(robot.foot_bodies)]
        self._J12 = self.Jfoot.reshape(12, nv)
        self._Jdot12 = self.Jfoot_dot.reshape(12, nv)
        self._JfT = self.Jfoot.transpose(0, 2, 1)
        self._W_flat = self._W.reshape(2, 6, -1)
        self._points_w3 = self.points_w.reshape(2, k, 3)
        self._points_xy = self.points_w[:, :2]
        self.com_m = np.zeros(3)
        self.com_vel_mps = np.zeros(3)
        self._model_daqp = None
        #: last solution: torques [N m], the unknowns (:attr:`forces_N` has the point forces)
        self.tau = np.zeros(na)
        self.z = np.zeros(n)
        self.failures = 0
        self.solves = 0
        self.kkt_solves = 0
        self.daqp_solves = 0
        #: an inequality this far violated sends the QP to DAQP (its own primal tolerance is 1e-6)
        self.feasibility_tol = 1e-7
        #: the KKT system's layout is the current contact state's (rebuilt when it changes)
        self._kkt_ready = False
        self._tau_try = np.zeros(na)
        self._z_try = np.zeros(n)
        self._abs_tau = np.zeros(na)
        self._effort_tol = self.effort + self.feasibility_tol
        self._tau_ready = False
        #: DAQP's last answer had an active inequality: the next step solves the KKT system with that active set held
        self._binding = False
        #: DAQP's last active set ``(betas, upper torque rows, lower torque rows)``, None while nothing binds or
        #: after a contact change; the KKT system's layout is rebuilt when it is not ``_K_active``
        self._active = None
        self._K_active = None
        #: KKT solves with DAQP's active set held (counted in kkt_solves too)
        self.kkt_active_solves = 0
        self.iterations: list[int] = []

    @property
    def forces_N(self) -> np.ndarray:
        """The contact points' forces of the last solution, (n_points, 3) [N] (``f = G beta``; on demand: the
        control loop does not need them)."""
        return self.z[: self.n_beta].reshape(self.n_points, EDGES) @ self.G.T

    @property
    def B(self) -> np.ndarray:
        """The map from ``beta`` to generalised forces, ``sum_i J_i^T G`` (nv, n_beta): minus A's beta columns."""
        return -np.vstack([self.A[:6, : self.n_beta], self.A[18:, : self.n_beta]])

    # -- per step --------------------------------------------------------

    def update(self, data: mujoco.MjData, cop_demand_m: np.ndarray, com_m: np.ndarray | None = None,
               com_vel_mps: np.ndarray | None = None) -> None:
        """Fill the QP for the state in ``data`` (after ``mj_step1`` or ``mj_forward``) and the CoP demand.

        ``com_m``, ``com_vel_mps``: the root's subtree CoM and its velocity at
        this state if the caller has them already (else ``mj_subtreeVel``)."""
        m, r, nb = self.model, self.robot, self.n_beta
        mujoco.mj_fullM(m, data, self.M)
        h = data.qfrc_bias
        qd = data.qvel
        # the feet's 6-D Jacobians (at the foot frames' origins) and the contact points in the world
        for b, jp, jr, _, _ in self._jac_views:
            mujoco.mj_jacBody(m, data, jp, jr, b)
        xm_feet = data.xmat[self._feet]
        np.matmul(self._points_local, xm_feet.reshape(2, 3, 3).transpose(0, 2, 1), out=self._lever)
        np.add(self._lever, data.xpos[self._feet][:, None, :], out=self._points_w3)
        # B = sum_i J_i^T G: per foot J6^T W, W the foot's wrench [f; r x f] per unit beta (r: point - origin);
        # W's force rows are G's, constant (set in __init__); only the moment rows move. -W is built, so the
        # products give -B, which is what A's rows hold
        cross = self._cross
        np.multiply(self._lever[:, :, self._cross_r, None], self._cross_g, out=cross)
        np.subtract(self._cross_lo, self._cross_hi, out=self._W[:, 3:])  # -(r x g) = r_j g_i - r_i g_j
        np.matmul(self._JfT, self._W_flat, out=self._Bf)  # (2, nv, k edges): -B per foot
        A = self.A
        # dynamics rows M_b qdd - B_b beta = -h_b, torque rows -effort <= M_a qdd + h_a - B_a beta <= effort
        self._A_dyn_beta[...] = self._Bf_rows[:6]
        self._A_tau_beta[...] = self._Bf_rows[6:]
        # contact state: which points touch, which feet are held
        held = self.contacts.held
        gait = self.gait
        changed = self.contacts.update(self.points_w[:, 2], None if gait is None else gait.enabled)
        if changed or self.solves == 0 or (gait is None) != self._standing:
            self._standing = gait is None
            self.bu[:nb] = np.where(np.repeat(self.contacts.touching, EDGES), DAQP_INF, 0.0)
            # standing, every touching point of a held foot presses with at least f_min; a gait unloads its feet
            pressed = self.contacts.touching & np.repeat(held, self.k)
            self.bl[:nb] = np.where(np.repeat(pressed, EDGES), self._beta_min if self._standing else 0.0, 0.0)
            for i in range(2):
                s = slice(nb + 6 + 6 * i, nb + 12 + 6 * i)
                self.sense[s] = SENSE_EQUALITY if held[i] else 0
                if not held[i]:
                    self.bu[s] = DAQP_INF
                    self.bl[s] = -DAQP_INF
            self._kkt_ready = False  # the KKT system's equality rows change with the state
            self._active = None  # and DAQP's active set is no longer this state's: DAQP next while one binds
        A[:6, nb:] = self.M[:6]
        A[18:, nb:] = self.M[6:]
        bu, bl = self.bu[nb:], self.bl[nb:]
        np.negative(h[:6], out=bu[:6])
        bl[:6] = bu[:6]
        self.h_a[:] = h[6:]
        np.subtract(self.effort, self.h_a, out=bu[18:])
        np.subtract(self._neg_effort, self.h_a, out=bl[18:])
        # held feet: J qdd = -Kd v - Jdot qd (both feet's 12 rows at once)
        xpos = data.xpos
        for b, _, _, jdp, jdr in self._jac_views:
            mujoco.mj_jacDot(m, data, jdp, jdr, xpos[b], b)
        J12 = self._J12
        A[6:18, nb:] = J12
        rhs = self._foot_rhs
        np.matmul(J12, qd, out=rhs)
        rhs *= -self.settings.foot_damping_radps
        rhs -= self._Jdot12 @ qd
        if held[0] and held[1]:
            bu[6:18] = rhs
            bl[6:18] = rhs
        else:
            for i in range(2):
                if held[i]:
                    bu[6 + 6 * i : 12 + 6 * i] = rhs[6 * i : 6 * i + 6]
                    bl[6 + 6 * i : 12 + 6 * i] = rhs[6 * i : 6 * i + 6]
        # tasks
        if com_m is None or com_vel_mps is None:
            mujoco.mj_subtreeVel(m, data)
            com_m, com_vel_mps = data.subtree_com[r.root_body], data.subtree_linvel[r.root_body]
        self.com_m[:] = com_m
        self.com_vel_mps[:] = com_vel_mps
        sl = self._slices
        self.cop.fill_rows(self._cop_rows, self._points_xy, cop_demand_m)  # its target stays 0
        self.com.target(self.t[sl[1]], self.omega2, self.com_m, self.com_vel_mps, cop_demand_m, self.height_m)
        if gait is not None:
            heading = gait.heading_rad(np.arctan2(xm_feet[:, 3], xm_feet[:, 0]))
            for task in self.orient:
                task.ref[:] = (np.cos(0.5 * heading), 0.0, 0.0, np.sin(0.5 * heading))
        for task, s in zip(self.orient, sl[2:-1]):
            task.fill(self.T[s], self.t[s], data)
        s = sl[-1]
        if gait is not None and gait.reference is not None:
            i = gait.reference[0]
            b = r.foot_bodies[i]
            jdq = self.Jfoot_dot[i] @ qd
            self.swing.fill(self.T[s], self.t[s], self.Jfoot[i], jdq, qd, data.xpos[b], data.xmat[b], gait.reference)
        else:
            self.swing.clear(self.T[s], self.t[s])
        np.matmul(self.T.T, self.T, out=self.H)
        self.H += self.H_const
        np.matmul(self.T.T, self.t, out=self.f)
        self.f *= -1.0
        a_post = self.posture.target(data.qpos[7:], qd[6:])
        self.f[nb + 6 :] -= self._w_post * a_post

    def solve(self) -> np.ndarray:
        """Solve the QP filled by :meth:`update`; the hinge torques [N m] (the last ones if it fails).

        First the equality-constrained QP alone (its KKT system, one LAPACK
        ``dgesv``): if its answer satisfies every inequality (``beta >= 0``,
        the torque limits) it is the optimum of the whole QP (the KKT
        conditions hold with zero multipliers on the inequalities), which is
        the common case while both feet are flat and the CoP is inside the
        soles. Else DAQP solves the whole QP in its persistent workspace,
        warm-started from its last active set. While DAQP's last answer had
        an inequality active (its multiplier nonzero), the next step solves
        the KKT system with that active set held as equalities (the active
        ``beta`` fixed at their lower bound, the active torque rows at their limit): if the
        answer satisfies the other inequalities and every active multiplier
        has its sign (``<= 0`` on a lower bound, ``>= 0`` on an upper one), the
        KKT conditions of the whole QP hold and it is the optimum DAQP would
        return; else DAQP. A binding inequality rarely frees itself within
        1 ms, so this replaces most of DAQP's solves during a push.
        """
        self.solves += 1
        if not self._binding and self._solve_kkt():
            self.kkt_solves += 1
        elif self._binding and self._active is not None and self._solve_kkt():
            self.kkt_solves += 1
            self.kkt_active_solves += 1
        elif not self._solve_daqp():
            self.failures += 1
            return self.tau
        if not self._tau_ready:
            np.matmul(self.A[18:], self.z, out=self.tau)
            self.tau += self.h_a
        return self.tau

    def _kkt_structure(self, active) -> None:
        """The KKT system's layout for the contact state and an active set (on a change only).

        Rows after those of ``H``: the equality rows of ``A`` (dynamics, held
        feet), then ``active``'s torque rows (upper, then lower). A ``beta``
        fixed at its lower bound (0 off the floor; an active bound, f_min / 4 at a pressed point) is not an
        unknown of the system at all: the system is the free unknowns' (in
        single support 16 betas fewer, a 63- instead of a 95-row system), and
        an active bound's multiplier is read back from the stationarity of its
        row. ``active``: ``(betas, upper torque rows, lower torque rows)`` as
        indices, or None.
        """
        nb, n = self.n_beta, self.n
        rows = np.flatnonzero(self.sense[nb:] == SENSE_EQUALITY)
        off = np.flatnonzero(self.bu[:nb] <= 0.0)  # beta of points that do not touch: fixed at 0
        n_lo = 0
        if active is None:
            self._eq_rows = slice(0, 18) if len(rows) == 18 else rows
            nr = len(rows)
        else:
            betas, up, lo = active
            self._eq_rows = np.concatenate([rows, 18 + up, 18 + lo])
            nr = len(self._eq_rows)
            off = np.union1d(off, betas)
            n_lo = len(lo)
        self._n_base_rows = len(rows)
        self._n_eq_rows = nr
        nf = n - len(off)
        # the active lower torque rows' right-hand sides are bl's: their places in the system, their rows of A
        self._lower_at = (nf + nr - n_lo + np.arange(n_lo), 18 + active[2]) if n_lo else None
        if len(off):
            self._free = np.setdiff1d(np.arange(n), off)
            self._H_free = np.ix_(self._free, self._free)
            # a fixed beta sits at its lower bound: 0 off the floor, f_min / 4 at an active bound while standing
            self._off = off
            self._off_value = self.bl[:nb][off].copy()
            self._off_pressed = bool(np.any(self._off_value))
            self._H_free_off = np.ix_(self._free, off)
        else:
            self._free = None
        self._nf = nf
        self._kkt_ready = True
        self._Kw = np.zeros((nf + nr, nf + nr), order="F")
        self._rhs_w = np.zeros(nf + nr)
        self._K_active = active

    def _solve_kkt(self) -> bool:
        nb, n = self.n_beta, self.n
        active = self._active if self._binding else None
        if not self._kkt_ready or self._K_active is not active:
            self._kkt_structure(active)
        nf, free = self._nf, self._free
        K = self._Kw  # Fortran order: dgesv factors it in place, no copy
        rhs = self._rhs_w
        A_eq = self.A[self._eq_rows]  # the system's rows of A, every column (one copy, read below too)
        if free is None:
            K[n:, n:] = 0.0
            K[:n, :n] = self.H
            K[n:, :n] = A_eq
            K[:n, n:] = A_eq.T
            np.negative(self.f, out=rhs[:n])
        else:
            K[nf:, nf:] = 0.0
            K[:nf, :nf] = self.H[self._H_free]
            Ae = A_eq[:, free]
            K[nf:, :nf] = Ae
            K[:nf, nf:] = Ae.T
            np.negative(self.f[free], out=rhs[:nf])
        rhs[nf:] = self.bu[nb:][self._eq_rows]
        if self._lower_at is not None:
            at, rows = self._lower_at
            rhs[at] = self.bl[nb:][rows]
        pressed = free is not None and self._off_pressed
        if pressed:  # the fixed betas' share moves to the right-hand side: H_fo v and A_eo v
            v = self._off_value
            rhs[:nf] -= self.H[self._H_free_off] @ v
            rhs[nf:] -= A_eq[:, self._off] @ v
        _, _, sol, info = lapack.dgesv(K, rhs, overwrite_a=1, overwrite_b=1)
        if info != 0:
            return False
        if free is None:
            z = sol[:n]
        else:
            z = self._z_try
            z[:] = 0.0
            z[free] = sol[:nf]
            if pressed:
                z[self._off] = self._off_value
        tol = self.feasibility_tol
        if not ((z[:nb] - self.bl[:nb]).min() >= -tol):
            return False
        # the torques are the actuated rows: tau = A_tau z + h_a, checked against +-effort
        tau = self._tau_try
        np.matmul(self.A[18:], z, out=tau)
        tau += self.h_a
        np.abs(tau, out=self._abs_tau)
        if not (self._abs_tau <= self._effort_tol).all():
            return False
        if active is not None:
            # the active set's multipliers (H z + f + A^T y = 0, DAQP's sign convention): an upper bound's >= 0,
            # a lower bound's (beta >= 0 and the lower torque rows) <= 0; a fixed beta's from its row of H
            betas, up, lo = active
            y = sol[nf:]
            y_rows = y[self._n_base_rows :]
            if (len(up) and y_rows[: len(up)].min() < 0.0) or (len(lo) and y_rows[len(up):].max() > 0.0):
                return False
            if len(betas):
                y_beta = -(self.H[betas] @ z + self.f[betas] + A_eq[:, betas].T @ y)
                if y_beta.max() > 0.0:
                    return False
        self.z[:] = z
        self.tau[:] = tau
        self._tau_ready = True
        return True

    def _solve_daqp(self) -> bool:
        self._tau_ready = False
        if self._model_daqp is None:
            self._model_daqp = daqp.Model()
            flag, _ = self._model_daqp.setup(self.H, self.f, self.A, self.bu, self.bl, self.sense)
        else:
            flag = self._model_daqp.update(H=self.H, f=self.f, A=self.A, bupper=self.bu, blower=self.bl,
                                           sense=self.sense)
        if flag < 0:
            self._model_daqp = None
            self._binding = False
            return False
        x, _, exitflag, info = self._model_daqp.solve()
        if exitflag < 1 or not np.all(np.isfinite(x)):
            self._model_daqp = None  # a fresh workspace next step (its active set may be the culprit)
            self._binding = False
            return False
        self.daqp_solves += 1
        self.iterations.append(int(info.get("iterations", 0)))
        lam = info.get("lam")
        # an inequality is active when its multiplier is nonzero: beta bounds of touching points, torque rows
        nb = self.n_beta
        touching = self.bu[:nb] > 0.0
        self._binding = lam is not None and bool(np.any(lam[:nb][touching]) or np.any(lam[nb + 18 :]))
        if self._binding:
            lt = lam[nb + 18 :]
            self._active = (np.flatnonzero(touching & (lam[:nb] != 0.0)), np.flatnonzero(lt > 0.0),
                            np.flatnonzero(lt < 0.0))
        else:
            self._active = None
        self.z[:] = x
        return True

    # -- checks ----------------------------------------------------------

    def violations(self) -> dict[str, float]:
        """Largest violation of each constraint at the last solution (0 when satisfied), in their units."""
        nb, z = self.n_beta, self.z
        f = self.forces_N
        mu = self.settings.wbc_friction_coefficient
        Az = self.A @ z
        eq_rows = self.sense[nb:] == SENSE_EQUALITY
        lo, hi = self.bl[nb:], self.bu[nb:]
        dyn = float(np.max(np.abs(Az[:6] - hi[:6])))
        feet = float(np.max(np.abs((Az - hi)[6:18][eq_rows[6:18]]), initial=0.0))
        tau_v = float(np.max(np.maximum(Az[18:] - hi[18:], lo[18:] - Az[18:]), initial=0.0))
        return {
            "dynamics_residual": dyn,
            "held_foot_residual": feet,
            "torque_limit_Nm": max(0.0, tau_v, float(np.max(np.abs(self.tau) - self.effort))),
            # below 0, or below the least force of a pressed point (the sum of its coefficients' lower bounds)
            "normal_force_N": max(0.0, float(np.max(self.bl[:nb].reshape(self.n_points, EDGES).sum(axis=1)
                                                    - f[:, 2]))),
            "friction_N": max(0.0, float(np.max(np.abs(f[:, 0]) + np.abs(f[:, 1]) - mu * f[:, 2]))),
        }
