"""DAQP through its persistent ``daqp.Model`` workspace.

DAQP is a dual active-set solver for dense QPs. ``setup`` factors ``H`` and
forms ``M = A R^{-1}`` once; each step ``update(f=, bupper=)`` only refreshes
the vectors of its least-distance problem (no refactorisation), and the
active set of the previous solve is the warm start. Like every dual active
set method it starts from the unconstrained minimiser.

Rows passed to DAQP. Its set-up cost grows with the number of general rows
(``M = A R^{-1}`` is formed for every row) and so does its per-step cost
(``M v``), so the same QP is handed over in its cheapest form: a polygon row
with an axis-aligned normal (every edge of the NAO soles and of their
side-by-side hull) *is* a bound on ``px_k`` or ``py_k`` and goes in as a DAQP
simple bound; only the other polygon rows (the diagonal edges of a rotated
foot or of a staggered double-support hull) and the terminal rows stay
general. Padding rows (``0 z <= 1``, never active) are left out.

When the polygon window changes, the workspace is updated in place when the
number of general rows is the same, else set up again. Infinite bounds are
DAQP's ``1e30``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ...errors import SolverError
from ..qp import QPStructure, QPUpdate
from .base import Backend, BackendResult

try:
    import daqp
except ImportError:  # pragma: no cover - daqp is a core dependency
    daqp = None

DAQP_INF = 1e30
_EXITFLAGS = {
    1: "optimal",
    2: "optimal",  # soft optimal: this QP has no soft rows
    -1: "infeasible",
    -2: "error",  # cycling
    -3: "error",  # unbounded
    -4: "max_iter",
    -5: "error",  # non-convex
    -6: "error",  # overdetermined initial active set
    -7: "time_limit",
}
_AXIS_TOL = 1e-12


def split_rows(poly_A: np.ndarray, poly_b: np.ndarray):
    """Split polygon rows into variable bounds (axis-aligned normals) and general rows.

    ``poly_A (N, R, 2)``, ``poly_b (N, R)``: the padded half-planes of samples
    ``0..N-1``. Returns ``(lower (N, 2), upper (N, 2), general (N, R) bool)``:
    a row with normal ``(+-1, 0)`` or ``(0, +-1)`` is the bound
    ``+-p_axis <= b`` (the tightest one per side is kept, a missing side is
    infinite); ``general`` marks the other real rows. Padding rows are neither.
    """
    a = poly_A
    pad = np.all(a == 0.0, axis=-1)
    ax_x = (np.abs(np.abs(a[..., 0]) - 1.0) <= _AXIS_TOL) & (np.abs(a[..., 1]) <= _AXIS_TOL)
    ax_y = (np.abs(np.abs(a[..., 1]) - 1.0) <= _AXIS_TOL) & (np.abs(a[..., 0]) <= _AXIS_TOL)
    N = a.shape[0]
    lower = np.full((N, 2), -DAQP_INF)
    upper = np.full((N, 2), DAQP_INF)
    for axis, sel in ((0, ax_x), (1, ax_y)):
        sign = np.sign(a[..., axis])
        up = np.where(sel & (sign > 0), poly_b, np.inf).min(axis=1)
        lo = np.where(sel & (sign < 0), -poly_b, -np.inf).max(axis=1)
        upper[:, axis] = np.minimum(up, DAQP_INF)
        lower[:, axis] = np.maximum(lo, -DAQP_INF)
    return lower, upper, ~(pad | ax_x | ax_y)


class DAQPBackend(Backend):
    name = "daqp"
    default_solver = "daqp"

    @classmethod
    def installed_solvers(cls) -> list[str]:
        return ["daqp"] if daqp is not None else []

    def __init__(self, qp: QPStructure, solver: str = "daqp", time_limit_s: float = 0.0, options=None) -> None:
        super().__init__(qp, solver, time_limit_s, options)
        self._model = None
        self._version = None
        self._shape = None
        self._H = np.array(qp.H, order="C")  # daqp wants a writable buffer; the shared H is read-only
        self._lb_vars = np.clip(qp.lb, -DAQP_INF, DAQP_INF)
        self._ub_vars = np.clip(qp.ub, -DAQP_INF, DAQP_INF)
        self.general_polygon_rows = 0

    def _structure(self, cons):
        """General rows (indices into ``h``), their matrix, and the simple bounds of the window ``cons``."""
        qp = self.structure
        N, R = qp.horizon, qp.rows
        A, b = cons.poly_A, cons.poly_b
        lo, up, general = split_rows(A[:N], b[:N])
        lb, ub = self._lb_vars.copy(), self._ub_vars.copy()
        lb[:N], lb[N : 2 * N] = lo[:, 0], lo[:, 1]
        ub[:N], ub[N : 2 * N] = up[:, 0], up[:, 1]
        keep = ~cons.padded
        keep[: N * R] = general.ravel()  # axis-aligned polygon rows are simple bounds now
        rows = np.nonzero(keep)[0]
        G = sp.csc_matrix((cons.G_values, qp.G_indices, qp.G_indptr), shape=(qp.m, qp.n))[rows].toarray()
        return int(general.sum()), rows, np.ascontiguousarray(G), lb, ub

    def _settings(self) -> dict:
        s = dict(self.options)
        if self.time_limit_s > 0:
            s["time_limit"] = self.time_limit_s
        return s

    def solve(self, update: QPUpdate, warm_start=None) -> BackendResult:
        n = self.structure.n
        try:
            if self._model is None or update.G_version != self._version:
                self.general_polygon_rows, rows, G, lb, ub = self._structure(update.constraints)
                bu = np.concatenate([ub, update.h[rows]])
                bl = np.concatenate([lb, np.full(len(rows), -DAQP_INF)])
                shape = len(rows)
                if self._model is not None and shape == self._shape:
                    flag = self._model.update(A=G, f=update.g, bupper=bu, blower=bl)
                else:
                    self._model = daqp.Model()
                    flag, _ = self._model.setup(self._H, update.g, G, bu, bl)
                    if self._settings():
                        self._model.settings = self._settings()
                if flag < 0:
                    raise SolverError(f"daqp setup failed with exit flag {flag}")
                self._rows, self._version, self._shape, self._bu = rows, update.G_version, shape, bu
            else:
                self._bu[n:] = update.h[self._rows]
                flag = self._model.update(f=update.g, bupper=self._bu)
                if flag < 0:
                    raise SolverError(f"daqp update failed with exit flag {flag}")
            x, _, exitflag, info = self._model.solve()
        except SolverError:
            raise
        except Exception as exc:
            raise SolverError(f"daqp failed: {exc}") from exc
        st = _EXITFLAGS.get(int(exitflag), "error")
        lam = info.get("lam")
        active = None
        if lam is not None:  # simple bounds first (the slack's own bound does not count), then rows
            active = int(np.count_nonzero(lam[: 2 * self.structure.horizon]) + np.count_nonzero(lam[n:]))
        return BackendResult(np.array(x) if st == "optimal" else None, st, int(info.get("iterations", -1)), active)
