"""The per-step workspace of the condensed QP: the polygon window, this step's parameters, ``g`` and ``h``.

:class:`CondensedQP` holds what changes from step to step on top of a shared
:class:`~fri_mpc.mpc.structure.QPStructure`; its :meth:`CondensedQP.update`
(a :class:`QPUpdate`) is all a backend reads each step. The polygon rows in
force are a :class:`ConstraintWindow`, a new one per change of the window.
See :mod:`fri_mpc.mpc.qp` for the cheap update and the fast path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .polygons import PAD_OFFSET_M, polygon_table
from .problem import MPCProblem
from .structure import QPStructure, structure_of


class ConstraintWindow:
    """The polygon rows of the QP for one polygon window (immutable; a new one per change).

    Attributes
    ----------
    version:
        Counter that increases whenever the polygon window changes: a backend
        that caches a factorisation of ``G`` refreshes it when this changes.
    poly_A, poly_b:
        The padded half-planes of samples ``0..N`` as used in the QP:
        ``(N+1, R, 2)`` and ``(N+1, R)``, ``b`` tightened by the CoP reserve
        on samples ``1..N-1`` (read-only arrays).
    padded:
        ``(m,)`` mask of the rows that are padding (``0 z <= 1``, never active).
    """

    def __init__(self, version: int, poly_A: np.ndarray, poly_b: np.ndarray, structure: "QPStructure",
                 padded: np.ndarray | None = None, sample_ids: np.ndarray | None = None) -> None:
        self.version = version
        self._structure = structure
        self.poly_A, self.poly_b = poly_A, poly_b
        poly_A.setflags(write=False)
        poly_b.setflags(write=False)
        self.padded = np.all(poly_A == 0.0, axis=-1).ravel() if padded is None else padded
        self.padded.setflags(write=False)
        #: ``(N+1,)`` polygon id of each sample when known (equal ids: equal half-planes), else ``None``
        self.sample_ids = sample_ids
        self._values = None

    @property
    def G_values(self) -> np.ndarray:
        """Nonzeros of ``G`` (CSC order of :attr:`QPStructure.G_indices`), computed on first use."""
        if self._values is None:
            self._values = self._structure.G_values_of(self.poly_A, self.poly_b)
            self._values.setflags(write=False)
        return self._values

    def dense_rows(self, rows: np.ndarray) -> np.ndarray:
        """Rows ``rows`` of ``G`` as a dense ``(len(rows), n)`` array, built from the half-planes.

        The same numbers as :attr:`G_values` (a test checks it) without a
        CasADi evaluation: a polygon row ``r`` of sample ``k`` is
        ``A_kr . (px_k, py_k)``; a terminal row is ``A_Nr . q_N`` with
        ``q_N = cq . p_axis + ...`` per axis, minus ``e^{w N T}`` times the slack.
        """
        st = self._structure
        N, R = st.horizon, st.rows
        rows = np.asarray(rows, dtype=np.int64)
        out = np.zeros((len(rows), st.n))
        poly = rows < N * R
        i, k = np.nonzero(poly)[0], rows[poly] // R
        a = self.poly_A[k, rows[poly] % R]
        out[i, k] = a[:, 0]
        out[i, N + k] = a[:, 1]
        term = ~poly
        if np.any(term):
            a = self.poly_A[N, rows[term] - N * R]
            out[np.ix_(term, np.arange(N))] = a[:, :1] * st._cq
            out[np.ix_(term, np.arange(N, 2 * N))] = a[:, 1:] * st._cq
            out[term, 2 * N] = -st.terminal_growth
        return out


@dataclass(frozen=True)
class QPUpdate:
    """Numeric data of one step: everything a backend needs beyond the constant :class:`QPStructure`.

    Attributes
    ----------
    g:
        Gradient ``(n,)``.
    h:
        Upper bounds of the constraint rows ``(m,)``.
    constraints:
        The polygon rows in force (``G``'s values, the half-planes, the
        padding mask); the same object for as long as the window is unchanged.
    """

    g: np.ndarray
    h: np.ndarray
    constraints: ConstraintWindow

    @property
    def G_version(self) -> int:
        """Version of :attr:`constraints` (changes exactly when ``G`` does)."""
        return self.constraints.version

    def G_csc(self, structure: "QPStructure") -> sp.csc_matrix:
        """``G`` as a CSC matrix (explicit zeros kept) on ``structure``'s sparsity."""
        return sp.csc_matrix(
            (self.constraints.G_values.copy(), structure.G_indices, structure.G_indptr), shape=(structure.m, structure.n)
        )


