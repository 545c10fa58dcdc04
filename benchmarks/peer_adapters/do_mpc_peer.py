"""do-mpc as a peer: our MPC as a do-mpc discrete-time MPC solved by IPOPT, cost and constraints exact."""

from __future__ import annotations

import io
import math
import warnings
from contextlib import redirect_stdout

import numpy as np

from fri_mpc.model import discretise
from fri_mpc.mpc.problem import MPCProblem

from .sequence import Solution, Step


def _keep_legacy_numpy_mode(ca) -> None:
    """Keep CasADi's legacy numpy interop, the one do-mpc 5 is written against, and say so to CasADi.

    do-mpc's own setup calls numpy functions on CasADi symbols (``_check_validity``
    in its MPC); CasADi 3.8 then warns (FutureWarning, its issue 2959) that the
    legacy result type is used unless a mode is chosen. Mode -1 chooses that
    legacy behaviour explicitly, so nothing changes in the peer's problem and the
    warning is not raised. Older CasADi has no numpy mode (and no warning).
    """
    set_mode = getattr(ca.GlobalOptions, "setNumpyMode", None)
    if set_mode is not None:
        set_mode(-1)


class DoMpcPeer:
    """Our MPC as a do-mpc discrete-time MPC (IPOPT), cost and constraints exact."""

    def __init__(self, problem: MPCProblem, first: Step, fast: bool) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import do_mpc
        import casadi as ca

        _keep_legacy_numpy_mode(ca)

        self.fast = fast
        model_p, wts, N, R = problem.model, problem.weights, problem.horizon, problem.max_polygon_edges
        self.N, self.R, self.w, self.w2 = N, R, model_p.omega, model_p.omega2
        w, w2 = self.w, self.w2
        disc = discretise(model_p, problem.period_s, form="cop")
        Ad, Bc, Ed = disc.Ad, disc.Bcop, disc.Ed
        model = do_mpc.model.Model("discrete")
        s = model.set_variable("_x", "s", shape=(4, 1))  # [x, y, xdot, ydot]
        p = model.set_variable("_u", "p", shape=(2, 1))
        slack = model.set_variable("_u", "slack")
        fri = model.set_variable("_tvp", "fri", shape=(2, 1))
        dcm = model.set_variable("_tvp", "dcm", shape=(2, 1))
        dhat = model.set_variable("_tvp", "dhat", shape=(2, 1))
        A = model.set_variable("_tvp", "A", shape=(2 * R, 1))
        b = model.set_variable("_tvp", "b", shape=(R, 1))
        AN = model.set_variable("_tvp", "AN", shape=(2 * R, 1))
        bN = model.set_variable("_tvp", "bN", shape=(R, 1))
        term = model.set_variable("_tvp", "term")
        nxt = []
        for a in range(2):
            pos, vel = s[a], s[2 + a]
            nxt.append((Ad[0, 0] * pos + Ad[0, 1] * vel + Bc[0] * p[a] + Ed[0] * dhat[a],
                        Ad[1, 0] * pos + Ad[1, 1] * vel + Bc[1] * p[a] + Ed[1] * dhat[a]))
        model.set_rhs("s", ca.vertcat(nxt[0][0], nxt[1][0], nxt[0][1], nxt[1][1]))
        model.setup()
        # after setup, the objective and constraints use the model's own symbols
        s, p, slack = model.x["s"], model.u["p"], model.u["slack"]
        fri, dcm, dhat, A, b = (model.tvp[k] for k in ("fri", "dcm", "dhat", "A", "b"))
        AN, bN, term = model.tvp["AN"], model.tvp["bN"], model.tvp["term"]
        nxt = [(Ad[0, 0] * s[a] + Ad[0, 1] * s[2 + a] + Bc[0] * p[a] + Ed[0] * dhat[a],
                Ad[1, 0] * s[a] + Ad[1, 1] * s[2 + a] + Bc[1] * p[a] + Ed[1] * dhat[a]) for a in range(2)]

        xi = [s[a] + s[2 + a] / w for a in range(2)]
        qN = [nxt[a][0] + nxt[a][1] / w + dhat[a] / w2 for a in range(2)]  # q_N from stage N-1
        lterm = 0
        for a in range(2):
            lterm += wts.fri_per_m2 * (p[a] - dhat[a] / w2 - fri[a]) ** 2
            lterm += wts.dcm_per_m2 * (xi[a] - dcm[a]) ** 2
        rho1, rho2 = wts.terminal_slack_linear_per_m, wts.terminal_slack_per_m2
        lterm += term * (rho1 * slack) + rho2 * slack**2
        mterm = sum(wts.dcm_per_m2 * (xi[a] - dcm[a]) ** 2 for a in range(2))

        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = N
        mpc.settings.t_step = problem.period_s
        mpc.settings.n_robust = 0
        mpc.settings.store_full_solution = not fast
        mpc.settings.supress_ipopt_output()
        if fast:
            mpc.settings.nlpsol_opts.update({
                "expand": True,
                "ipopt.hessian_constant": "yes",
                "ipopt.jac_c_constant": "yes",
                "ipopt.jac_d_constant": "yes",
                "ipopt.warm_start_init_point": "yes",
            })
        mpc.set_objective(lterm=lterm, mterm=mterm)
        mpc.set_rterm(p=wts.cop_rate_per_m2, slack=0.0)
        poly = ca.vertcat(*[A[2 * r] * p[0] + A[2 * r + 1] * p[1] - b[r] for r in range(R)])
        growth = math.exp(w * problem.horizon_s)
        tcons = ca.vertcat(*[term * (AN[2 * r] * qN[0] + AN[2 * r + 1] * qN[1] - bN[r] - growth * slack)
                             for r in range(R)])
        mpc.set_nl_cons("polygon", poly, ub=0.0)
        mpc.set_nl_cons("terminal", tcons, ub=0.0)
        mpc.bounds["lower", "_u", "slack"] = 0.0

        from fri_mpc.mpc.qp import build_qp

        qp = build_qp(problem)
        win = first.window
        qp.set_polygons(win.poly_A, win.poly_b, None, win.uniform, win.reserve_m)
        self.polyA, self.polyb = (np.array(v) for v in qp.polygon_window)  # tightened on 1..N-1
        self.template = mpc.get_tvp_template()
        self.current: Step = first
        self._tvp_matrix = None
        mpc.set_tvp_fun(self._tvp_fast if fast else self._tvp_documented)
        self.mpc = mpc
        with redirect_stdout(io.StringIO()):
            mpc.setup()
        mpc.x0 = first.x0
        mpc.u0 = np.r_[first.cop_prev, 0.0]
        mpc.set_initial_guess()
        if fast:  # check the vector fill against the documented one
            self._fill_documented()
            ref = np.array(self.template.master.full()).ravel().copy()
            if not np.array_equal(self._vector(first), ref):
                raise RuntimeError("do-mpc tvp layout not as assumed")

    def _stage_rows(self, st: Step):
        N, w = self.N, self.w
        fri = np.zeros((N + 1, 2))
        fri[:N] = st.window.fri_ref_m
        dcm = np.empty((N + 1, 2))
        dcm[0] = st.x0[:2] + st.x0[2:] / w  # stage 0: fixed state, constant term
        dcm[1:] = st.window.dcm_ref_m
        term = np.zeros(N + 1)
        term[N - 1] = 1.0
        return fri, dcm, term

    def _fill_documented(self):
        st, tp = self.current, self.template
        fri, dcm, term = self._stage_rows(st)
        for k in range(self.N + 1):
            kk = min(k, self.N)
            tp["_tvp", k, "fri"] = fri[k]
            tp["_tvp", k, "dcm"] = dcm[k]
            tp["_tvp", k, "dhat"] = st.dhat
            tp["_tvp", k, "A"] = self.polyA[kk].ravel()
            tp["_tvp", k, "b"] = self.polyb[kk]
            tp["_tvp", k, "AN"] = self.polyA[self.N].ravel()
            tp["_tvp", k, "bN"] = self.polyb[self.N]
            tp["_tvp", k, "term"] = term[k]
        return tp

    def _tvp_documented(self, t_now):
        return self._fill_documented()

    def _vector(self, st: Step) -> np.ndarray:
        N, R = self.N, self.R
        if self._tvp_matrix is None:  # constant columns once (the polygon window is constant)
            M = np.zeros((N + 1, 6 + 6 * R + 1))
            M[:, 6:6 + 2 * R] = self.polyA.reshape(N + 1, 2 * R)
            M[:, 6 + 2 * R:6 + 3 * R] = self.polyb
            M[:, 6 + 3 * R:6 + 5 * R] = self.polyA[N].ravel()
            M[:, 6 + 5 * R:6 + 6 * R] = self.polyb[N]
            M[N - 1, -1] = 1.0
            self._tvp_matrix = M
        M = self._tvp_matrix
        M[:N, 0:2] = st.window.fri_ref_m
        M[0, 2:4] = st.x0[:2] + st.x0[2:] / self.w
        M[1:, 2:4] = st.window.dcm_ref_m
        M[:, 4:6] = st.dhat
        return M.ravel()

    def _tvp_fast(self, t_now):
        self.template.master = self._ca_DM(self._vector(self.current))
        return self.template

    @staticmethod
    def _ca_DM(v):
        import casadi as ca

        return ca.DM(v)

    def step(self, st: Step) -> np.ndarray:
        self.current = st
        self.mpc.u0 = np.r_[st.cop_prev, 0.0]
        return self.mpc.make_step(st.x0)

    def solution(self, st: Step, _u) -> Solution:
        mpc, N = self.mpc, self.N
        U = np.array([np.array(mpc.opt_x_num["_u", k, 0]).ravel() for k in range(N)])  # unscaled (scaling 1)
        return Solution(U[:, :2], float(U[N - 1, 2]))
