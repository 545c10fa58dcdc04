"""The constant part of the condensed QP: built once per problem from the formulation, shared, never modified.

:class:`QPStructure` extracts from the CasADi expressions of
:func:`~fri_mpc.mpc.formulation.formulate` everything that does not change
from step to step: the Hessian ``H``, the bounds, the sparsity of ``G``, and
the numeric maps the per-step workspace (:mod:`fri_mpc.mpc.workspace`)
applies: the gradient map, the free terminal capture point and the fast
path's unconstrained minimiser. Every map is read off the expressions and
checked against their structure at build time.
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError
from .formulation import ThetaLayout, formulate
from .problem import MPCProblem


def _constant(fn: ca.Function) -> np.ndarray:
    return np.array(fn()["o0"].full())


class QPStructure:
    """The constant part of the QP of one :class:`MPCProblem` (built once, shared, never modified).

    What a backend is built on: the Hessian, the bounds and the sparsity of
    ``G``; everything that changes per step comes in a :class:`QPUpdate`.

    Attributes
    ----------
    problem, layout:
        The problem and the layout of ``theta``.
    horizon, rows:
        ``N`` and ``R`` (polygon rows per sample).
    n, m:
        Number of variables (``2N + 1``) and of constraint rows (``R (N + 1)``).
    H, H_csc:
        Constant Hessian, dense and CSC (full, symmetric, explicit zeros dropped).
    G_indptr, G_indices:
        Fixed CSC sparsity of ``G`` (``m x n``).
    lb, ub:
        Variable bounds (``s >= 0``; the CoPs are free, the polygon is in ``G``).
    functions:
        CasADi Functions of the formulation: ``H()``, ``g(theta)``,
        ``G(theta)``, ``h(theta)``, ``objective(z, theta)``,
        ``capture_point(z, theta)``, ``dcm(z, theta)``.
    hessian_condition:
        Condition number of one axis block of ``H``.
    """

    def __init__(self, problem: MPCProblem) -> None:
        self.problem = problem
        N, R = problem.horizon, problem.max_polygon_edges
        self.horizon, self.rows = N, R
        self.layout = layout = ThetaLayout(N, R)
        self.n, self.m = 2 * N + 1, R * (N + 1)
        f = formulate(problem)
        z, theta = f.z, f.theta

        grad = ca.gradient(f.objective, z)
        hess = ca.jacobian(grad, z)
        if ca.depends_on(hess, ca.vertcat(z, theta)):
            raise RuntimeError("MPC Hessian is not constant: formulation error")
        zero = ca.DM.zeros(self.n)
        g_expr = ca.substitute(grad, z, zero)
        G_expr = ca.jacobian(f.constraints, z)
        h_expr = -ca.substitute(f.constraints, z, zero)
        self.functions = {
            "H": ca.Function("H", [], [hess]),
            "g": ca.Function("g", [theta], [g_expr]),
            "G": ca.Function("G", [theta], [G_expr]),
            "h": ca.Function("h", [theta], [h_expr]),
            "objective": ca.Function("objective", [z, theta], [f.objective]),
            "capture_point": ca.Function("capture_point", [z, theta], [f.capture_point]),
            "dcm": ca.Function("dcm", [z, theta], [f.dcm]),
        }

        # -- constant data --------------------------------------------------
        self.H = _constant(self.functions["H"])
        self.H_csc = sp.csc_matrix(self.H)
        self.H_csc.eliminate_zeros()
        spG = G_expr.sparsity()
        self.G_indptr = np.array(spG.colind(), dtype=np.int64)
        self.G_indices = np.array(spG.row(), dtype=np.int64)
        self._G_values_fn = ca.Function("G_nz", [theta], [G_expr.nz[:]])
        self.lb = np.full(self.n, -np.inf)
        self.ub = np.full(self.n, np.inf)
        self.lb[2 * N] = 0.0
        for shared in (self.H, self.lb, self.ub, self.G_indptr, self.G_indices):
            shared.setflags(write=False)  # shared by every workspace and backend

        # -- numeric maps read off the expressions ------------------------
        Jg = _constant(ca.Function("Jg", [], [ca.jacobian(g_expr, theta)]))
        g0 = np.array(self.functions["g"](np.zeros(layout.size)).full()).ravel()
        ax = layout.axis_index()
        Q1 = Jg[:N][:, ax[:, 0]]
        H1 = self.H[:N, :N]
        separable = (
            np.allclose(Jg[N : 2 * N][:, ax[:, 1]], Q1, rtol=1e-12, atol=0)
            and not np.any(Jg[:N][:, ax[:, 1]])
            and not np.any(Jg[N : 2 * N][:, ax[:, 0]])
            and not np.any(Jg[:, layout.slices["A"].start :])
            and not np.any(Jg[2 * N])
            and not np.any(g0[: 2 * N])
            and np.array_equal(self.H[N : 2 * N, N : 2 * N], H1)
            and not np.any(self.H[:N, N:])
        )
        if not separable:
            raise RuntimeError("MPC cost is not axis-separable: formulation error")
        self._Q1T = np.ascontiguousarray(Q1.T)  # g[:2N] = (Theta' Q1') row-major
        self._g_slack = float(g0[2 * N])

        # terminal capture point q_a = cq . p_a + dq . Theta[:, a]
        Jq_z = _constant(ca.Function("Jqz", [], [ca.jacobian(f.capture_point, z)]))
        Jq_t = _constant(ca.Function("Jqt", [], [ca.jacobian(f.capture_point, theta)]))
        cq, dq = Jq_z[0, :N], Jq_t[0, ax[:, 0]]
        ok = np.allclose(Jq_z[1, N : 2 * N], cq, rtol=1e-12, atol=0) and np.allclose(Jq_t[1, ax[:, 1]], dq, rtol=1e-12, atol=0)
        if not ok or np.any(dq[N + 3 :]):
            raise RuntimeError("capture point is not a per-axis map of state and estimate: formulation error")
        self._cq = cq
        self._cq.setflags(write=False)
        #: e^(w N T): the terminal rows read ``A_N q_N - e^(w N T) s <= b_N``
        self.terminal_growth = math.exp(problem.model.omega * problem.horizon_s)
        self._dq3 = dq[: N + 3].copy()  # only x0_a, xdot0_a and the forecast enter the free capture point

        # fast path: unconstrained minimiser with zero slack, plus its capture point
        try:
            L = np.linalg.cholesky(H1)
        except np.linalg.LinAlgError:
            # in exact arithmetic H1 is positive definite; in floating point the
            # e^(w N T) growth of the DCM terms can swamp the rest
            raise ParameterError(
                "controller.horizon",
                problem.horizon,
                f"a condensed Hessian that stays positive definite in floating point; at horizon x mpc_period_s = "
                f"{problem.horizon_s:g} s with dcm_weight = {problem.weights.dcm_per_m2:g} it does not: shorten the "
                "horizon or lower dcm_weight",
            ) from None
        K1 = -np.linalg.solve(L.T, np.linalg.solve(L, Q1))
        self._K_ext = np.ascontiguousarray(np.vstack([K1, cq @ K1 + dq]))
        self.hessian_condition = float(np.linalg.cond(H1))

    def G_values_of(self, poly_A: np.ndarray, poly_b: np.ndarray) -> np.ndarray:
        """Nonzeros of ``G`` (CSC order) for the polygon window ``(A (N+1, R, 2), b (N+1, R))``."""
        N = self.horizon
        zeros = np.zeros((N, 2))
        theta = self.layout.pack(np.zeros(4), zeros, zeros, np.zeros(2), np.zeros(2), poly_A, poly_b)
        return np.array(self._G_values_fn(theta).full()).ravel()


@functools.lru_cache(maxsize=16)
def structure_of(problem: MPCProblem) -> QPStructure:
    """The :class:`QPStructure` of ``problem``, built once per distinct problem (about 0.6 s at N = 100)."""
    return QPStructure(problem)