class CondensedQP:
    """The QP of one :class:`MPCProblem` with its own per-step workspace (see :func:`build_qp`).

    The constant data (:attr:`structure`, a :class:`QPStructure`) is built
    once per distinct problem and shared; this object holds only what changes
    from step to step: the polygon window and the prepared parameters. Its
    :meth:`update` is the only thing a backend reads each step.

    Attributes
    ----------
    structure:
        The shared constant part (``H``, bounds, sparsity of ``G``, maps).
    problem, layout, horizon, rows, n, m, H, H_csc, G_indptr, G_indices, lb, ub, functions, hessian_condition:
        Those of :attr:`structure`, for convenience.
    """

    def __init__(self, problem: MPCProblem) -> None:
        st = self.structure = structure_of(problem)
        self.problem, self.layout = st.problem, st.layout
        self.horizon, self.rows, self.n, self.m = st.horizon, st.rows, st.n, st.m
        self.H, self.H_csc, self.lb, self.ub = st.H, st.H_csc, st.lb, st.ub
        self.G_indptr, self.G_indices = st.G_indptr, st.G_indices
        self.functions, self.hessian_condition = st.functions, st.hessian_condition
        self._Q1T, self._g_slack, self._cq, self._dq3, self._K_ext = st._Q1T, st._g_slack, st._cq, st._dq3, st._K_ext
        self._reserve = problem.cop_reserve_m
        N, R = self.horizon, self.rows
        self._Theta = np.zeros((3 * N + 4, 2))
        self._h = np.empty(self.m)
        self._G_version = 0
        self._constraints: ConstraintWindow | None = None
        self._poly_token = None
        self._poly_A = np.zeros((N + 1, R, 2))
        self._poly_b = np.full((N + 1, R), PAD_OFFSET_M)
        self._check_At = self._check_B = None
        self._check_buf = np.empty((N + 1, R))  # [cops; q_N] @ A0' - b of the fast path's check
        self._q_free = None  # dq3 @ Theta[:N + 3] of the prepared step, once update() has formed it

    # ------------------------------------------------------------------
    # the polygon window
    # ------------------------------------------------------------------

    def set_polygons(self, poly_A, poly_b, token=None, uniform: bool | None = None, reserve_m=None) -> bool:
        """Set the polygon window; return whether it changed.

        Parameters
        ----------
        poly_A, poly_b:
            Padded half-planes of samples ``0..N``: ``(N+1, R, 2)``, ``(N+1, R)``.
        token:
            Any value that is equal exactly when the window is (e.g. the
            polygon ids); when given and unchanged, nothing is compared.
        uniform:
            Whether all samples share the normals ``A`` (computed when not given).
        reserve_m:
            ``(N+1,)`` CoP reserve of each sample's polygon, in [m] (default:
            the problem's ``cop_reserve_m``). Samples ``1..N-1`` are tightened
            by it: ``b_k - reserve_k`` on every real (non-padding) row; sample
            0 (the CoP applied now) and the terminal keep the full polygon.
            Each is capped at half its polygon's inradius
            (:func:`~fri_mpc.mpc.polygons.polygon_table`, the rule the
            horizon window follows too), so a small polygon is never
            tightened to nothing.
        """
        if self._G_version and token is not None and token == self._poly_token:
            return False
        if self._G_version and token is None:
            if np.array_equal(poly_A, self._poly_A) and np.array_equal(poly_b, self._poly_b_full):
                return False
        N, R = self.horizon, self.rows
        A = np.array(poly_A, dtype=float).reshape(N + 1, R, 2)
        b_full = np.array(poly_b, dtype=float).reshape(N + 1, R)
        b = b_full.copy()
        reserve = self._reserve if reserve_m is None else np.asarray(reserve_m, dtype=float)[1:N]
        b[1:N] = polygon_table(A[1:N], b_full[1:N], reserve)[1]  # capped at half of each polygon's inradius
        if uniform is None:
            uniform = bool(np.all(A == A[0]))
        self._install(token, A, b, b_full, uniform)
        return True

    def set_window(self, window) -> bool:
        """:meth:`set_polygons` from a :class:`~fri_mpc.mpc.window.Window`; return whether it changed.

        A window from :class:`~fri_mpc.mpc.window.HorizonWindow` brings the
        tightened offsets and the padding mask, read off its per-polygon tables
        (the same numbers :meth:`set_polygons` computes); its arrays are
        read-only and are used without a copy. Another window goes through
        :meth:`set_polygons`.
        """
        token = window.poly_token
        if self._G_version and token is not None and token == self._poly_token:
            return False
        if window.poly_b_used is None:
            return self.set_polygons(window.poly_A, window.poly_b, token, window.uniform, window.reserve_m)
        self._install(token, window.poly_A, window.poly_b_used, window.poly_b, window.uniform, window.padded,
                      window.sample_ids)
        return True

    def _install(self, token, A, b, b_full, uniform: bool, padded=None, sample_ids=None) -> None:
        """Make ``A``, ``b`` (tightened) the polygon window: fast-path check data, ``h``'s rows, a new ``G`` version."""
        N, R = self.horizon, self.rows
        self._poly_token = token
        self._poly_A, self._poly_b, self._poly_b_full = A, b, b_full
        self._uniform = uniform
        if uniform:  # one check for every row of the fast path: [cops; q_N] @ A0' <= b
            self._check_At = np.ascontiguousarray(A[0].T)
            self._check_B = b
        else:  # per-sample normals, per axis: A[k, r, 0] px_k + A[k, r, 1] py_k <= b[k, r]
            self._A0, self._A1 = np.ascontiguousarray(A[:, :, 0]), np.ascontiguousarray(A[:, :, 1])
        self._h[: N * R] = b[:-1].ravel()
        self._G_version += 1
        self._constraints = ConstraintWindow(self._G_version, A, b, self.structure, padded, sample_ids)

    @property
    def polygon_window(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` as used in the QP (``b`` tightened on samples ``1..N-1``)."""
        return self._poly_A, self._poly_b

    @property
    def G_version(self) -> int:
        return self._G_version

    # ------------------------------------------------------------------
    # per-step numerics
    # ------------------------------------------------------------------

    def prepare(self, x0, dhat, cop_prev, fri_ref, dcm_ref) -> np.ndarray:
        """Stack this step's parameters per axis (``Theta``, ``(3N + 4, 2)``); ``dhat``: ``(2,)`` or ``(N + 1, 2)``.

        Call before :meth:`unconstrained`, :meth:`update`,
        :meth:`terminal_capture_point`.
        """
        T = self._Theta
        N = self.horizon
        self._q_free = None
        T[0] = x0[:2]
        T[1] = x0[2:]
        T[2 : N + 3] = dhat  # (2,): held over the horizon; (N + 1, 2): a forecast
        T[N + 3] = cop_prev
        T[N + 4 : 2 * N + 4] = fri_ref
        T[2 * N + 4 :] = dcm_ref
        return T

    def prepare_window(self, com_m, com_velocity_mps, dhat, cop_prev, window) -> np.ndarray:
        """:meth:`prepare` from the state's two halves and a :class:`~fri_mpc.mpc.window.Window`.

        The same parameters; the window's FRI reference is copied from its
        sample 0 and its (strided) samples ``1..N-1`` without being joined first.
        """
        T = self._Theta
        N = self.horizon
        self._q_free = None
        T[0] = com_m
        T[1] = com_velocity_mps
        T[2 : N + 3] = dhat
        T[N + 3] = cop_prev
        T[N + 4] = window.fri_head_m
        T[N + 5 : 2 * N + 4] = window.fri_tail_m
        T[2 * N + 4 :] = window.dcm_ref_m
        return T

    def theta(self, x0, dhat, cop_prev, fri_ref, dcm_ref) -> np.ndarray:
        """Flat ``theta`` for the CasADi Functions (current polygon window)."""
        return self.layout.pack(x0, fri_ref, dcm_ref, dhat, cop_prev, self._poly_A, self._poly_b)

    def theta_of_stack(self, stack: np.ndarray, poly_A: np.ndarray, poly_b: np.ndarray) -> np.ndarray:
        """Flat ``theta`` from a per-axis stack ``Theta`` (:meth:`prepare`) and a polygon window."""
        N = self.horizon
        x0 = np.concatenate([stack[0], stack[1]])
        return self.layout.pack(x0, stack[N + 4 : 2 * N + 4], stack[2 * N + 4 :], stack[2 : N + 3], stack[N + 3],
                                poly_A, poly_b)

    def unconstrained(self):
        """Fast path: ``(cops (N, 2), q_N (2,), feasible)`` of the unconstrained minimiser, ``s = 0``.

        ``feasible`` is True when it satisfies every polygon row and the
        terminal rows with zero slack: it is then the exact optimum. The
        returned arrays are views of a new array (safe to keep).
        """
        P = self._K_ext @ self._Theta  # [cops (N rows); q_N]
        N = self.horizon
        if self._uniform:
            r = self._check_buf
            np.dot(P, self._check_At, out=r)
            r -= self._check_B
            ok = r.max() <= 0.0
        else:
            ok = (self._A0 * P[:, :1] + self._A1 * P[:, 1:] - self._poly_b).max() <= 0.0
        return P[:N], P[N], bool(ok)

    def update(self) -> QPUpdate:
        """Numeric ``g`` and ``h`` of the prepared step."""
        N, R = self.horizon, self.rows
        T = self._Theta
        g = np.empty(self.n)
        np.matmul(T.T, self._Q1T, out=g[: 2 * N].reshape(2, N))  # [g_x (N), g_y (N)]
        g[2 * N] = self._g_slack
        h = self._h
        self._q_free = q = self._dq3 @ T[: N + 3]  # the capture point's part that does not depend on the plan
        h[N * R :] = self._poly_b[-1] - self._poly_A[-1] @ q
        return QPUpdate(g, h.copy(), self._constraints)

    def terminal_capture_point(self, cops: np.ndarray) -> np.ndarray:
        """``q_N = xi_N + d_term / w2`` of ``cops`` under the prepared step, in [m]."""
        q = self._q_free
        if q is None:
            q = self._dq3 @ self._Theta[: self.horizon + 3]
        return self._cq @ cops + q

    # ------------------------------------------------------------------
    # constraint matrix and helpers
    # ------------------------------------------------------------------

    def G_values(self) -> np.ndarray:
        """Nonzeros of ``G`` (CSC order) for the current polygon window."""
        return self._constraints.G_values

    def G_csc(self) -> sp.csc_matrix:
        """``G`` for the current polygon window (explicit zeros kept)."""
        return sp.csc_matrix((self.G_values().copy(), self.G_indices, self.G_indptr), shape=(self.m, self.n))

    def padded_rows(self) -> np.ndarray:
        """Boolean mask of the rows that are padding in the current window (``0 z <= 1``)."""
        return self._constraints.padded

    def split(self, z: np.ndarray) -> tuple[np.ndarray, float]:
        """``(cops (N, 2), slack)`` from a decision vector (slack in present-time [m])."""
        N = self.horizon
        return z[: 2 * N].reshape(2, N).T, float(z[2 * N])

    def join(self, cops: np.ndarray, slack: float = 0.0) -> np.ndarray:
        """Decision vector from ``cops (N, 2)`` and the slack."""
        z = np.empty(self.n)
        z[: 2 * self.horizon] = cops.T.ravel()
        z[-1] = slack
        return z

    def objective(self, z: np.ndarray, theta: np.ndarray) -> float:
        """Full cost ``J`` (constant term included) through the CasADi Function."""
        return float(self.functions["objective"](z, theta))


def build_qp(problem: MPCProblem) -> CondensedQP:
    """A :class:`CondensedQP` for ``problem`` with its own workspace.

    The symbolic build (about 0.6 s at N = 100) is done once per distinct
    problem and cached (:class:`QPStructure`); each call builds a new
    workspace on it.
    """
    return CondensedQP(problem)
