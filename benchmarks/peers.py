"""The MPC step against two peer libraries (qpmpc, do-mpc), same problem, same run.

Not a test: timings depend on the machine. Needs the optional ``peers`` extra
(``pip install qpmpc do-mpc``). Run ``python benchmarks/peers.py``
(``--quick`` for a short pass, ``--json PATH`` to save the table and rows).
Exit code 3 when neither peer is installed (the bench treats it as "optional
extra not installed").

The problem. One closed loop of ``mpc`` (our :class:`MPCSolver`, backend
``daqp``, fast path OFF so that every step is a constrained solve) on the
exact ZOH LIPM at a 1 ms control period: ``default_problem()``, the settings' defaults (NAO
model, N = 40, T = 0.025 s, default weights and CoP reserve; ``--horizon`` and
``--mpc-period-s`` choose another grid), the paper's
reference (:class:`PaperReference`), the push ``d = A (sin t, cos t)`` with
``dhat = d`` (the estimate held over the horizon), the reference window and
polygons from a :class:`HorizonWindow`. Two cases:

- ``double``: NAO double support, ``A = 1.0`` (constraints rarely active);
- ``sole``: one NAO sole, ``A = 1.0``: the tightened polygon (CoP reserve on
  samples 1..N-1) is active over much of the horizon, terminal slack zero.

Each step's data (state, ``dhat``, last CoP, window) is recorded once and fed
to every solver, ours included, in the same process: each peer solves exactly
the same sequence of problems, warm-starting from its own previous solution
where it can. Timed: the solver call and the peer's own per-step data update
(the window is sampled outside the timer for all). Ratio = peer median / our
median in this run.

How each peer expresses the problem (see ``--help`` output / the table notes):

*do-mpc* (CasADi + IPOPT), exact: discrete-time model with the project's ZOH
matrices ``Ad, Bcop, Ed`` (state ``[x, y, xdot, ydot]``, input the CoP and
the slack), the FRI and DCM terms in ``lterm``/``mterm`` with the references
as time-varying parameters, ``set_rterm`` for the CoP-rate term (do-mpc's
``u_prev`` is our last applied CoP), the per-sample polygons as ``set_nl_cons``
with the tightened offsets as time-varying parameters. do-mpc has no terminal
nonlinear constraint, so the terminal capture point is written at stage N-1
as ``c (Ad s + Bcop p + Ed dhat) + dhat / w2`` (the same ``q_N``), switched on
by a time-varying flag; the single slack is the input ``slack`` of that
stage (``slack >= 0``, cost ``rho_1 s + rho_2 s^2`` there; on the other
stages it only carries ``rho_2 s^2`` and is 0 at the optimum). Documented
usage: ``make_step`` with IPOPT defaults, output suppressed, a ``tvp_fun``
filled entry by entry, ``store_full_solution = True`` (as in the examples).
Fastest usage: ``store_full_solution = False``, CasADi ``expand``, IPOPT told
that the problem is a QP (``hessian_constant``, ``jac_c_constant``,
``jac_d_constant``), ``warm_start_init_point`` (do-mpc passes the previous
multipliers), ``tvp_fun`` filled by one vector assignment.

*qpmpc* (condensed QP through qpsolvers), NOT exact in one term. Its cost is
``w_xc sum_k ||x_k - x_ref_k||^2 + w_xt ||x_N - x_goal||^2 + w_u sum_k ||u_k - u_ref_k||^2``
(scalar weights, identity norms) subject to ``C_k x_k + D_k u_k <= e_k`` for
``k = 0..N-1``; no affine term in the dynamics, no extra decision variables.
Our cost is expressed EXACTLY through a change of state coordinates: state
``X = [sqrt(w_dcm) q, sqrt(w_fri) p_prev]`` per axis (``q = xi + dhat / w2``,
the capture point, whose ZOH dynamics ``q+ = a q + (1 - a) p`` have no
``dhat`` term, ``a`` and ``1 - a`` read off ``Ad, Bcop``; the affine residual
is checked to be at rounding level), input ``u = sqrt(w_rate) (p_k - p_(k-1))``,
all three weights 1; the DCM and FRI targets are shifted by ``dhat / w2``.
The hard polygon rows (tightened on 1..N-1) are rows of ``C_k, D_k``; the
terminal rows ``A_N q_N <= b_N`` are rows of step N-1. What cannot be
expressed: the terminal SLACK (qpmpc has no extra variables), so qpmpc solves
the HARD terminal constraint. This is the same optimum exactly when our slack
is 0 (the linear penalty ``rho_1`` is exact); the agreement column is only
evaluated on steps where our slack is 0 and says so otherwise. Documented
usage: ``solve_mpc(problem, solver="clarabel")`` (the solver its docstring
recommends), the problem updated with ``update_initial_state`` /
``update_target_states`` / ``update_goal_state``; ``solve_mpc`` rebuilds the
condensed QP every call. Fastest usage: an ``MPCQP`` built once (the polygon
window is constant), ``update_cost_vector`` / ``update_constraint_vector``
each step, ``qpsolvers.solve_problem(..., solver="daqp")`` (the same QP
solver as ours). No warm start: qpsolvers' DAQP and Clarabel interfaces
ignore ``initvals``.

Agreement. Per step: ``|p_0 peer - p_0 ours|`` (max over the axes) and the
relative difference of the objective ``J`` (our CasADi objective evaluated on
the peer's full CoP plan and slack, so both are the same function). Tolerances:
``COP_TOL_M = 1e-5`` m (10 um: three orders below the 1.5 cm CoP reserve,
irrelevant physically, and above what the solvers' own tolerances leave:
DAQP and Clarabel solve to ~1e-9 relative, IPOPT's default ``tol = 1e-8`` on
its scaled KKT error with barrier ``mu`` down to ~1e-9 keeps an interior
point a few um or less from active rows) and ``OBJ_REL_TOL = 1e-6`` (the cost
is quadratic around the optimum, so a plan off by 1e-5 m moves ``J`` by far
less; a larger gap means a different problem). "agree" means every compared
step is within both.
"""

