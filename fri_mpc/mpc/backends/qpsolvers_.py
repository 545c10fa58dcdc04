"""Any QP solver installed for ``qpsolvers`` (``solver="daqp"`` by default).

qpsolvers has no persistent workspace: each step builds a
``qpsolvers.Problem`` and solves it from scratch, warm-started with
``initvals`` where the solver supports it. Dense solvers get dense matrices,
sparse solvers CSC. Padded polygon rows (``0 z <= 1``) are left out; the
slack's bound ``s >= 0`` is the last row of ``G`` (no infinite bounds to
pass).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ...errors import SolverError
from ..qp import QPStructure, QPUpdate
from .base import Backend, BackendResult

try:
    import qpsolvers
except ImportError:  # pragma: no cover - qpsolvers is a core dependency
    qpsolvers = None

#: solver-specific keyword for a time limit in [s]
_TIME_LIMIT_KEY = {"osqp": "time_limit", "daqp": "time_limit", "proxqp": None, "clarabel": "time_limit", "piqp": None}
#: tight, comparable tolerances per solver
_DEFAULT_OPTIONS = {
    # raise_error: say it (False: a failed solve is a status, not an exception), as osqp's
    # PendingDeprecationWarning asks; qpsolvers passes it on to OSQP.solve
    "osqp": {"eps_abs": 1e-6, "eps_rel": 1e-6, "polishing": True, "max_iter": 10000, "raise_error": False},
    "proxqp": {"eps_abs": 1e-7, "eps_rel": 0.0, "max_iter": 2000},  # absolute: the gradient here is O(1e4)
    "clarabel": {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9},
    "piqp": {"eps_abs": 1e-9, "eps_rel": 1e-9},
}


class QPSolversBackend(Backend):
    name = "qpsolvers"
    default_solver = "daqp"

    @classmethod
    def installed_solvers(cls) -> list[str]:
        return sorted(qpsolvers.available_solvers) if qpsolvers is not None else []

    def __init__(self, qp: QPStructure, solver: str = "daqp", time_limit_s: float = 0.0, options=None) -> None:
        super().__init__(qp, solver, time_limit_s, options)
        self._dense = solver not in qpsolvers.sparse_solvers
        self._H = np.array(qp.H) if self._dense else qp.H_csc.copy()  # own copies: solvers may want writable buffers
        self._kwargs = {**_DEFAULT_OPTIONS.get(solver, {}), **self.options}
        key = _TIME_LIMIT_KEY.get(solver)
        if self.time_limit_s > 0 and key:
            self._kwargs[key] = self.time_limit_s
        self._version = None

    def solve(self, update: QPUpdate, warm_start=None) -> BackendResult:
        qp = self.structure
        if update.G_version != self._version:
            self._rows = np.nonzero(~update.constraints.padded)[0]
            bounded = np.nonzero(np.isfinite(qp.lb))[0]  # the slack, lb = 0
            G = sp.vstack([update.G_csc(qp)[self._rows], -sp.eye(qp.n, format="csr")[bounded]], format="csc")
            self._G = G.toarray() if self._dense else G
            self._h = np.concatenate([np.zeros(len(self._rows)), -qp.lb[bounded]])
            self._version = update.G_version
        self._h[: len(self._rows)] = update.h[self._rows]
        problem = qpsolvers.Problem(self._H, update.g, self._G, self._h)
        try:
            sol = qpsolvers.solve_problem(problem, solver=self.solver, initvals=warm_start, **self._kwargs)
        except Exception as exc:  # qpsolvers raises its own errors, solvers theirs
            raise SolverError(f"qpsolvers/{self.solver} failed: {exc}") from exc
        if not sol.found or sol.x is None:
            text = str((sol.extras or {}).get("info", (sol.extras or {}).get("status", ""))).upper()
            status = "max_iter" if "MAX_ITER" in text else ("time_limit" if "TIME" in text else "error")
            return BackendResult(None, status, -1)
        iters = -1
        extras = sol.extras or {}
        for key in ("iter", "iterations", "iter_count"):
            if key in extras:
                iters = int(extras[key])
        info = extras.get("info")
        if info is not None and hasattr(info, "iter"):
            iters = int(info.iter)
        return BackendResult(np.asarray(sol.x, dtype=float), "optimal", iters)
