"""DAQP through its persistent ``daqp.Model`` workspace.

DAQP is a dual active-set solver for dense QPs. ``setup`` factors ``H`` and
forms ``M = A R^{-1}`` once; each step ``update(f=, bupper=)`` only refreshes
the vectors of its least-distance problem (no refactorisation), and the
active set of the previous solve is the warm start. Like every dual active
set method it starts from the unconstrained minimiser.

Rows passed to DAQP. Its cost grows with the number of general rows: every
``update(A=)`` re-forms ``M = A R^{-1}``, about 15 us per row at N = 100
(0.64 ms for the 40 diagonal rows of a walk's window, measured), and the
polygon window of a walk changes every MPC period (a footstep boundary
crosses a sample). So the QP is handed over in its cheapest form:

- a polygon row with an axis-aligned normal (every edge of the NAO soles and
  of their side-by-side hull) *is* a bound on ``px_k`` or ``py_k`` and goes
  in as a DAQP simple bound (no row at all);
- the terminal rows are always general rows;
- the other polygon rows (the diagonal edges of a rotated foot or of a
  staggered double-support hull) are *candidates*: only those in a small
  working set are given to DAQP. After each solve every candidate is checked
  at the solution; a violated one (by more than DAQP's own ``primal_tol``)
  joins the working set and the QP is solved again, warm. The answer is
  therefore the optimum of the full QP: it solves a relaxation and satisfies
  every row it left out (KKT with zero multipliers on them). Rows active at
  the last solution are kept in the set; the set lives in a fixed number of
  slots (unused slots are ``0 z <= 1e30``), so that a change of the window
  is an ``update(A=)``, never a new ``setup`` (which refactors ``H``: 3-12 ms).

Padding rows (``0 z <= 1``, never active) are left out. Infinite bounds are
DAQP's ``1e30``. The rows come from the update's
:meth:`~fri_mpc.mpc.qp.ConstraintWindow.dense_rows` (numpy, from the
half-planes; building them through CasADi and scipy took 1.1 ms per change).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ...daqp_codes import DAQP_INF, exit_status
from ...errors import SolverError
from ..qp import QPStructure, QPUpdate
from .base import Backend, BackendResult

try:
    import daqp
except ImportError:  # pragma: no cover - daqp is a core dependency
    daqp = None

_AXIS_TOL = 1e-12


def split_polygon(A_k: np.ndarray, b_k: np.ndarray):
    """Split one sample's padded half-planes into variable bounds (axis-aligned normals) and general rows.

    ``A_k (R, 2)``, ``b_k (R,)``. Returns ``(lower (2,), upper (2,), general
    (R,) bool)``: a row with normal ``(+-1, 0)`` or ``(0, +-1)`` is the bound
    ``+-p_axis <= b`` (the tightest one per side is kept, a missing side is
    DAQP's infinity); ``general`` marks the other real rows. Padding rows
    (``0 p <= 1``) are neither. A loop over at most ``R`` plain floats: at a
    window change it runs once per new polygon, where a vectorised version
    cost 44 us.
    """
    lower, upper = [-DAQP_INF, -DAQP_INF], [DAQP_INF, DAQP_INF]
    general = np.zeros(len(b_k), dtype=bool)
    for r, ((a0, a1), b) in enumerate(zip(A_k.tolist(), b_k.tolist())):
        if a0 == 0.0 and a1 == 0.0:  # padding
            continue
        if abs(abs(a0) - 1.0) <= _AXIS_TOL and abs(a1) <= _AXIS_TOL:
            axis, sign = 0, a0
        elif abs(abs(a1) - 1.0) <= _AXIS_TOL and abs(a0) <= _AXIS_TOL:
            axis, sign = 1, a1
        else:
            general[r] = True
            continue
        if sign > 0:
            upper[axis] = min(upper[axis], b)
        else:
            lower[axis] = max(lower[axis], -b)
    return np.array(lower), np.array(upper), general


#: granularity of the time limit handed to DAQP, in [s] (:meth:`DAQPBackend.set_time_limit`)
TIME_LIMIT_STEP_S = 50e-6


def rounded_time_limit_s(time_limit_s: float) -> float:
    """A time limit for DAQP's settings, in [s]: rounded down to :data:`TIME_LIMIT_STEP_S`, at least one step (0 stays
    0: none), so that a limit that varies by microseconds from call to call leaves the settings as they are."""
    if time_limit_s > 0:
        return max(math.floor(time_limit_s / TIME_LIMIT_STEP_S) * TIME_LIMIT_STEP_S, TIME_LIMIT_STEP_S)
    return time_limit_s
#: working-set slots for diagonal polygon rows beyond the terminal rows (grown when full)
CANDIDATE_SLOTS = 8
#: a candidate this close to its edge at a solution with violated rows joins the set too, in [m]
#: (the next round's plan moves; adding its near neighbours saves rounds)
NEAR_M = 1e-3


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
        self._slots = 0
        self._H = np.array(qp.H, order="C")  # daqp wants a writable buffer; the shared H is read-only
        self._lb_vars = np.clip(qp.lb, -DAQP_INF, DAQP_INF)
        self._ub_vars = np.clip(qp.ub, -DAQP_INF, DAQP_INF)
        self._tol = float(self.options.get("primal_tol", 1e-6))
        self._time_limit = self.time_limit_s
        self.general_polygon_rows = 0  # candidates in the current window
        self.rounds = 0  # solves in the last call (1: the working set was enough)
        self._keep = np.zeros(0, dtype=np.int64)  # candidate rows active at the last solution
        self._split_cache: dict[bytes, tuple] = {}
        self._loaded = None  # (terminal normals, working set) whose rows DAQP holds now

    def _settings(self) -> dict:
        s = dict(self.options)
        if self._time_limit > 0:
            s["time_limit"] = self._time_limit
        return s

    def _split_one(self, A_k: np.ndarray, b_k: np.ndarray):
        """:func:`split_polygon`, cached per distinct polygon (a walk's window holds a handful)."""
        key = A_k.tobytes() + b_k.tobytes()
        hit = self._split_cache.get(key)
        if hit is None:
            hit = self._split_cache[key] = split_polygon(A_k, b_k)
            if len(self._split_cache) > 256:  # a schedule with many polygons: keep memory bounded
                self._split_cache.clear()
        return hit

    def _window(self, cons) -> None:
        """Bounds, terminal rows and candidates of a new polygon window.

        The window is piecewise constant over the samples (one polygon per
        support phase), so it is split once per run of equal samples, with a
        cache per distinct polygon, and the runs are found on plain ints: a
        handful of small operations instead of vectorised ones over all
        ``N R`` rows (280 us, measured). This runs on every window change (a
        walk changes its window every MPC period); before these loops it took
        90 us on the soak's median change and 265 us on its slowest, which were
        most of its steps over 0.5 ms.
        """
        qp = self.structure
        N, R = qp.horizon, qp.rows
        A, b = cons.poly_A, cons.poly_b
        ids = cons.sample_ids
        if ids is not None:  # equal polygon ids: equal half-planes; sample 0 keeps the full polygon (no reserve)
            idl = ids.tolist()
            starts = [0, 1] + [k for k in range(2, N) if idl[k] != idl[k - 1]]
        else:
            change = np.any(A[1:N] != A[: N - 1], axis=(1, 2)) | np.any(b[1:N] != b[: N - 1], axis=1)
            starts = [0] + (np.flatnonzero(change) + 1).tolist()
        lo, up = np.empty((N, 2)), np.empty((N, 2))
        general = np.empty((N, R), dtype=bool)
        for k0, k1 in zip(starts, starts[1:] + [N]):
            lo[k0:k1], up[k0:k1], general[k0:k1] = self._split_one(A[k0], b[k0])
        lb, ub = self._lb_vars.copy(), self._ub_vars.copy()
        lb[:N], lb[N : 2 * N] = lo[:, 0], lo[:, 1]
        ub[:N], ub[N : 2 * N] = up[:, 0], up[:, 1]
        self._lb, self._ub = lb, ub
        self._terminal = N * R + np.flatnonzero(~cons.padded[N * R :])
        self._cand = np.flatnonzero(general.ravel())
        self._cand_G = None  # their rows of G, built when one first joins the working set
        if len(self._cand):
            self._cand_k = self._cand // R  # sample of each candidate (its px is z[k], py is z[N + k])
            self._cand_a = A[self._cand_k, self._cand % R]
        self.general_polygon_rows = len(self._cand)
        self._cons = cons
        self._version = cons.version
        # keep the candidates that were active before (same row index: a warm guess, checked anyway)
        self._work = np.intersect1d(self._keep, self._cand) if len(self._keep) else self._keep

    def _load(self, update: QPUpdate) -> None:
        """Hand DAQP the bounds and the rows of the working set (update in place when they fit the slots)."""
        qp, n = self.structure, self.structure.n
        rows = np.concatenate([self._terminal, self._work])
        need = len(rows)
        grow = need > self._slots
        if grow:
            self._slots = max(need, len(self._terminal) + CANDIDATE_SLOTS, 2 * self._slots)
        S = self._slots
        # the rows DAQP holds depend only on the terminal polygon and the working set: when
        # neither changed (the usual window change: a boundary crossed an inner sample), only
        # the bounds move and M = A R^-1 is not formed again
        N = qp.horizon
        key = (self._cons.poly_A[N].tobytes(), rows.tobytes()) if not len(self._work) else None
        same_rows = key is not None and key == self._loaded and not grow
        self._loaded = key
        if not same_rows:
            G = np.zeros((S, n))
            G[: len(self._terminal)] = self._cons.dense_rows(self._terminal)
            if len(self._work):
                if self._cand_G is None:
                    self._cand_G = self._cons.dense_rows(self._cand)
                G[len(self._terminal) : need] = self._cand_G[np.searchsorted(self._cand, self._work)]
        bu = np.full(n + S, DAQP_INF)
        bu[:n] = self._ub
        bu[n : n + need] = update.h[rows]
        bl = np.full(n + S, -DAQP_INF)
        bl[:n] = self._lb
        self._rows, self._bu, self._need = rows, bu, need
        if self._model is None or grow:
            self._model = daqp.Model()
            flag, _ = self._model.setup(self._H, update.g, G, bu, bl)
            if self._settings():
                self._model.settings = self._settings()
            if flag < 0:
                raise SolverError(f"daqp setup failed with exit flag {flag}")
        else:
            if same_rows:
                flag = self._model.update(f=update.g, bupper=bu, blower=bl)
            else:
                flag = self._model.update(A=G, f=update.g, bupper=bu, blower=bl)
            if flag < 0:
                raise SolverError(f"daqp update failed with exit flag {flag}")

    def set_time_limit(self, time_limit_s: float) -> None:
        """Time limit of the next solves, in [s] (0: none), rounded down to 50 us.

        The controller passes the time left to its deadline, which differs by
        a few microseconds from step to step; rounded down it stays the same
        and DAQP's settings are not rewritten every step (0.6 us). The solver
        may then stop up to 50 us before the deadline; with less than 50 us
        left the limit is 50 us (zero would mean none), and the controller
        abandons the late answer as it does any other.
        """
        time_limit_s = rounded_time_limit_s(time_limit_s)
        if time_limit_s != self._time_limit:
            self._time_limit = float(time_limit_s)
            if self._model is not None:
                self._model.settings = {"time_limit": self._time_limit}

    def solve(self, update: QPUpdate, warm_start=None) -> BackendResult:
        n = self.structure.n
        iters = 0
        # the time limit bounds the whole call, not each round: past it no new round starts after the first added
        # rows (so every call makes progress; the rows loaded stay, and the next call goes on from them)
        stop_ns = time.perf_counter_ns() + int(self._time_limit * 1e9) if self._time_limit > 0 else None
        cut = False
        try:
            if self._model is None or update.G_version != self._version:
                self._window(update.constraints)
                self._load(update)
            else:
                self._bu[n : n + self._need] = update.h[self._rows]
                flag = self._model.update(f=update.g, bupper=self._bu)
                if flag < 0:
                    raise SolverError(f"daqp update failed with exit flag {flag}")
            self.rounds = 0
            while True:  # ends: every round adds a candidate row, and there are finitely many
                self.rounds += 1
                x, _, exitflag, info = self._model.solve()
                iters += int(info.get("iterations", 0))
                st = exit_status(exitflag)
                if st != "optimal" or not len(self._cand):
                    break
                N = self.structure.horizon
                p = np.column_stack([x[self._cand_k], x[N + self._cand_k]])
                resid = np.einsum("ij,ij->i", self._cand_a, p) - update.h[self._cand]
                if not np.any(resid > self._tol):
                    break
                if stop_ns is not None and self.rounds > 1 and time.perf_counter_ns() >= stop_ns:
                    st, cut = "time_limit", True  # the next call's first (warm) solve finds these rows again
                    break
                self._work = np.union1d(self._work, self._cand[resid > -NEAR_M])
                self._load(update)
        except SolverError:
            raise
        except Exception as exc:
            raise SolverError(f"daqp failed: {exc}") from exc
        lam = info.get("lam")
        active = None
        if lam is not None and not cut:  # simple bounds first (the slack's own bound does not count), then rows;
            # not after a cut: those multipliers belong to a relaxation
            row_lam = lam[n : n + self._need]
            active = int(np.count_nonzero(lam[: 2 * self.structure.horizon]) + np.count_nonzero(row_lam))
            on = row_lam[len(self._terminal) :] != 0
            self._keep = self._work[on] if len(self._work) else self._keep[:0]
        return BackendResult(x if st == "optimal" else None, st, iters, active)  # DAQP returns a new array each solve
