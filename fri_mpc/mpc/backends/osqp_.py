"""OSQP through a persistent ``osqp.OSQP`` workspace.

Set up once (the KKT factorisation of ADMM is computed then), then each step
only ``update(q=, u=)``; ``update(Ax=)`` only when the polygon window
changes (the constraint matrix keeps its sparsity: padded rows are stored as
explicit zeros). OSQP warm-starts from its previous iterate; an explicit warm
start replaces the primal part.

Constraint rows: ``[G; E] z`` with ``l = [-inf, lb_s]``, ``u = [h, inf]``,
``E`` the row of the identity that picks the one bounded variable (the slack ``s``).

Accuracy: ADMM with ``eps_abs = eps_rel = 1e-6`` and solution polishing. A
solve that OSQP reports as inaccurate, or that hits its iteration or time
limit, is returned as not optimal (the controller then falls back).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ...errors import SolverError
from ..qp import QPStructure, QPUpdate
from .base import Backend, BackendResult

try:
    import osqp
except ImportError:  # pragma: no cover - osqp is a core dependency
    osqp = None

DEFAULT_SETTINGS = {
    "verbose": False,
    "eps_abs": 1e-6,
    "eps_rel": 1e-6,
    "polishing": True,
    "max_iter": 10000,
    "warm_starting": True,
    "check_termination": 10,
}


class OSQPBackend(Backend):
    name = "osqp"
    default_solver = "osqp"

    @classmethod
    def installed_solvers(cls) -> list[str]:
        return ["osqp"] if osqp is not None else []

    def __init__(self, qp: QPStructure, solver: str = "osqp", time_limit_s: float = 0.0, options=None) -> None:
        super().__init__(qp, solver, time_limit_s, options)
        self.settings = {**DEFAULT_SETTINGS, **self.options}
        if self.time_limit_s > 0:
            self.settings["time_limit"] = self.time_limit_s
        self._prob = None
        self._version = None
        n, m = qp.n, qp.m
        bounded = np.nonzero(np.isfinite(qp.lb) | np.isfinite(qp.ub))[0]
        # stacked pattern [G; E] and where G's nonzeros land in it
        marker = sp.csc_matrix((np.arange(1, len(qp.G_indices) + 1, dtype=float), qp.G_indices, qp.G_indptr), shape=(m, n))
        E = sp.csc_matrix((-np.ones(len(bounded)), (np.arange(len(bounded)), bounded)), shape=(len(bounded), n))
        stacked = sp.vstack([marker, E], format="csc")
        stacked.sort_indices()
        data = stacked.data
        self._G_pos = np.empty(len(qp.G_indices), dtype=np.int64)
        g_entries = data > 0
        self._G_pos[(data[g_entries] - 1).astype(np.int64)] = np.nonzero(g_entries)[0]
        self._A_indices, self._A_indptr = stacked.indices.copy(), stacked.indptr.copy()
        self._Ax = np.where(data < 0, 1.0, 0.0)
        self._rows = m + len(bounded)
        self._l = np.concatenate([np.full(m, -np.inf), qp.lb[bounded]])
        self._u = np.concatenate([np.zeros(m), qp.ub[bounded]])
        self._P = sp.triu(qp.H_csc, format="csc")

    def _setup(self, update: QPUpdate) -> None:
        A = sp.csc_matrix((self._Ax.copy(), self._A_indices, self._A_indptr), shape=(self._rows, self.structure.n))
        self._prob = osqp.OSQP()
        try:
            self._prob.setup(self._P, update.g, A, self._l, self._u, **self.settings)
        except Exception as exc:  # osqp raises ValueError/OSQPException
            raise SolverError(f"osqp setup failed: {exc}") from exc
        self._version = update.G_version

    def solve(self, update: QPUpdate, warm_start=None) -> BackendResult:
        self._u[: self.structure.m] = update.h
        if self._prob is None or update.G_version != self._version:
            self._Ax[self._G_pos] = update.constraints.G_values
            if self._prob is None:
                self._setup(update)
            else:
                self._prob.update(Ax=self._Ax)
                self._version = update.G_version
        try:
            self._prob.update(q=update.g, u=self._u)
            if warm_start is not None:
                self._prob.warm_start(x=warm_start)
            res = self._prob.solve(raise_error=False)
        except Exception as exc:
            raise SolverError(f"osqp failed: {exc}") from exc
        status = res.info.status_val
        S = osqp.SolverStatus
        if status == S.OSQP_SOLVED:
            st = "optimal"
        elif status == S.OSQP_SOLVED_INACCURATE:
            st = "inaccurate"
        elif status == S.OSQP_MAX_ITER_REACHED:
            st = "max_iter"
        elif status == S.OSQP_TIME_LIMIT_REACHED:
            st = "time_limit"
        elif status in (S.OSQP_PRIMAL_INFEASIBLE, S.OSQP_PRIMAL_INFEASIBLE_INACCURATE):
            st = "infeasible"
        else:
            st = "error"
        z = np.array(res.x) if res.x is not None else None
        return BackendResult(z, st, int(res.info.iter))
