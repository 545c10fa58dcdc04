"""Support polygons: where the ground reaction (the CoP) can act.

A :class:`SupportPolygon` is a convex polygon in the ground plane, stored both
as counter-clockwise vertices and as half-planes ``A p <= b`` (unit outward
normals, so ``A p - b`` is the signed distance to each edge line). The
unbounded polygon (no contact limit, the paper's implicit assumption) has no
half-planes.

For a massless flat foot, the demanded CoP inside the polygon means the foot
stays flat; outside, the foot starts to rotate about the nearest edge, and the
distance outside measures how severe the instability is (Goswami's FRI). This
module gives that distance and the projection onto the polygon.

NAO feet (docs/formulation.md, section 8 (Support polygons, contact and falls)): the left sole spans
x in [-0.047, 0.110] m and y in [-0.038, 0.050] m in its ankle frame; the
right sole mirrors y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .errors import ParameterError

NAO_LEFT_SOLE_X_M = (-0.047, 0.110)
NAO_LEFT_SOLE_Y_M = (-0.038, 0.050)


def _walks_the_hull(pts: np.ndarray, hull_indices: np.ndarray) -> bool:
    """Whether ``pts``, read as a closed path, goes round the hull given by ``hull_indices``.

    Consecutive repeats (and a last point equal to the first) are dropped; the
    path is then the hull's cycle, or its reverse, started at some vertex.
    Any other order of the same points makes edges that cross.
    """
    path: list[int] = []
    for i, p in enumerate(pts.tolist()):
        if not path or pts[path[-1]].tolist() != p:
            path.append(i)
    if len(path) > 1 and pts[path[-1]].tolist() == pts[path[0]].tolist():
        path.pop()
    ring = [int(i) for i in hull_indices]
    if len(path) != len(ring):
        return False
    # map every path index to the hull index of an equal point, then compare cycles
    where = {tuple(pts[i].tolist()): k for k, i in enumerate(ring)}
    order = [where.get(tuple(pts[i].tolist())) for i in path]
    if None in order:
        return False
    n = len(order)
    forward = all((order[(j + 1) % n] - order[j]) % n == 1 for j in range(n))
    backward = all((order[j] - order[(j + 1) % n]) % n == 1 for j in range(n))
    return forward or backward


@dataclass(frozen=True)
class SupportPolygon:
    """Convex support polygon, or the whole plane when ``vertices_m`` is empty.

    Attributes
    ----------
    vertices_m:
        (n, 2) counter-clockwise vertices in [m]; (0, 2) for unbounded support.
    A, b:
        Half-planes ``A p <= b``; rows of ``A`` are unit outward normals, ``b``
        in [m].
    """

    vertices_m: np.ndarray
    A: np.ndarray = field(repr=False)
    b: np.ndarray = field(repr=False)
    _edges: np.ndarray = field(repr=False, compare=False, default=None)
    _edge_len2: np.ndarray = field(repr=False, compare=False, default=None)
    _rows: tuple = field(repr=False, compare=False, default=None)  # (a_x, a_y, b) as floats, for contains_xy

    def __post_init__(self) -> None:
        edges = np.roll(self.vertices_m, -1, axis=0) - self.vertices_m
        object.__setattr__(self, "_edges", edges)
        object.__setattr__(self, "_edge_len2", np.einsum("mk,mk->m", edges, edges))
        object.__setattr__(self, "_rows", tuple(zip(self.A[:, 0].tolist(), self.A[:, 1].tolist(), self.b.tolist())))

    # -- construction -----------------------------------------------------

    @classmethod
    def from_vertices(cls, vertices_m, name: str = "support.vertices_m") -> "SupportPolygon":
        """Polygon from the vertices of a convex polygon, in boundary order.

        The vertices go round the boundary, clockwise or counter-clockwise,
        from any vertex (a repeated closing vertex is allowed). Raises
        :class:`ParameterError` naming ``name`` when there are fewer than 3
        points, a non-finite value, zero area, a vertex that is not on the
        convex hull (a non-convex polygon), or an order whose edges cross (a
        self-intersecting polygon such as a bow tie).
        """
        try:
            pts = np.asarray(vertices_m, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(name, vertices_m, "a list of [x, y] pairs in m") from None
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 3:
            raise ParameterError(name, vertices_m, "at least 3 [x, y] pairs in m")
        if not np.all(np.isfinite(pts)):
            raise ParameterError(name, vertices_m, "finite coordinates")
        try:
            hull = ConvexHull(pts)
        except QhullError:
            raise ParameterError(name, vertices_m, "a polygon with non-zero area") from None
        if hull.volume <= 1e-12:
            raise ParameterError(name, vertices_m, "a polygon with non-zero area")
        if len(hull.vertices) != len(np.unique(pts, axis=0)):
            raise ParameterError(name, vertices_m, "the vertices of a convex polygon (some point is inside the hull)")
        if not _walks_the_hull(pts, hull.vertices):
            raise ParameterError(
                name, vertices_m, "the vertices of a convex polygon in boundary order (these edges cross each other)")
        return cls._from_ccw(pts[hull.vertices])  # qhull gives 2-D hulls counter-clockwise

    @classmethod
    def hull_of(cls, polygons) -> "SupportPolygon":
        """Convex hull of several polygons (double support)."""
        pts = np.vstack([p.vertices_m for p in polygons])
        hull = ConvexHull(pts)
        return cls._from_ccw(pts[hull.vertices])

    @classmethod
    def box(cls, x_range_m, y_range_m) -> "SupportPolygon":
        """Axis-aligned rectangle ``[x0, x1] x [y0, y1]`` in [m]."""
        (x0, x1), (y0, y1) = x_range_m, y_range_m
        if not (x1 > x0 and y1 > y0):
            raise ParameterError("support.box", (x_range_m, y_range_m), "ranges with max > min")
        return cls._from_ccw(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float))

    @classmethod
    def unbounded(cls) -> "SupportPolygon":
        """The whole plane: no contact limit."""
        return cls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))

    @classmethod
    def _from_ccw(cls, verts: np.ndarray) -> "SupportPolygon":
        verts = np.ascontiguousarray(verts, dtype=float)
        edges = np.roll(verts, -1, axis=0) - verts
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward for CCW order
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        b = np.einsum("ij,ij->i", normals, verts)
        for arr in (verts, normals, b):
            arr.setflags(write=False)
        return cls(verts, normals, b)

    # -- geometry ---------------------------------------------------------

    @property
    def is_bounded(self) -> bool:
        return self.vertices_m.shape[0] > 0

    def transformed(self, offset_m=(0.0, 0.0), yaw_rad: float = 0.0) -> "SupportPolygon":
        """The polygon rotated by ``yaw_rad`` about the origin, then shifted."""
        if not self.is_bounded:
            return self
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        R = np.array([[c, -s], [s, c]])
        return SupportPolygon._from_ccw(self.vertices_m @ R.T + np.asarray(offset_m, dtype=float))

    def signed_margin(self, points_m) -> np.ndarray:
        """``max_i (A_i p - b_i)``: negative inside, in [m] (an edge-line distance)."""
        p = np.asarray(points_m, dtype=float)
        if not self.is_bounded:
            return np.full(p.shape[:-1], -np.inf)
        return np.max(p @ self.A.T - self.b, axis=-1)

    def contains_xy(self, x_m: float, y_m: float) -> bool:
        """Whether the one point ``(x_m, y_m)`` lies inside (plain floats; :meth:`contains` for arrays).

        A NaN point has a NaN excess, which is not ``<= 0``: outside, as in :meth:`contains`.
        """
        return self.excess_xy(x_m, y_m) <= 0.0

    def excess_xy(self, x_m: float, y_m: float) -> float:
        """Largest edge-line distance ``max(A p - b)`` of the one point ``(x_m, y_m)``, in [m] (plain floats).

        Positive outside, at most zero inside; ``-inf`` for unbounded support.
        """
        worst = -math.inf
        for a0, a1, b in self._rows:
            d = a0 * x_m + a1 * y_m - b
            if not d <= worst:  # a NaN point makes every d NaN, never below: the result is NaN
                worst = d
        return worst

    def contains(self, points_m, tol_m: float = 0.0) -> np.ndarray:
        """Whether each point lies inside (within ``tol_m``)."""
        return self.signed_margin(points_m) <= tol_m

    def project(self, points_m) -> np.ndarray:
        """Closest point of the polygon to each point (identity inside), in [m]."""
        p = np.asarray(points_m, dtype=float)
        if not self.is_bounded:
            return p.copy()
        flat = p.reshape(-1, 2)
        closest = self._closest_on_boundary(flat)
        inside = self.signed_margin(flat) <= 0.0
        out = np.where(inside[:, None], flat, closest)
        return out.reshape(p.shape)

    def distance_outside(self, points_m) -> np.ndarray:
        """Euclidean distance of each point outside the polygon (0 inside), in [m]."""
        p = np.asarray(points_m, dtype=float)
        if not self.is_bounded:
            return np.zeros(p.shape[:-1])
        flat = p.reshape(-1, 2)
        outside = self.signed_margin(flat) > 0.0
        dist = np.zeros(len(flat))
        if np.any(outside):
            pts = flat[outside]
            dist[outside] = np.linalg.norm(pts - self._closest_on_boundary(pts), axis=1)
        return dist.reshape(p.shape[:-1])

    def _closest_on_boundary(self, pts: np.ndarray) -> np.ndarray:
        a, e = self.vertices_m, self._edges
        rel = pts[:, None, :] - a[None, :, :]
        t = np.clip(np.einsum("nmk,mk->nm", rel, e) / self._edge_len2, 0.0, 1.0)
        cand = a[None, :, :] + t[..., None] * e[None, :, :]
        d2 = np.sum((pts[:, None, :] - cand) ** 2, axis=-1)
        return cand[np.arange(len(pts)), np.argmin(d2, axis=1)]


def nao_sole(side: str = "left") -> SupportPolygon:
    """NAO sole in its ankle frame; ``side`` is ``"left"`` or ``"right"``."""
    if side not in ("left", "right"):
        raise ParameterError("side", side, "'left' or 'right'")
    (x0, x1), (y0, y1) = NAO_LEFT_SOLE_X_M, NAO_LEFT_SOLE_Y_M
    if side == "right":
        y0, y1 = -y1, -y0
    return SupportPolygon.box((x0, x1), (y0, y1))


def nao_double_support(foot_separation_m: float = 0.10, midpoint_m=(0.0, 0.0)) -> SupportPolygon:
    """Convex hull of both NAO soles, ankles ``foot_separation_m`` apart in y."""
    if not (math.isfinite(foot_separation_m) and foot_separation_m > 0):
        raise ParameterError("support.foot_separation_m", foot_separation_m, "a finite number > 0")
    mx, my = midpoint_m
    left = nao_sole("left").transformed((mx, my + foot_separation_m / 2))
    right = nao_sole("right").transformed((mx, my - foot_separation_m / 2))
    return SupportPolygon.hull_of([left, right])


class SupportSchedule:
    """The support polygon in force at each time.

    The base schedule is constant; walking plans (phase-dependent polygons)
    subclass it and override :meth:`polygon_at`. A schedule that footstep
    commands extend (push recovery by stepping,
    :class:`~fri_mpc.stepping.support.SteppingSupport`) sets :attr:`can_step`
    and overrides the stepping hooks below, which are no-ops for a fixed or
    planned support: the simulator calls them on every schedule.
    """

    #: whether the controller's footstep commands change this schedule (the hooks below then do something)
    can_step: bool = False

    def __init__(self, polygon: SupportPolygon) -> None:
        self._polygon = polygon

    def polygon_at(self, time_s: float) -> SupportPolygon:
        """Polygon in force at ``time_s``."""
        return self._polygon

    def polygons_over(self, times_s) -> list[SupportPolygon]:
        """Polygon in force at each of ``times_s`` (a preview window)."""
        return [self.polygon_at(float(t)) for t in np.asarray(times_s, dtype=float)]

    def known_polygons(self) -> tuple[SupportPolygon, ...]:
        """Every polygon the schedule can return (checked before a run starts)."""
        return (self._polygon,)

    @property
    def is_constant(self) -> bool:
        return type(self).polygon_at is SupportSchedule.polygon_at

    # -- stepping hooks: no-ops unless footstep commands extend the schedule --

    def reset(self) -> None:
        """Back to the schedule of ``t = 0`` (a new run); nothing to forget for a fixed or planned support."""

    def command_step(self, time_s: float, footstep: Any) -> None:
        """A footstep command (:class:`~fri_mpc.stepping.support.Footstep`) at ``time_s``; ignored here."""

    @property
    def fall_support(self) -> "SupportSchedule":
        """The schedule the DCM fall test reads: the polygon in force (a stepping support widens it)."""
        return self

    @property
    def steps_taken(self) -> tuple:
        """The steps of the run so far (none: this schedule does not step)."""
        return ()

    def stance_ankles(self, times_s) -> np.ndarray:
        """The stance ankle at each of ``times_s`` in [m], shape ``(n, 2)``: unknown (NaN) unless the schedule steps."""
        return np.full((len(np.asarray(times_s)), 2), np.nan)

    def report(self) -> dict[str, Any]:
        """Figures for ``metrics.json`` (a stepping support: the steps taken); none here."""
        return {}
