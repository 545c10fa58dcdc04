"""qpmpc as a peer: our MPC as a qpmpc ``MPCProblem`` in scaled capture-point coordinates, hard terminal rows."""

from __future__ import annotations

import math

import numpy as np

from fri_mpc.model import discretise
from fri_mpc.mpc.problem import MPCProblem
from fri_mpc.mpc.window import Window

from .sequence import Solution, Step


class QpmpcPeer:
    """Our MPC as a qpmpc ``MPCProblem`` (scaled capture-point coordinates; hard terminal rows)."""

    def __init__(self, problem: MPCProblem, first: Step, fast: bool) -> None:
        import qpmpc
        import qpsolvers

        self._qpmpc, self._qpsolvers, self.fast = qpmpc, qpsolvers, fast
        model, wts, N = problem.model, problem.weights, problem.horizon
        self.N, self.w, self.w2 = N, model.omega, model.omega2
        disc = discretise(model, problem.period_s, form="cop")
        c = np.array([1.0, 1.0 / self.w])  # xi = c . [x, xdot]
        a = float(c @ disc.Ad @ np.array([1.0, 0.0]))
        if not np.allclose(c @ disc.Ad, a * c, rtol=1e-12, atol=1e-12):
            raise RuntimeError("DCM is not an eigen-direction of Ad")
        b = float(c @ disc.Bcop)
        # q = xi + dhat / w2: q+ = a q + b p + (c.Ed + (1 - a) / w2) dhat; the last factor must vanish
        self.affine_residual = abs(float(c @ disc.Ed) + (1.0 - a) / self.w2) * self.w2
        self.sd, self.sf = math.sqrt(wts.dcm_per_m2), math.sqrt(wts.fri_per_m2)
        self.su = math.sqrt(wts.cop_rate_per_m2)
        if self.su == 0.0:
            raise RuntimeError("qpmpc needs a positive input weight (cop_rate_weight > 0)")
        sd, sf, su = self.sd, self.sf, self.su
        I2 = np.eye(2)
        M = np.block([[a * I2, b * I2], [0 * I2, I2]])  # unscaled [q, p_prev]
        Bm = np.vstack([b * I2, I2])  # times dp
        S = np.diag([sd, sd, sf, sf])
        self.Ad = S @ M @ np.linalg.inv(S)
        self.Bd = S @ Bm / su
        # constraints from the window as used in our QP (tightened samples 1..N-1)
        self.C, self.D, self.e = self._constraints(first.window, problem, a, b)
        X0, targets, goal = self._data(first)
        self.problem = qpmpc.MPCProblem(
            transition_state_matrix=self.Ad, transition_input_matrix=self.Bd,
            ineq_state_matrix=self.C, ineq_input_matrix=self.D, ineq_vector=self.e,
            nb_timesteps=N, terminal_cost_weight=1.0, stage_state_cost_weight=1.0,
            stage_input_cost_weight=1.0, initial_state=X0, goal_state=goal, target_states=targets)
        self.mpc_qp = qpmpc.MPCQP(self.problem) if fast else None

    def _constraints(self, win: Window, problem: MPCProblem, a: float, b: float):
        from fri_mpc.mpc.qp import build_qp

        qp = build_qp(problem)
        qp.set_polygons(win.poly_A, win.poly_b, None, win.uniform, win.reserve_m)
        A, bt = qp.polygon_window  # (N+1, R, 2), tightened on 1..N-1
        real = np.any(A != 0.0, axis=-1)
        sd, sf, su, N = self.sd, self.sf, self.su, self.N
        Cs, Ds, es = [], [], []
        for k in range(N):
            Ak, bk = A[k][real[k]], bt[k][real[k]]
            C = np.hstack([np.zeros_like(Ak), Ak / sf])  # p_k = p_prev + dp
            D = Ak / su
            e = bk
            if k == N - 1:  # terminal: A_N q_N <= b_N, q_N = a q_(N-1) + b p_(N-1)
                AN, bN = A[N][real[N]], bt[N][real[N]]
                C = np.vstack([C, np.hstack([a * AN / sd, b * AN / sf])])
                D = np.vstack([D, b * AN / su])
                e = np.r_[e, bN]
            Cs.append(C)
            Ds.append(D)
            es.append(e)
        return Cs, Ds, es

    def _data(self, s: Step):
        N, w, w2, sd, sf = self.N, self.w, self.w2, self.sd, self.sf
        q0 = s.x0[:2] + s.x0[2:] / w + s.dhat / w2
        shift = s.dhat / w2
        X0 = np.r_[sd * q0, sf * s.cop_prev]
        tgt = np.empty((N + 1, 4))
        tgt[0] = X0  # step 0 is the fixed initial state: a constant cost term either way
        tgt[1:, :2] = sd * (s.window.dcm_ref_m + shift)  # xi_ref at samples 1..N
        tgt[1:, 2:] = sf * (s.window.fri_ref_m + shift)  # state k holds p_(k-1)
        return X0, tgt[:N], tgt[N]

    def step(self, s: Step) -> np.ndarray:
        X0, targets, goal = self._data(s)
        pb = self.problem
        pb.update_initial_state(X0)
        pb.update_target_states(targets)
        pb.update_goal_state(goal)
        if self.fast:
            self.mpc_qp.update_cost_vector(pb)
            self.mpc_qp.update_constraint_vector(pb)
            sol = self._qpsolvers.solve_problem(self.mpc_qp.problem, solver="daqp")
            u = sol.x
        else:
            plan = self._qpmpc.solve_mpc(pb, solver="clarabel")
            u = plan.inputs.ravel() if plan.inputs is not None else None
        if u is None:
            raise RuntimeError("qpmpc found no solution")
        return u

    def solution(self, s: Step, u: np.ndarray) -> Solution:
        dp = np.asarray(u).reshape(self.N, 2) / self.su
        return Solution(s.cop_prev + np.cumsum(dp, axis=0), 0.0)
