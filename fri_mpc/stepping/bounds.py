"""N-step capturability of the LIPM: how large a push a robot survives when it may step.

The DCM ``xi = x + xdot / w`` of the LIPM ``xddot = w2 (x - p) + d`` obeys
``xi' = w (xi - p) + d / w``. With the disturbance offset
``D(t) = (1 / w) integral_0^inf e^{-w u} d(t + u) du`` (``D' = w D - d / w``,
:func:`fri_mpc.controllers.oracle.dcm_offset_m`), the *effective capture point*
``z = xi + D`` obeys the undisturbed law::

    z' = w (z - p)                                             (1)

so every push, whatever its shape or duration, is the same problem as an
undisturbed pendulum started at ``z(0) = xi(0) + D(0)``. From rest over the
ankle ``xi(0) = 0``; a rectangular push of acceleration ``a`` (force
``F = m a``) over ``[0, T_p)`` gives ``D(0) = (a / w2) (1 - e^{-w T_p})``.

Steps. The stance foot's sole ``S_0`` carries the CoP until the first
touchdown at ``dt_s`` (the minimum swing time: a massless swing leg lifts at
the push and lands as early as allowed); step ``i`` lands the ankle at
``f_i`` in the reachable region ``R_i`` (landing positions relative to the
previous ankle, a convex polygon) and its sole ``S_i`` (relative to its
ankle) carries the CoP until the next touchdown. Over one stance with the CoP
at ``p`` (any CoP history of the sole has the same effect as one point of it,
its weighted mean) (1) gives ``z(dt_s) = p + (z(0) - p) / a``,
``a = e^{-w dt_s}``, hence::

    z(0) = (1 - a) p + a z(dt_s)

and the set ``K_N`` of capturable ``z(0)`` with ``N`` steps (the last landed
sole alone carrying the CoP after the last touchdown, as in Koolen et al.) obeys
``K_0 = S_N`` (the last sole holds ``z`` where it is) and, stance by stance,
``K = (1 - a) S ⊕ a (R ⊕ K')`` (Minkowski sums of convex sets). Unrolled::

    K_N = sum_{i=0}^{N-1} a^i (1 - a) S_i  ⊕  a^N S_N  ⊕  sum_{i=1}^{N} a^i R_i       (2)

For one sole shape (``S_i = S`` for every ``i``, convex, so ``lambda S ⊕ mu S = (lambda + mu) S``)
this is ``K_N = S ⊕ sum_i a^i R_i``; its support function in a direction
``u`` is ``h_S(u) + sum_i a^i h_{R_i}(u)``, which for a sole edge ``r`` and a
largest step ``l_max`` along ``u`` is Koolen et al.'s (IJRR 2012, eq. 26)
``d_N = r + l_max sum_{i=1}^{N} e^{-i w dt_s}`` (``N -> inf``:
``r + l_max a / (1 - a)``). Stepping later than ``dt_s`` only shrinks ``C``
(``R ⊕ K' ⊇ S`` when ``0`` is reachable, and a larger weight on the larger
set gives a larger mix), so the earliest step is the best one.

Double support. In this project a touchdown leaves both feet on the ground:
the support is the hull of the two soles until the next lift-off
(:mod:`fri_mpc.stepping.support`). A CoP in ``conv(S ∪ S')`` is a mix
``(1 - mu) s + mu s'``, and for convex ``A``, ``B`` the union over
``mu in [0, 1]`` of ``(1 - mu) A ⊕ mu B`` is ``conv(A ∪ B)``. So a robot that
stops after step ``k`` in double support can capture exactly
``conv(K_{k-1} ∪ K_k)`` (``K_k``: eq. (2) with ``k`` steps), and one that may
take at most ``N`` steps, each next lift-off at the previous touchdown::

    C_N = union_{k=1}^{N} conv(K_{k-1} ∪ K_k)      (C_0 = K_0 = S_0)       (3)

The bound for a push along the unit vector ``u``: the largest ``s`` with
``[0, s] u`` in ``C_N`` (the ray distance ``rho_N(u)``, equal to the support
function ``h_{C_N}(u)`` when ``u`` is normal to the edge it meets, as for a
push along an axis on rectangles), so::

    a_max = w2 rho_N(u) / (1 - e^{-w T_p})       [m/s^2],   F_max = m a_max

and as ``T_p -> 0`` at fixed impulse ``J = m a T_p`` this tends to the
impulsive limit ``J_N = m w rho_N(u)`` (an impulse moves ``z`` by
``J / (m w)``). With ``N = 0`` it is the ankle-only pulse bound of
:mod:`fri_mpc.bench.capability`. A robot that may take *at most* ``N`` steps
survives along ``u`` up to the end of the segment from the origin that eq. (3)
contains (:func:`capture_distance_m`). With the landing region in line with
the stance foot along ``u`` this is Koolen's ``d_N``; a step that must land
to the side (the legs never cross) gains less forward, and a push towards the
stance foot's side gains nothing from the first step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.spatial import ConvexHull

from ..errors import ParameterError
from ..support import SupportPolygon


def minkowski_combination(terms: Sequence[tuple[float, SupportPolygon]]) -> SupportPolygon:
    """``sum_k c_k P_k`` (Minkowski) of convex polygons ``P_k`` with weights ``c_k >= 0``, as a polygon.

    The vertices of a Minkowski sum of convex polygons are among the sums of
    their vertices; the hull of those sums is the polygon.
    """
    pts = np.zeros((1, 2))
    for c, poly in terms:
        if c < 0 or not math.isfinite(c):
            raise ParameterError("minkowski weight", c, "a finite number >= 0")
        if c == 0.0:
            continue
        pts = (pts[:, None, :] + c * poly.vertices_m[None, :, :]).reshape(-1, 2)
        pts = pts[ConvexHull(pts).vertices] if len(pts) >= 3 else pts
    return SupportPolygon._from_ccw(pts[ConvexHull(pts).vertices])


def koolen_region(omega: float, step_time_s: float, soles: Sequence[SupportPolygon],
                  regions: Sequence[SupportPolygon]) -> SupportPolygon:
    """``K_N`` of eq. (2): the capturable ``z(0) = xi(0) + D(0)`` with ``N = len(regions)`` steps, in [m].

    Koolen's model: after the last touchdown the landed sole alone carries the
    CoP. ``soles[i]``: the sole of the foot in stance after step ``i``
    relative to its ankle (``soles[0]``: the stance foot's, ankle at the
    origin); ``regions[i]``: the landing positions of step ``i + 1`` relative
    to the ankle before it; steps land every ``step_time_s`` from ``t = 0``.
    """
    if len(soles) != len(regions) + 1:
        raise ParameterError("soles", len(soles), f"one more sole than regions ({len(regions) + 1})")
    if not (math.isfinite(step_time_s) and step_time_s > 0):
        raise ParameterError("step_time_s", step_time_s, "a finite time > 0 [s]")
    a = math.exp(-omega * step_time_s)
    n = len(regions)
    terms = [((1.0 - a) * a ** i, soles[i]) for i in range(n)] + [(a ** n, soles[n])]
    terms += [(a ** (i + 1), regions[i]) for i in range(n)]
    return minkowski_combination(terms)


def capture_pieces(omega: float, step_time_s: float, soles: Sequence[SupportPolygon],
                   regions: Sequence[SupportPolygon]) -> list[SupportPolygon]:
    """Convex pieces whose union is ``C_N`` of eq. (3): ``conv(K_{k-1} ∪ K_k)``, ``k = 1 .. N`` (``[K_0]`` for ``N = 0``).

    Capturable with at most ``N`` steps, each ending in double support, in [m];
    arguments as :func:`koolen_region`.
    """
    K = [koolen_region(omega, step_time_s, soles[:k + 1], regions[:k]) for k in range(len(regions) + 1)]
    if len(K) == 1:
        return K
    return [SupportPolygon.hull_of([K[k - 1], K[k]]) for k in range(1, len(K))]


def ray_interval_m(region: SupportPolygon, direction) -> tuple[float, float] | None:
    """``[s_lo, s_hi]`` of the ``s`` with ``s u`` in ``region`` (``u`` the unit ``direction``), in [m]; None if empty."""
    u = np.asarray(direction, float)
    u = u / np.hypot(*u)
    a = region.A @ u
    lo, hi = -math.inf, math.inf
    for ai, bi in zip(a.tolist(), region.b.tolist()):
        if ai > 1e-15:
            hi = min(hi, bi / ai)
        elif ai < -1e-15:
            lo = max(lo, bi / ai)
        elif bi < 0:
            return None
    return (lo, hi) if lo <= hi else None


def ray_distance_m(pieces: Sequence[SupportPolygon], direction) -> float:
    """Largest ``s`` with the whole segment ``[0, s] u`` in the union of ``pieces``, in [m] (0 at the origin)."""
    spans = sorted(iv for iv in (ray_interval_m(p, direction) for p in pieces) if iv is not None)
    reach = 0.0
    if not any(lo <= 1e-12 <= hi + 1e-12 for lo, hi in spans):
        raise ParameterError("capture region", [p.vertices_m.tolist() for p in pieces],
                             "a region that contains the origin (the CoM at rest over the ankle)")
    for lo, hi in spans:
        if lo <= reach + 1e-12:
            reach = max(reach, hi)
    return float(reach)


def capture_distance_m(omega: float, step_time_s: float, soles: Sequence[SupportPolygon],
                       regions: Sequence[SupportPolygon], direction) -> float:
    """``rho_N(u)``: how far ``z(0)`` may lie along ``direction`` with at most ``N`` steps, in [m]."""
    return ray_distance_m(capture_pieces(omega, step_time_s, soles, regions), direction)


def is_capturable(pieces: Sequence[SupportPolygon], z_m, tol_m: float = 0.0) -> bool:
    """Whether ``z = xi + D`` lies in the union of ``pieces`` (within ``tol_m``)."""
    return any(bool(p.contains(np.asarray(z_m, float), tol_m)) for p in pieces)


def koolen_distance_m(edge_m: float, max_step_m: float, omega: float, step_time_s: float, n_steps: float) -> float:
    """Koolen et al.'s ``d_N = r + l_max sum_{i=1}^{N} e^{-i w dt_s}``, in [m] (``n_steps = inf``: the limit)."""
    a = math.exp(-omega * step_time_s)
    if math.isinf(n_steps):
        return edge_m + max_step_m * a / (1.0 - a)
    return edge_m + max_step_m * sum(a ** i for i in range(1, int(n_steps) + 1))


def pulse_bound_mps2(omega: float, distance_m: float, duration_s: float) -> float:
    """Largest acceleration of a rectangular push of ``duration_s`` whose ``D(0)`` stays within ``distance_m``, in [m/s^2].

    ``D(0) = (a / w2) (1 - e^{-w T_p})``, so ``a_max = w2 rho / (1 - e^{-w T_p})``.
    """
    return float(omega * omega * distance_m / -math.expm1(-omega * duration_s))


def impulse_bound_Ns(mass_kg: float, omega: float, distance_m: float) -> float:
    """Koolen's impulsive limit ``J = m w rho``, in [N s]: an impulse ``J`` moves ``z`` by ``J / (m w)``."""
    return float(mass_kg * omega * distance_m)
