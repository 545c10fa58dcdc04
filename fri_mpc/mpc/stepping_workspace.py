"""The stepping QP of fri_mpc/mpc/stepping.py, built once per shape and solved in a persistent DAQP workspace.

The QP of :func:`~fri_mpc.mpc.stepping.solve_step` changes from one control
period to the next only in its vectors, as long as the number of samples
before touchdown stays the same (every ``STEP_QP_PERIOD_S / T`` periods on a
swing). Everything else is a function of that count and of the polygons
relative to the stance ankle (stance sole, landed sole, reachable region),
which a swing does not change:

- the Hessian ``P`` (capture, CoP-rate, step and slack terms) and the rows
  ``G`` (the stance sole before touchdown, the landed sole relative to the
  landing after it, the reachable region, the soft terminal rows);
- the cost vector and the right-hand sides, which are affine in
  ``x = [q_0, a_0, p_prev]`` (the capture point now, the stance ankle, the
  CoP applied last; 6 numbers): ``c = C x + c_0``, ``h = H x + h_0``. The
  nominal landing ``f_nom`` (the region's point nearest the ankle) is the
  ankle plus a constant, the region being a translate of its relative
  polygon.

So :class:`SteppingQP` keeps one :class:`_Shape` (those matrices and a
``daqp.Model`` set up on them, which factors ``P`` and forms ``G P^{-1}``
once) per count, and each control period does two small matrix-vector
products and one ``update(f=, bupper=)`` before ``solve()``: no assembly
in Python and no refactorisation. The shapes of a run recur in every swing
(the count goes down one by one from lift-off), so after the first swing no
setup is done at all. Its answer is the same QP's optimum as
:func:`~fri_mpc.mpc.stepping.solve_step` (tests/stepping/test_stepping_qp.py
checks both routes against each other).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..daqp_codes import DAQP_INF, exit_status
from ..errors import SolverError
from ..support import SupportPolygon
from .backends.daqp_ import rounded_time_limit_s
from .stepping import SAMPLES_AFTER_TOUCHDOWN, STEP_QP_PERIOD_S, SteppingWeights, StepPlan, capture_matrices

try:
    import daqp
except ImportError:  # pragma: no cover - daqp is a core dependency
    daqp = None

#: touchdown times within this of a sample start are on it, in [s] (as in fri_mpc/mpc/stepping.py)
TIME_TOL_S = 1e-9
#: shapes kept at most (a run's swings use a handful; a bound in case a caller varies the polygons)
MAX_SHAPES = 64


def samples_before_touchdown(first_period_s: float, time_to_touchdown_s: float) -> int:
    """Samples of the stepping QP whose CoP acts on the stance sole (at least 1), as in ``solve_step``."""
    return max(1, math.ceil((time_to_touchdown_s - first_period_s) / STEP_QP_PERIOD_S - TIME_TOL_S) + 1)


@dataclass
class _Shape:
    """The matrices of one QP shape and the DAQP workspace set up on them."""

    N: int
    C: np.ndarray  # (nz, 6): c = C x + c0, x = [q0, a0, p_prev]
    c0: np.ndarray
    Hx: np.ndarray  # (m, 6): h = Hx x + h0
    h0: np.ndarray
    bu: np.ndarray  # DAQP's upper bounds: nz variable bounds, then the m rows
    bl: np.ndarray  # DAQP's lower bounds, the same layout
    model: object
    time_limit_s: float = 0.0  # the time limit in DAQP's settings now, in [s] (0: none)
    landing_fixed: bool = False  # the landing's bounds were set to a fixed landing in the last solve


def _shape(omega: float, first_period_s: float, n_before: int, stance_rel: SupportPolygon,
           landed_rel: SupportPolygon, region_rel: SupportPolygon, w: SteppingWeights) -> _Shape:
    """The QP of ``solve_step`` for ``n_before`` samples before touchdown, polygons relative to the stance ankle."""
    T = STEP_QP_PERIOD_S
    durations = np.concatenate([[first_period_s], np.full(n_before - 1 + SAMPLES_AFTER_TOUCHDOWN, T)])
    N = len(durations)
    before = np.arange(N) < n_before  # samples whose CoP acts on the stance sole
    over_f = np.arange(N) >= n_before - 1  # samples that end at or after touchdown: their capture target is f
    E, M = capture_matrices(omega, durations)
    nz = 2 * N + 3
    ix_f, ix_s = 2 * N, 2 * N + 2
    # x = [q0 (0:2), a0 (2:4), p_prev (4:6)]
    P = np.zeros((nz, nz))
    C = np.zeros((nz, 6))
    c0 = np.zeros(nz)
    D = np.eye(N) - np.eye(N, k=-1)
    for axis in range(2):
        cols = slice(axis * N, (axis + 1) * N)
        rows = np.zeros((N, nz))
        rows[:, cols] = M[1:]
        rows[over_f, ix_f + axis] = -1.0
        # residual q_k - g_k = rows z + E_k q0 - [not over_f] a0
        P += 2 * w.capture_per_m2 * rows.T @ rows
        C[:, axis] += 2 * w.capture_per_m2 * rows.T @ E[1:]
        C[:, 2 + axis] -= 2 * w.capture_per_m2 * rows.T @ (~over_f).astype(float)
        P[cols, cols] += 2 * w.cop_rate_per_m2 * D.T @ D
        C[axis * N, 4 + axis] -= 2 * w.cop_rate_per_m2
    # w_f ||f - f_nom||^2 with f_nom = a0 + f_nom_rel (the region is its relative polygon moved to the ankle)
    f_nom_rel = region_rel.project(np.zeros(2))
    P[ix_f:ix_f + 2, ix_f:ix_f + 2] += 2 * w.step_per_m2 * np.eye(2)
    C[ix_f:ix_f + 2, 2:4] -= 2 * w.step_per_m2 * np.eye(2)
    c0[ix_f:ix_f + 2] -= 2 * w.step_per_m2 * f_nom_rel
    P[ix_s, ix_s] += 2 * w.slack_per_m2
    c0[ix_s] += w.slack_linear_per_m
    G_blocks, H_blocks, h_blocks = [], [], []
    for k_set, poly, on_f in ((np.flatnonzero(before), stance_rel, False), (np.flatnonzero(~before), landed_rel, True)):
        nr = len(poly.b)
        G = np.zeros((len(k_set) * nr, nz))
        r = np.arange(len(k_set) * nr)
        kk = np.repeat(k_set, nr)
        G[r, kk] = np.tile(poly.A[:, 0], len(k_set))
        G[r, N + kk] = np.tile(poly.A[:, 1], len(k_set))
        Hb = np.zeros((len(r), 6))
        if on_f:  # A_L (p_k - f) <= b_L
            G[:, ix_f:ix_f + 2] = -np.tile(poly.A, (len(k_set), 1))
        else:  # A_S (p_k - a0) <= b_S
            Hb[:, 2:4] = np.tile(poly.A, (len(k_set), 1))
        G_blocks.append(G)
        H_blocks.append(Hb)
        h_blocks.append(np.tile(poly.b, len(k_set)))
    G = np.zeros((len(region_rel.b), nz))  # A_R (f - a0) <= b_R
    G[:, ix_f:ix_f + 2] = region_rel.A
    Hb = np.zeros((len(region_rel.b), 6))
    Hb[:, 2:4] = region_rel.A
    G_blocks.append(G)
    H_blocks.append(Hb)
    h_blocks.append(region_rel.b)
    L = landed_rel  # terminal: A_L (q_N - f) - s <= b_L, q_N = E_N q0 + M_N p
    G = np.zeros((len(L.b), nz))
    G[:, :N] = np.outer(L.A[:, 0], M[N])
    G[:, N:2 * N] = np.outer(L.A[:, 1], M[N])
    G[:, ix_f:ix_f + 2] = -L.A
    G[:, ix_s] = -1.0
    Hb = np.zeros((len(L.b), 6))
    Hb[:, 0:2] = -E[N] * L.A
    G_blocks.append(G)
    H_blocks.append(Hb)
    h_blocks.append(L.b)
    G, Hx, h0 = np.vstack(G_blocks), np.vstack(H_blocks), np.concatenate(h_blocks)
    m = len(h0)
    bu = np.full(nz + m, DAQP_INF)
    bl = np.full(nz + m, -DAQP_INF)
    bl[ix_s] = 0.0  # s >= 0: a simple bound
    bu[nz:] = h0
    model = daqp.Model()
    flag, _ = model.setup(np.ascontiguousarray(0.5 * (P + P.T)), c0.copy(), np.ascontiguousarray(G), bu.copy(), bl)
    if flag < 0:
        raise SolverError(f"stepping QP: daqp setup failed with exit flag {flag}")
    return _Shape(N, C, c0, Hx, h0, bu, bl, model)


def _key(poly: SupportPolygon) -> bytes:
    """The half-planes of ``poly``, as a dictionary key (a stance query makes new polygon objects each period)."""
    return poly.A.tobytes() + poly.b.tobytes()


class SteppingQP:
    """The stepping QP of one controller: shapes built once, vectors updated each control period.

    Parameters
    ----------
    omega:
        The pendulum's ``w`` in [1/s] (the controller's model).
    first_period_s:
        Length of the first sample, in [s] (the MPC's first period).
    weights:
        The QP's weights.
    """

    def __init__(self, omega: float, first_period_s: float, weights: SteppingWeights = SteppingWeights()) -> None:
        if daqp is None:  # pragma: no cover - daqp is a core dependency
            raise SolverError("stepping QP: daqp is not installed")
        self.omega = float(omega)
        self.first_period_s = float(first_period_s)
        self.weights = weights
        self._shapes: dict[tuple, _Shape] = {}
        self._x = np.zeros(6)
        self.setups = 0  # shapes built (each a DAQP setup)
        self.iterations = 0  # DAQP iterations of the last solve

    def prepare(self, swing_s: float, stance_rel: SupportPolygon, landed_rel: SupportPolygon,
                region_rel: SupportPolygon) -> None:
        """Build every shape a swing of ``swing_s`` from these polygons uses (before the run: no setup in it)."""
        for n_before in range(1, samples_before_touchdown(self.first_period_s, swing_s) + 1):
            self._get(n_before, stance_rel, landed_rel, region_rel)

    def _get(self, n_before: int, stance_rel: SupportPolygon, landed_rel: SupportPolygon,
             region_rel: SupportPolygon) -> _Shape:
        key = (n_before, _key(stance_rel), _key(landed_rel), _key(region_rel))
        shape = self._shapes.get(key)
        if shape is None:
            if len(self._shapes) >= MAX_SHAPES:
                self._shapes.clear()
            shape = self._shapes[key] = _shape(self.omega, self.first_period_s, n_before, stance_rel, landed_rel,
                                               region_rel, self.weights)
            self.setups += 1
        return shape

    def solve(self, time_to_touchdown_s: float, capture_point_m, cop_prev_m, stance_ankle_m,
              stance_rel: SupportPolygon, landed_rel: SupportPolygon, region_rel: SupportPolygon,
              time_limit_s: float = 0.0, landing_fixed_m=None) -> StepPlan:
        """One stepping QP from the capture point ``q_0`` now; the polygons relative to the stance ankle ``a_0``.

        The answer is that of :func:`~fri_mpc.mpc.stepping.solve_step` with
        the stance sole and the region moved to ``a_0`` (world frame).
        ``time_limit_s``: DAQP's time limit for this solve, in [s] (0: none),
        rounded down to 50 us as the ankle-only backend's
        (:meth:`~fri_mpc.mpc.backends.daqp_.DAQPBackend.set_time_limit`); a
        solve it stops comes back with status ``"time_limit"``.
        ``landing_fixed_m``: a landing in [m] (world) that the QP keeps (its two
        variables bounded to it, lower and upper), so that it plans the CoPs for
        the landing the foot is already driven to; None: the landing is free.
        """
        shape = self._get(samples_before_touchdown(self.first_period_s, time_to_touchdown_s), stance_rel, landed_rel,
                          region_rel)
        time_limit_s = rounded_time_limit_s(time_limit_s)
        if time_limit_s != shape.time_limit_s:  # settings are rewritten only when the rounded limit changes
            shape.time_limit_s = float(time_limit_s)
            shape.model.settings = {"time_limit": shape.time_limit_s}
        x = self._x
        x[0], x[1] = capture_point_m[0], capture_point_m[1]
        x[2], x[3] = stance_ankle_m[0], stance_ankle_m[1]
        x[4], x[5] = cop_prev_m[0], cop_prev_m[1]
        nz = 2 * shape.N + 3
        shape.bu[nz:] = shape.Hx @ x + shape.h0
        ix_f = 2 * shape.N
        fixed = landing_fixed_m is not None
        if fixed or shape.landing_fixed:  # the lower bounds are handed over only when they change (or may have)
            shape.bu[ix_f:ix_f + 2] = landing_fixed_m if fixed else DAQP_INF
            shape.bl[ix_f:ix_f + 2] = landing_fixed_m if fixed else -DAQP_INF
            shape.landing_fixed = fixed
            flag = shape.model.update(f=shape.C @ x + shape.c0, bupper=shape.bu, blower=shape.bl)
        else:
            flag = shape.model.update(f=shape.C @ x + shape.c0, bupper=shape.bu)
        if flag < 0:
            raise SolverError(f"stepping QP: daqp update failed with exit flag {flag}")
        z, _, exitflag, info = shape.model.solve()
        self.iterations = int(info.get("iterations", 0))
        N = shape.N
        if exitflag <= 0:
            f_nom = np.asarray(stance_ankle_m, float) + region_rel.project(np.zeros(2))
            stance = stance_rel.transformed(np.asarray(stance_ankle_m, float))
            status = exit_status(exitflag)
            return StepPlan(stance.project(np.asarray(capture_point_m, float)), f_nom, float("inf"), status)
        cops = np.column_stack([z[:N], z[N:2 * N]])
        return StepPlan(cops[0].copy(), np.array([z[2 * N], z[2 * N + 1]]), float(z[2 * N + 2]), "optimal", cops,
                        self.first_period_s)