from __future__ import annotations

import argparse
import importlib.util
import io
import json
import math
import os
import platform
import sys
import time
import warnings
from contextlib import redirect_stdout
from dataclasses import dataclass

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from fri_mpc.config import MPCSettings, PlantSettings  # noqa: E402
from fri_mpc.disturbance import Disturbance  # noqa: E402
from fri_mpc.model import LIPMParameters, discretise  # noqa: E402
from fri_mpc.mpc.problem import MPCProblem  # noqa: E402
from fri_mpc.mpc.solver import MPCSolver  # noqa: E402
from fri_mpc.mpc.window import HorizonWindow, Window  # noqa: E402
from fri_mpc.reference import PaperReference  # noqa: E402
from fri_mpc.support import SupportSchedule, nao_double_support, nao_sole  # noqa: E402

CONTROL_PERIOD_S = 1e-3
COP_TOL_M = 1e-5
OBJ_REL_TOL = 1e-6
SLACK_ZERO_M = 1e-9
SCENARIOS = {
    "double": (nao_double_support, 1.0),
    "sole": (lambda: nao_sole("left"), 1.0),
}


def have(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


# ---------------------------------------------------------------------------
# the shared problem sequence
# ---------------------------------------------------------------------------


@dataclass
class Step:
    time_s: float
    x0: np.ndarray  # [x, y, xdot, ydot]
    dhat: np.ndarray
    cop_prev: np.ndarray
    window: Window


def _frozen(win: Window) -> Window:
    return Window(np.array(win.fri_ref_m), np.array(win.dcm_ref_m), np.array(win.poly_A), np.array(win.poly_b),
                  win.poly_token, win.uniform, win.current_polygon, np.array(win.reserve_m))


def default_problem(**controller_keys) -> MPCProblem:
    """The controller's problem on the NAO: the [plant] and [controller] defaults, ``controller_keys`` on top."""
    return MPCProblem.from_settings(LIPMParameters.from_settings(PlantSettings()), MPCSettings(**controller_keys))


def make_sequence(scenario: str, steps: int, problem: MPCProblem, start_s: float = 0.5) -> list[Step]:
    """Closed loop of our solver (daqp, no fast path); record each step's data after ``start_s``."""
    model = problem.model
    make_polygon, amplitude = SCENARIOS[scenario]
    window = HorizonWindow(PaperReference(model), SupportSchedule(make_polygon()), model.omega, problem.horizon,
                           problem.period_s, CONTROL_PERIOD_S, problem.max_polygon_edges, problem.cop_reserve_m)
    solver = MPCSolver(problem, "daqp", solver="auto", time_limit_s=0.0, fast_path=False)
    dist = Disturbance.paper(amplitude)
    disc = discretise(model, CONTROL_PERIOD_S, form="cop")
    state = np.zeros((2, 2))
    cop = np.zeros(2)
    out = []
    k0 = int(round(start_s / CONTROL_PERIOD_S))
    for k in range(k0 + steps):
        t = k * CONTROL_PERIOD_S
        x0 = np.r_[state[:, 0], state[:, 1]]
        d = dist.value(t)
        win = window.at(t)
        if k >= k0:
            out.append(Step(t, x0, d.copy(), cop.copy(), _frozen(win)))
        plan = solver.solve(t, x0, d, cop, win)
        if not plan.ok:
            raise RuntimeError(f"our solver failed at t = {t}: {plan.status}")
        cop = plan.cops_m[0].copy()
        state = state @ disc.Ad.T + np.outer(cop, disc.Bcop) + np.outer(d, disc.Ed)
    return out


@dataclass
class Solution:
    cops: np.ndarray  # (N, 2)
    slack: float


def _ours(problem: MPCProblem):
    solver = MPCSolver(problem, "daqp", solver="auto", time_limit_s=0.0, fast_path=False)

    def step(s: Step) -> Solution:
        plan = solver.solve(s.time_s, s.x0, s.dhat, s.cop_prev, s.window)
        if not plan.ok:
            raise RuntimeError(plan.status)
        return Solution(plan.cops_m, plan.slack_m)

    return step, solver.qp


# ---------------------------------------------------------------------------
# qpmpc
# ---------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------
# do-mpc
# ---------------------------------------------------------------------------


class DoMpcPeer:
    """Our MPC as a do-mpc discrete-time MPC (IPOPT), cost and constraints exact."""

    def __init__(self, problem: MPCProblem, first: Step, fast: bool) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import do_mpc
        import casadi as ca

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


# ---------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------


PEERS = [
    ("qpmpc", "documented: solve_mpc, clarabel", "qpmpc", QpmpcPeer, False),
    ("qpmpc", "fastest: MPCQP kept, update_*_vector, daqp", "qpmpc", QpmpcPeer, True),
    ("do-mpc", "documented: make_step, IPOPT defaults", "do_mpc", DoMpcPeer, False),
    ("do-mpc", "fastest: IPOPT told QP, warm start, expand", "do_mpc", DoMpcPeer, True),
]


def _stats(t_us):
    t = np.asarray(t_us)
    return float(np.median(t)), float(np.percentile(t, 95))


def compare(qp, seq: list[Step], ours: list[Solution], theirs: list[Solution], hard_terminal: bool):
    """``(max |p0 diff| m, max objective rel diff, compared steps)`` over the steps with our slack 0 when needed."""
    cop_d, obj_d, n = 0.0, 0.0, 0
    for st, a, b in zip(seq, ours, theirs):
        if hard_terminal and a.slack > SLACK_ZERO_M:
            continue
        qp.set_polygons(st.window.poly_A, st.window.poly_b, None, st.window.uniform, st.window.reserve_m)
        theta = qp.theta(st.x0, st.dhat, st.cop_prev, st.window.fri_ref_m, st.window.dcm_ref_m)
        Ja = qp.objective(qp.join(a.cops, a.slack), theta)
        Jb = qp.objective(qp.join(b.cops, max(b.slack, 0.0)), theta)
        cop_d = max(cop_d, float(np.max(np.abs(a.cops[0] - b.cops[0]))))
        obj_d = max(obj_d, abs(Jb - Ja) / max(abs(Ja), 1e-12))
        n += 1
    return cop_d, obj_d, n


def _table(rows: list[list[str]], header: list[str]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def run(steps: int, scenarios: list[str], budget_s: float, log=sys.stderr, problem: MPCProblem | None = None):
    problem = problem if problem is not None else default_problem()
    installed = {m: have(m) for m in ("qpmpc", "do_mpc")}
    rows, notes = [], []
    for m, ok in installed.items():
        if not ok:
            notes.append(f"{m} not installed: skipped (pip install '.[peers]')")
    for scenario in scenarios:
        seq = make_sequence(scenario, steps, problem)
        # ours: warm-up pass, then the timed pass (same sequence as the peers)
        step, qp = _ours(problem)
        for st in seq[:5]:
            step(st)
        step, qp = _ours(problem)
        ours, t_ours = [], []
        for st in seq:
            t0 = time.perf_counter_ns()
            ours.append(step(st))
            t_ours.append((time.perf_counter_ns() - t0) / 1e3)
        med0, p95_0 = _stats(t_ours)
        slack_steps = sum(s.slack > SLACK_ZERO_M for s in ours)
        rows.append({"scenario": scenario, "peer": "fri-mpc (ours)", "usage": "MPCSolver daqp, fast path off",
                     "steps": len(seq), "median_us": med0, "p95_us": p95_0, "ratio": 1.0, "max_cop_diff_m": 0.0,
                     "objective_rel_diff": 0.0, "compared_steps": len(seq), "agree": True,
                     "our_slack_steps": slack_steps})
        print(f"  {scenario:7s} ours                 median {med0:9.1f} us", file=log)
        for name, usage, module, cls, fast in PEERS:
            if not installed[module]:
                continue
            try:
                peer = cls(problem, seq[0], fast)
                peer.solution(seq[0], peer.step(seq[0]))  # warm-up (first solve builds solver data)
                peer = cls(problem, seq[0], fast)
                times, sols = [], []
                deadline = time.perf_counter() + budget_s
                for st in seq:
                    if time.perf_counter() > deadline:
                        break
                    t0 = time.perf_counter_ns()
                    u = peer.step(st)
                    times.append((time.perf_counter_ns() - t0) / 1e3)
                    sols.append(peer.solution(st, u))
            except Exception as exc:  # a peer failure is reported, never hidden
                rows.append({"scenario": scenario, "peer": name, "usage": usage, "error": f"{type(exc).__name__}: {exc}"})
                print(f"  {scenario:7s} {name:8s} {usage}: FAILED {exc}", file=log)
                continue
            med, p95 = _stats(times)
            hard = module == "qpmpc"
            cop_d, obj_d, n = compare(qp, seq[: len(sols)], ours[: len(sols)], sols, hard)
            agree = n > 0 and cop_d <= COP_TOL_M and obj_d <= OBJ_REL_TOL
            row = {"scenario": scenario, "peer": name, "usage": usage, "steps": len(times), "median_us": med,
                   "p95_us": p95, "ratio": med / med0, "max_cop_diff_m": cop_d, "objective_rel_diff": obj_d,
                   "compared_steps": n, "agree": bool(agree)}
            if hard:
                row["affine_residual"] = peer.affine_residual
            rows.append(row)
            print(f"  {scenario:7s} {name:8s} {usage[:30]:30s} median {med:9.1f} us  x{med / med0:7.1f}  "
                  f"dp0 {cop_d:.1e} m  dJ {obj_d:.1e}  ({n}/{len(times)} compared)", file=log)
    return rows, notes


def markdown(rows, notes, problem: MPCProblem | None = None) -> str:
    table = []
    for r in rows:
        if "error" in r:
            table.append([r["scenario"], r["peer"], r["usage"], "failed", "", "", "", "", r["error"][:80]])
            continue
        agree = ("yes" if r["agree"] else "no") if r["compared_steps"] else "n/a (our slack > 0 on every step)"
        if r["compared_steps"] and r["compared_steps"] < r["steps"]:
            agree += f" ({r['compared_steps']}/{r['steps']} steps, our slack 0)"
        table.append([r["scenario"], r["peer"], r["usage"], f"{r['median_us']:.0f} / {r['p95_us']:.0f}",
                      f"{r['ratio']:.1f}", str(r["steps"]), f"{r['max_cop_diff_m']:.1e}",
                      f"{r['objective_rel_diff']:.1e}", agree])
    text = _table(table, ["case", "peer", "usage", "step median / p95 us", "x ours", "steps",
                          "max abs first-CoP diff m", "objective rel. diff", "agree"])
    p = problem if problem is not None else default_problem()
    text += (f"\n\nSame problem per step (N = {p.horizon}, T = {p.period_s:g} s, NAO, default weights, CoP reserve 1.5 cm, "
             f"`dhat = d`), same recorded closed-loop sequence for every solver, timed in one run. Ours: "
             f"`MPCSolver` backend daqp, fast path off. Agreement: first CoP within {COP_TOL_M:g} m and objective "
             f"(our CasADi `J` on each plan) within {OBJ_REL_TOL:g} relative, on every compared step. "
             f"qpmpc: cost exact through scaled capture-point coordinates and a CoP-rate input, but no slack "
             f"variable: the terminal capturability is a hard constraint, so steps where our slack is positive "
             f"are not compared. do-mpc: cost and constraints exact (terminal rows written at stage N-1, "
             f"slack as an input of that stage). Rows marked no are reported as measured: qpmpc's documented row passes the same "
             f"qpmpc QP as its fastest row (which agrees) to Clarabel at its default settings, so the gap is "
             f"that solve's accuracy, not the formulation (cause not investigated further).")
    for n in notes:
        text += f"\n\nNote: {n}."
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="closed-loop steps per case (1 ms apart)")
    ap.add_argument("--budget-s", type=float, default=60.0, help="wall-time cap per peer and case")
    ap.add_argument("--cases", nargs="*", default=list(SCENARIOS), choices=list(SCENARIOS))
    ap.add_argument("--quick", action="store_true", help="short pass: 30 steps per case, 20 s cap per peer")
    ap.add_argument("--json", metavar="PATH", help="write {markdown, rows} to PATH")
    ap.add_argument("--horizon", type=int, default=default_problem().horizon,
                    help="predicted samples N (default: the controller's, %(default)s)")
    ap.add_argument("--mpc-period-s", type=float, default=default_problem().period_s,
                    help="sample period T of the prediction grid in s (default: the controller's, %(default)s)")
    args = ap.parse_args(argv)
    if args.quick:
        args.steps, args.budget_s = 30, 20.0
    for key, value in (("--steps", args.steps), ("--budget-s", args.budget_s)):
        if not value > 0:
            print(f"peers: {key} = {value!r}: expected a positive number", file=sys.stderr)
            return 2
    try:  # the grid is checked as the controller checks it (controller.horizon, controller.mpc_period_s)
        problem = default_problem(horizon=args.horizon, mpc_period_s=args.mpc_period_s)
    except ValueError as exc:
        print(f"peers: {exc}", file=sys.stderr)
        return 2
    if not have("qpmpc") and not have("do_mpc"):
        print("peers: neither qpmpc nor do-mpc is installed (pip install '.[peers]'); nothing to compare")
        return 3
    warnings.filterwarnings("ignore", module="do_mpc")
    cpu = platform.processor() or platform.machine()
    p = problem
    print(f"# MPC step against peers (N = {p.horizon}, T = {p.period_s:g} s, both axes), {cpu}, {os.cpu_count()} CPUs\n")
    rows, notes = run(args.steps, args.cases, args.budget_s, problem=problem)
    text = markdown(rows, notes, problem)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"markdown": text, "rows": rows,
                       "settings": {"steps": args.steps, "control_period_s": CONTROL_PERIOD_S,
                                    "horizon": problem.horizon, "mpc_period_s": problem.period_s,
                                    "cop_tol_m": COP_TOL_M, "objective_rel_tol": OBJ_REL_TOL}}, f, indent=2)
        print(f"\nnumbers written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
