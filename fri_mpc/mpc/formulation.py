"""The MPC written once as CasADi expressions: the decision vector, the parameters, cost and constraints.

This is the one place the equations of :mod:`fri_mpc.mpc.problem` become
code. The LIPM is rolled out from the numeric matrices of
:func:`fri_mpc.model.discretise` (no second copy of the equations).
:class:`~fri_mpc.mpc.structure.QPStructure` extracts the condensed QP from
these expressions once; see :mod:`fri_mpc.mpc.qp` for the QP's layout.

Decision vector ``z`` (length ``2N + 1``), axis-blocked:
``[px_0 .. px_{N-1}, py_0 .. py_{N-1}, s]``.

Parameter vector ``theta``, in this order:

==========  ============  ==========================================
block       size          content
==========  ============  ==========================================
``x0``      4             ``[x, y, xdot, ydot]`` now, in [m], [m/s]
``fri``     2 N           FRI reference ``fri_ref[k, axis]`` row-major, [m]
``dcm``     2 N           DCM reference ``xi_ref[k, axis]`` (samples 1..N), [m]
``dhat``    2 (N + 1)     disturbance forecast ``d[k, axis]``, samples 0..N-1, then the
                          terminal equivalent ``d_term`` (:mod:`~fri_mpc.mpc.predictor`), [m/s^2]
``cop``     2             CoP applied last, ``p_{-1}``, in [m]
``A``       2 R (N + 1)   polygon normals ``A[k, row, axis]`` row-major
``b``       R (N + 1)     polygon offsets ``b[k, row]`` as used (tightened), [m]
==========  ============  ==========================================

Constraint rows (``m = R (N + 1)``): ``R`` rows per sample ``k = 0..N-1``
(``A_k p_k <= b_k``), then the ``R`` terminal rows
(``A_N q_N - e^{w N T} s <= b_N``, ``q_N = xi_N + d_term / w2``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model import discretise
from .problem import MPCProblem


@dataclass(frozen=True)
class ThetaLayout:
    """Where each block of ``theta`` sits (slices into the flat vector)."""

    horizon: int
    rows: int

    def _bounds(self):
        N, R = self.horizon, self.rows
        sizes = [("x0", 4), ("fri", 2 * N), ("dcm", 2 * N), ("dhat", 2 * (N + 1)), ("cop", 2), ("A", 2 * R * (N + 1)),
                 ("b", R * (N + 1))]
        out, start = {}, 0
        for name, size in sizes:
            out[name] = slice(start, start + size)
            start += size
        return out, start

    @functools.cached_property
    def slices(self) -> dict[str, slice]:
        return self._bounds()[0]

    @property
    def size(self) -> int:
        return self._bounds()[1]

    def pack(self, x0, fri_ref, dcm_ref, dhat, cop_prev, poly_A, poly_b) -> np.ndarray:
        """Flat ``theta`` from its blocks (shapes as in the module table)."""
        return np.concatenate(
            [
                np.asarray(x0, float).ravel(),
                np.asarray(fri_ref, float).ravel(),
                np.asarray(dcm_ref, float).ravel(),
                np.broadcast_to(np.asarray(dhat, float), (self.horizon + 1, 2)).ravel(),  # (2,): held
                np.asarray(cop_prev, float).ravel(),
                np.asarray(poly_A, float).ravel(),
                np.asarray(poly_b, float).ravel(),
            ]
        )

    def axis_index(self) -> np.ndarray:
        """``(3N + 4, 2)`` indices of ``theta`` forming the per-axis stack ``Theta``.

        Row order: ``x0_a, xdot0_a, d[0..N-1, a], d_term_a, p_prev_a,
        fri_ref[0..N-1, a], xi_ref[0..N-1, a]``.
        """
        N, s = self.horizon, self.slices
        idx = np.empty((3 * N + 4, 2), dtype=int)
        for a in range(2):
            idx[0, a] = s["x0"].start + a
            idx[1, a] = s["x0"].start + 2 + a
            idx[2 : N + 3, a] = s["dhat"].start + 2 * np.arange(N + 1) + a
            idx[N + 3, a] = s["cop"].start + a
            idx[N + 4 : 2 * N + 4, a] = s["fri"].start + 2 * np.arange(N) + a
            idx[2 * N + 4 :, a] = s["dcm"].start + 2 * np.arange(N) + a
        return idx


@dataclass(frozen=True)
class Formulation:
    """The symbolic problem: CasADi symbols and expressions."""

    z: ca.SX
    theta: ca.SX
    objective: ca.SX
    constraints: ca.SX  # G z - h <= 0, row order as in the module docstring
    capture_point: ca.SX  # (2,) xi_N + d_term / w2
    dcm: ca.SX  # (N, 2) predicted DCM at samples 1..N, one column per axis


def formulate(problem: MPCProblem) -> Formulation:
    """Write the MPC as CasADi expressions (see :mod:`fri_mpc.mpc.problem`)."""
    N, R = problem.horizon, problem.max_polygon_edges
    model, wts = problem.model, problem.weights
    w, w2 = model.omega, model.omega2
    disc = discretise(model, problem.period_s, form="cop")  # the QP's input is the ground CoP
    disc0 = discretise(model, problem.first_s, form="cop")  # sample 0 lasts T_0 (problem.py, "First sample")
    steps = [(ca.DM(d.Ad), ca.DM(d.Bcop), ca.DM(d.Ed)) for d in (disc0, disc)]

    layout = ThetaLayout(N, R)
    z = ca.SX.sym("z", 2 * N + 1)
    theta = ca.SX.sym("theta", layout.size)
    sl = layout.slices
    x0, fri, dcm_ref = theta[sl["x0"]], theta[sl["fri"]], theta[sl["dcm"]]
    dhat, cop_prev, A, b = theta[sl["dhat"]], theta[sl["cop"]], theta[sl["A"]], theta[sl["b"]]
    slack = z[2 * N]

    J = wts.terminal_slack_linear_per_m * slack + wts.terminal_slack_per_m2 * slack**2
    capture, dcm_cols = [], []
    for a in range(2):
        p = z[a * N : (a + 1) * N]
        state = ca.vertcat(x0[a], x0[2 + a])
        prev = cop_prev[a]
        xis = []
        for k in range(N):
            d_k = dhat[2 * k + a]
            fri_pred = p[k] - d_k / w2  # eq. (9) FRI under the model: p - d / w2
            J += wts.fri_per_m2 * (fri_pred - fri[2 * k + a]) ** 2
            J += wts.cop_rate_per_m2 * (p[k] - prev) ** 2
            prev = p[k]
            Ad, Bc, Ed = steps[min(k, 1)]
            state = ca.mtimes(Ad, state) + Bc * p[k] + Ed * d_k
            xi = state[0] + state[1] / w
            xis.append(xi)
            J += wts.dcm_per_m2 * (xi - dcm_ref[2 * k + a]) ** 2
        capture.append(xis[-1] + dhat[2 * N + a] / w2)
        dcm_cols.append(ca.vertcat(*xis))
    q = ca.vertcat(*capture)

    rows = []
    for k in range(N):
        for r in range(R):
            i = 2 * (k * R + r)
            rows.append(A[i] * z[k] + A[i + 1] * z[N + k] - b[k * R + r])
    growth = math.exp(w * problem.horizon_s)  # the slack reads in present-time metres
    for r in range(R):
        i = 2 * (N * R + r)
        rows.append(A[i] * q[0] + A[i + 1] * q[1] - b[N * R + r] - growth * slack)
    return Formulation(z, theta, J, ca.vertcat(*rows), q, ca.horzcat(*dcm_cols))
