"""The stepping QP: the CoPs of the swing and after it, and where the swing foot lands, in one QP.

After Herdt et al. (Advanced Robotics 2010): the landing position ``f`` of
the next footstep is a decision variable beside the CoPs, and the CoP
constraints after touchdown are written relative to it, ``A (p - f) <= b``,
so the QP stays a QP. Timing is fixed: touchdown at lift-off plus
``stepping.min_swing_time_s`` (the earliest, which is the best,
docs/formulation.md, section 16 (Push recovery by stepping)); Khadiv's
adaptive timing is not built.

Model, per axis. With the disturbance estimate ``dhat`` held over the
horizon (as the ankle-only MPC does), the capture point
``q = xi + dhat / w2`` obeys ``q' = w (q - p)``; over a sample of length
``T_k`` with the CoP held, ``q_{k+1} = e_k q_k + (1 - e_k) p_k``,
``e_k = e^{w T_k}``. So every ``q_k`` is affine in the CoPs. The CoM's stable
mode is left out: it follows the DCM and cannot make a plan infeasible.

Decision vector ``z = [px_0 .. px_{N-1}, py_0 .. py_{N-1}, fx, fy, s]``::

    J = sum_{k=1}^{N} w_q ||q_k - g_k||^2 + w_f ||f - f_nom||^2
        + w_rate sum_k ||p_k - p_{k-1}||^2 + rho_1 s + rho_2 s^2

with ``g_k`` the stance ankle before touchdown and ``f`` after it (the
capture point is brought over the foot it will rest on) and ``f_nom`` the
nearest landing of the region (the shortest step), subject to::

    A_S p_k <= b_S              samples before touchdown: the stance sole
    A_L (p_k - f) <= b_L        samples after it: the landed sole (relative to its ankle)
    A_R f <= b_R                the reachable region (world)
    A_L (q_N - f) <= b_L + s    soft: the plan ends captured on the landed foot

Once the foot is down the stance and landed soles are both on the ground, and
the ankle-only MPC takes over on their hull. The QP is dense and small
(``2 N + 3`` variables). :func:`solve_step` builds it afresh and solves it
through qpsolvers with DAQP, the project's default QP solver, or with OSQP
when DAQP is not installed: the reference route (tests, and
benchmarks/stepping_qp_speed.py). The controller solves the same QP in a
persistent DAQP workspace, :class:`~fri_mpc.mpc.stepping_workspace.SteppingQP`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from qpsolvers import available_solvers, solve_qp

from ..errors import SolverError
from ..support import SupportPolygon

#: sample period of the stepping QP's grid after its first sample, in [s]
STEP_QP_PERIOD_S = 0.02
#: samples planned after touchdown (the capture on the landed foot), at STEP_QP_PERIOD_S
SAMPLES_AFTER_TOUCHDOWN = 10


@dataclass(frozen=True)
class SteppingWeights:
    """Weights of the stepping QP: ``w_q``, ``w_f``, ``w_rate`` in [1/m^2], ``rho_1`` in [1/m], ``rho_2`` in [1/m^2]."""

    capture_per_m2: float = 1.0e2
    step_per_m2: float = 1.0
    cop_rate_per_m2: float = 1.0e1
    slack_linear_per_m: float = 1.0e6
    slack_per_m2: float = 1.0e8


@dataclass(frozen=True)
class StepPlan:
    """The answer of one stepping QP: the CoP to apply now and the landing, in [m]; the slack in [m].

    ``cops_m`` (``(N, 2)``, when the QP was solved): the planned CoP of every
    sample, the first ``first_period_s`` long and the others
    ``STEP_QP_PERIOD_S``; :meth:`cop_after` reads it, for a later control
    period that has no plan of its own (a missed deadline).
    """

    cop_m: np.ndarray
    landing_m: np.ndarray
    slack_m: float
    status: str
    cops_m: np.ndarray | None = None
    first_period_s: float = 0.0

    def cop_after(self, elapsed_s: float) -> np.ndarray:
        """The planned CoP ``elapsed_s`` after the plan was made, in [m] (the last sample's beyond the horizon)."""
        if self.cops_m is None or elapsed_s < self.first_period_s - 1e-9:
            return self.cop_m
        k = 1 + int(math.floor((elapsed_s - self.first_period_s) / STEP_QP_PERIOD_S + 1e-9))
        return self.cops_m[min(k, len(self.cops_m) - 1)]


def capture_matrices(omega: float, durations_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(E (N+1,), M (N+1, N))`` with ``q_k = E_k q_0 + M[k] @ p`` (one axis, CoP held per sample)."""
    e = np.exp(omega * np.asarray(durations_s, float))
    n = len(e)
    E = np.concatenate([[1.0], np.cumprod(e)])
    M = np.zeros((n + 1, n))
    for k in range(n):
        M[k + 1] = e[k] * M[k]
        M[k + 1, k] += 1.0 - e[k]
    return E, M


def solve_step(omega: float, first_period_s: float, time_to_touchdown_s: float, capture_point_m: np.ndarray,
               cop_prev_m: np.ndarray, stance_ankle_m: np.ndarray, stance: SupportPolygon, landed_rel: SupportPolygon,
               region: SupportPolygon, weights: SteppingWeights = SteppingWeights(), solver: str = "daqp") -> StepPlan:
    """One stepping QP (module docstring) from the capture point ``q_0`` now; ``stance``, ``region`` in world frame."""
    T = STEP_QP_PERIOD_S
    n_before = max(1, math.ceil((time_to_touchdown_s - first_period_s) / T - 1e-9) + 1)
    durations = np.concatenate([[first_period_s], np.full(n_before - 1 + SAMPLES_AFTER_TOUCHDOWN, T)])
    N = len(durations)
    starts = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
    after = starts >= time_to_touchdown_s - 1e-9  # samples whose CoP acts on the landed foot
    E, M = capture_matrices(omega, durations)
    nz = 2 * N + 3
    ix_f, ix_s = 2 * N, 2 * N + 2
    w = weights
    P = np.zeros((nz, nz))
    c = np.zeros(nz)
    q0 = np.asarray(capture_point_m, float)
    a0 = np.asarray(stance_ankle_m, float)
    # capture term: q_k - g_k, g_k the stance ankle (before) or f (from touchdown on); k = 1..N
    over_f = starts + durations >= time_to_touchdown_s - 1e-9
    D = np.eye(N) - np.eye(N, k=-1)
    for axis in range(2):
        cols = slice(axis * N, (axis + 1) * N)
        rows = np.zeros((N, nz))
        rows[:, cols] = M[1:]
        rows[over_f, ix_f + axis] = -1.0
        const = E[1:] * q0[axis] - np.where(over_f, 0.0, a0[axis])
        P += 2 * w.capture_per_m2 * rows.T @ rows
        c += 2 * w.capture_per_m2 * rows.T @ const
        # CoP rate, with p_{-1} the CoP applied last
        P[cols, cols] += 2 * w.cop_rate_per_m2 * D.T @ D
        c[axis * N] -= 2 * w.cop_rate_per_m2 * cop_prev_m[axis]
    f_nom = region.project(a0)  # the shortest step
    P[ix_f:ix_f + 2, ix_f:ix_f + 2] += 2 * w.step_per_m2 * np.eye(2)
    c[ix_f:ix_f + 2] -= 2 * w.step_per_m2 * f_nom
    P[ix_s, ix_s] += 2 * w.slack_per_m2
    c[ix_s] += w.slack_linear_per_m
    blocks, rhs = [], []
    for k_set, poly, on_f in ((np.flatnonzero(~after), stance, False), (np.flatnonzero(after), landed_rel, True)):
        nr = len(poly.b)
        G = np.zeros((len(k_set) * nr, nz))
        r = np.arange(len(k_set) * nr)
        kk = np.repeat(k_set, nr)
        G[r, kk] = np.tile(poly.A[:, 0], len(k_set))
        G[r, N + kk] = np.tile(poly.A[:, 1], len(k_set))
        if on_f:
            G[:, ix_f:ix_f + 2] = -np.tile(poly.A, (len(k_set), 1))
        blocks.append(G)
        rhs.append(np.tile(poly.b, len(k_set)))
    G = np.zeros((len(region.b), nz))  # the reachable region
    G[:, ix_f:ix_f + 2] = region.A
    blocks.append(G)
    rhs.append(region.b)
    L = landed_rel  # terminal: A_L (q_N - f) - s <= b_L
    G = np.zeros((len(L.b), nz))
    G[:, :N] = np.outer(L.A[:, 0], M[N])
    G[:, N:2 * N] = np.outer(L.A[:, 1], M[N])
    G[:, ix_f:ix_f + 2] = -L.A
    G[:, ix_s] = -1.0
    blocks.append(G)
    rhs.append(L.b - E[N] * (L.A @ q0))
    rows, rhs = np.vstack(blocks), np.concatenate(rhs)
    lb = np.full(nz, -np.inf)
    lb[ix_s] = 0.0
    name = solver if solver in available_solvers else ("daqp" if "daqp" in available_solvers else "osqp")
    try:
        z = solve_qp(0.5 * (P + P.T), c, rows, rhs, lb=lb, ub=np.full(nz, np.inf), solver=name)
    except Exception as exc:  # noqa: BLE001  (a solver library's own exception does not leave the project)
        raise SolverError(f"stepping QP ({name}): {exc}") from None
    if z is None:
        return StepPlan(stance.project(q0), f_nom, float("inf"), "infeasible")
    return StepPlan(np.array([z[0], z[N]]), np.array(z[ix_f:ix_f + 2]), float(z[ix_s]), "optimal",
                    np.column_stack([z[:N], z[N:2 * N]]), float(first_period_s))
