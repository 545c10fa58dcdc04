"""Support polygons as the QP's rows: padded half-planes, the CoP reserve and the tightened offsets.

The QP reserves ``R`` rows per predicted sample for the polygon in force
(:mod:`fri_mpc.mpc.problem`); a polygon with fewer edges is padded with rows
``0 p <= PAD_OFFSET_M`` that never bind. The planned CoPs of samples
``1..N-1`` keep a reserve ``r`` inside their polygon (robust-MPC constraint
tightening): every real row's offset becomes ``b - r``. A reserve larger than
the polygon's inradius would leave nothing of it (a 1 cm square tightened by
1.5 cm is empty, the QP infeasible on every step), so the reserve of each
polygon is capped at half its inradius: the tightened polygon then still
holds a disc of half the original inradius.

:func:`polygon_table` is the one place that rule is written; the horizon
window (:mod:`fri_mpc.mpc.window`, per interned polygon) and the QP's
workspace (:meth:`~fri_mpc.mpc.workspace.CondensedQP.set_polygons`, per
sample of a window built by hand) both call it.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linprog

from ..errors import ParameterError
from ..support import SupportPolygon

#: offset ``b`` of a padded (unused) polygon row: ``0 p <= 1`` always holds
PAD_OFFSET_M = 1.0

#: the largest fraction of a polygon's inradius its CoP reserve may take
RESERVE_INRADIUS_FRACTION = 0.5


def padded_halfplanes(polygon: SupportPolygon, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """``(A (rows, 2), b (rows,))`` of ``polygon``, padded with ``0 p <= 1`` rows.

    Raises :class:`ParameterError` (``controller.max_polygon_edges``) when the
    polygon has more edges than ``rows``.
    """
    n = polygon.A.shape[0]
    if n > rows:
        raise ParameterError(
            "controller.max_polygon_edges", rows, f"at least the {n} edges of a support polygon in the schedule"
        )
    A = np.zeros((rows, 2))
    b = np.full(rows, PAD_OFFSET_M)
    A[:n] = polygon.A
    b[:n] = polygon.b
    return A, b


def halfplane_inradius(A: np.ndarray, b: np.ndarray) -> float:
    """Radius of the largest disc in ``{p : A p <= b}`` (Chebyshev radius), in [m].

    ``A`` holds unit normals (as every row of the QP does: ``A p - b`` is a
    distance to the edge line); padding rows (a zero normal) are ignored.
    ``inf`` when the region is unbounded, 0 when it is empty.
    """
    A, b = np.asarray(A, dtype=float), np.asarray(b, dtype=float)
    real = np.any(A != 0.0, axis=-1)
    A, b = A[real], b[real]
    if len(b) == 0:
        return float("inf")
    res = linprog(  # maximise r subject to A c + r <= b (unit normals)
        [0.0, 0.0, -1.0],
        A_ub=np.column_stack([A, np.ones(len(b))]),
        b_ub=b,
        bounds=[(None, None)] * 2 + [(0, None)],
        method="highs",
    )
    if res.status == 3:  # unbounded: the region holds discs of any radius
        return float("inf")
    return float(res.x[2]) if res.success else 0.0


def inradius_floor(A: np.ndarray, b: np.ndarray) -> float:
    """A lower bound of the inradius of ``{p : A p <= b}`` (unit normals, no padding rows), in [m], without an LP.

    Any point ``c`` gives one: the disc of radius ``min(b - A c)`` about it is
    inside every half-plane. ``c`` is the least-squares solution of ``A c = b``
    (for a box its centre, for a polygon a point near its middle), from the
    2 x 2 normal equations. The bound is negative when ``c`` is outside (it
    says nothing then) and never above the inradius. A few microseconds,
    against about 1.5 ms for :func:`halfplane_inradius`'s LP.
    """
    AtA = A.T @ A
    det = AtA[0, 0] * AtA[1, 1] - AtA[0, 1] * AtA[1, 0]
    if not det > 1e-12:  # all normals (anti)parallel: an unbounded strip, no useful point
        return -math.inf
    Atb = A.T @ b
    c = np.array([AtA[1, 1] * Atb[0] - AtA[0, 1] * Atb[1], AtA[0, 0] * Atb[1] - AtA[1, 0] * Atb[0]]) / det
    return float(np.min(b - A @ c))


def inradius(polygon: SupportPolygon) -> float:
    """Radius of the largest disc inside ``polygon`` (Chebyshev radius), in [m]; inf when unbounded."""
    if not polygon.is_bounded:
        return float("inf")
    return halfplane_inradius(polygon.A, polygon.b)


def polygon_table(A, b, reserve_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The CoP reserve and the tightened rows of ``P`` polygons given as padded half-planes.

    Parameters
    ----------
    A, b:
        ``(P, R, 2)`` unit normals and ``(P, R)`` offsets, in [m]; a row with
        a zero normal is padding.
    reserve_m:
        The reserve asked for, in [m]: a scalar or ``(P,)``.

    Returns
    -------
    reserve, tightened, padded:
        ``(P,)`` reserve of each polygon, ``min(reserve_m, inradius / 2)``
        (0 when none is asked for); ``(P, R)`` offsets ``b - reserve`` on the
        real rows, ``b`` on the padding; ``(P, R)`` padding mask. Equal
        polygons cost one inradius per call; it is an LP only where the
        reserve asked for exceeds half of :func:`inradius_floor` (a new
        polygon at a touchdown, the double-support hull, costs no LP then).
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float)
    wanted = np.broadcast_to(np.asarray(reserve_m, dtype=float), b.shape[:1])
    reserve = np.empty(len(b))
    seen: dict[tuple[bytes, bytes, float], float] = {}
    for k in range(len(b)):
        r = float(wanted[k])
        if r <= 0:
            reserve[k] = 0.0
            continue
        key = (A[k].tobytes(), b[k].tobytes(), r)
        if key not in seen:
            real = np.any(A[k] != 0.0, axis=-1)
            if r <= RESERVE_INRADIUS_FRACTION * inradius_floor(A[k][real], b[k][real]):
                seen[key] = r  # the cap cannot bind: the inradius is at least the floor (no LP)
            else:
                seen[key] = min(r, RESERVE_INRADIUS_FRACTION * halfplane_inradius(A[k], b[k]))
        reserve[k] = seen[key]
    padded = ~np.any(A != 0.0, axis=-1)
    tightened = b - np.where(~padded, reserve[:, None], 0.0)
    return reserve, tightened, padded
