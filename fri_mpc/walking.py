"""Walking reference: footsteps, support phases, and the LIPM CoM that goes with them.

A :class:`FootstepPlan` is an ordered list of footprints and the phase
timing (docs/formulation.md, section 13 (Walking references)). Footprint ``f_0`` and ``f_1`` are the
two feet standing at ``t = 0``; ``f_{k+1}`` is where step ``k`` lands
(``k = 1..n``). The phases are::

    DSP_0   feet f_0, f_1   initial double support, initial_double_support_s
    SSP_k   stance f_k      single support, the swing foot goes f_{k-1} -> f_{k+1}
    DSP_k   feet f_k, f_k+1 double support between steps, double_support_s (the
                            paper's td is the DSP-to-SSP change time)
    DSP_n   feet f_n, f_n+1 final double support, final_double_support_s

The support polygon of a phase is the stance sole, or the convex hull of both
soles (yawed soles included): :class:`WalkingSchedule`.

FRI/CoP reference point of a foot: the centroid of its sole. For the NAO sole
(x in [-0.047, 0.110], y in [-0.038, 0.050] m about the ankle) it is
0.0315 m ahead of the ankle and 0.006 m outboard, 0.044 m from both long
edges; the ankle is only 0.038 m from the inner edge. The centroid is a
point of the sole farthest from its edges (all lie on its long axis), so it leaves
the most room for a disturbance: ``w2 * 0.044 = 1.35 m/s^2`` of constant push
instead of 1.17 m/s^2 (docs/formulation.md, section 9 (Capture bounds)). A segment between two
centroids keeps that 0.044 m from the edges of the hull of both soles (the
hull contains the discs of radius 0.044 m around both centroids), so the
reference is at least 0.044 m inside its polygon throughout.

FRI reference ``p(t)`` (:class:`WalkingReference`): piecewise linear through
knots ``(t_i, p_i)``: constant at the stance centroid in single support,
linear from one centroid to the next in double support, from the start point
``p_0`` (midpoint of the two initial centroids, where the CoM starts at
rest) to the first stance centroid in the initial DSP, and from the last
stance centroid to the midpoint of the last two in the final DSP; constant
before ``t_0 = 0`` and after the last knot ``t_K``.

CoM reference: the bounded solution of ``x'' = w2 (x - p(t))``. With the
divergent component of motion ``xi = x + x'/w``::

    xi' = w (xi - p),    x' = -w (x - xi)

Bounded: ``xi(t) = int_t^inf w e^{-w (s - t)} p(s) ds``, so ``xi = p_K``
after the last knot. On segment ``i`` (``h_i = t_{i+1} - t_i``, slope
``m_i = (p_{i+1} - p_i) / h_i``, ``tau = t - t_i``, ``sigma = t_{i+1} - t``)
the particular solution of ``xi' = w (xi - p)`` is ``p + m_i / w``, so::

    xi(t) - p(t) = m_i / w + E_i e^{-w sigma},   E_i = xi_{i+1} - p_{i+1} - m_i / w
    xi_i = p_i + m_i / w + E_i e^{-w h_i}                       (backward, from xi_K = p_K)

Then ``x' + w x = w xi`` has the particular solution ``p + (E_i / 2) e^{-w sigma}``::

    x(t) - p(t) = (E_i / 2) e^{-w sigma} + C_i e^{-w tau},   C_i = x_i - p_i - (E_i / 2) e^{-w h_i}
    x_{i+1} = p_{i+1} + E_i / 2 + C_i e^{-w h_i}                (forward, from x_0)

and ``x' = w (xi - x)``, ``x'' = w2 (x - p)``, so the eq.-(9) FRI
``x - x'' / w2`` is ``p`` to round-off. Every exponent is ``<= 0`` (``tau``,
``sigma`` in ``[0, h_i]``): nothing grows, whatever the walk's length. After
the last knot ``x - p_K = (x_K - p_K) e^{-w (t - t_K)}``.

Initial condition. Starting at rest at ``p_0`` requires ``xi(0) = p_0``, but
the bounded ``xi(0)`` is a weighted average of the future ``p``, which moves
to the stance foot: the CoM must already be moving. Holding ``p`` at
``p_0`` only shrinks the mismatch like ``e^{-w T}`` (NAO, 10 cm step width,
shift in the last 0.1 s: 0.26 mm, i.e. 1.4 mm/s of initial CoM velocity,
after a 1 s initial DSP; 1 um only after 2 s). Instead the initial DSP has
one extra knot at its midpoint, ``q``, chosen so that ``xi(0) = p_0``
exactly (``xi(0)`` is affine in ``q``): the CoP first moves towards the
swing foot, which pushes the CoM towards the stance foot, the anticipatory
postural adjustment of human gait initiation. With the NAO defaults (0.5 s
initial DSP) ``q`` is 0.017 m from ``p_0`` towards the swing foot, well inside
both soles' hull; the CoM then starts at rest at ``p_0`` to round-off and the
reference is at rest at ``p_0`` for ``t <= 0`` as well. A too short initial
DSP needs a ``q`` outside the feet and is refused.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .errors import ParameterError
from .model import LIPMParameters
from .reference import Reference, ReferenceSample
from .support import SupportPolygon, SupportSchedule, nao_sole

SIDES = ("left", "right")

# NAO-plausible bounds of the generated walks (docs/formulation.md, section 13 (Walking references)).
MAX_STEPS = 10000
MAX_STEP_LENGTH_M = 0.08
# The NAO sole's inner edge is 0.038 m from the ankle: ankles closer than
# 0.076 m put both soles on the same ground.
STEP_WIDTH_RANGE_M = (0.08, 0.20)
MAX_TURN_PER_STEP_RAD = 0.5
MAX_PHASE_S = 10.0


def _real(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(name, value, "a real number")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(name, value, "a finite number")
    return v


def _duration(name: str, value) -> float:
    v = _real(name, value)
    if not 0.0 < v <= MAX_PHASE_S:
        raise ParameterError(name, value, f"a duration in (0, {MAX_PHASE_S:g}] s")
    return v


def _pair(name: str, value) -> tuple[float, float]:
    try:
        x, y = value
    except (TypeError, ValueError):
        raise ParameterError(name, value, "a pair [x, y] in m") from None
    try:
        return (_real(name, x), _real(name, y))
    except ParameterError:
        raise ParameterError(name, value, "a pair [x, y] of finite numbers in m") from None


def _rotation(yaw_rad: float) -> np.ndarray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s], [s, c]])


def polygon_centroid(polygon: SupportPolygon) -> np.ndarray:
    """Area centroid of a bounded polygon (shoelace formula), in [m]."""
    v = polygon.vertices_m
    nxt = np.roll(v, -1, axis=0)
    cross = v[:, 0] * nxt[:, 1] - nxt[:, 0] * v[:, 1]
    area = 0.5 * cross.sum()
    return ((v + nxt) * cross[:, None]).sum(axis=0) / (6.0 * area)


def _overlap(p: SupportPolygon, q: SupportPolygon, tol_m: float = 1e-12) -> bool:
    """Whether two convex polygons share interior points (separating-axis test)."""
    for a, b in ((p, q), (q, p)):
        # an edge of ``a`` with every vertex of ``b`` on or beyond its line separates them
        if np.any(np.min(b.vertices_m @ a.A.T - a.b, axis=0) >= -tol_m):
            return False
    return True


# --------------------------------------------------------------------------
# Footsteps and the plan
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Footstep:
    """One footprint.

    Attributes
    ----------
    position_m:
        ``(x, y)`` of the ankle on the ground, in [m].
    yaw_rad:
        Heading of the foot (its x axis) from the world x axis, in [rad].
    side:
        ``"left"`` or ``"right"``.
    """

    position_m: tuple[float, float]
    yaw_rad: float = 0.0
    side: str = "left"

    def __post_init__(self) -> None:
        object.__setattr__(self, "position_m", _pair("footstep.position_m", self.position_m))
        object.__setattr__(self, "yaw_rad", _real("footstep.yaw_rad", self.yaw_rad))
        if self.side not in SIDES:
            raise ParameterError("footstep.side", self.side, "'left' or 'right'")

    def sole(self) -> SupportPolygon:
        """The NAO sole of this foot, placed and yawed, in [m]."""
        return nao_sole(self.side).transformed(self.position_m, self.yaw_rad)

    @property
    def centre_m(self) -> np.ndarray:
        """FRI/CoP reference point of the foot: the centroid of its sole, in [m]."""
        local = polygon_centroid(nao_sole(self.side))
        return np.asarray(self.position_m) + _rotation(self.yaw_rad) @ local


@dataclass(frozen=True)
class WalkingPhase:
    """One support phase of a plan.

    Attributes
    ----------
    kind:
        ``"double"`` or ``"single"``.
    index:
        Position in the plan's phase sequence (0 = initial double support).
    start_s, end_s:
        Time interval ``[start_s, end_s)``, in [s].
    feet:
        Footsteps on the ground: ``(f_j, f_j+1)`` in double support (the
        earlier one first), ``(stance,)`` in single support.
    """

    kind: str
    index: int
    start_s: float
    end_s: float
    feet: tuple[Footstep, ...]

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    @property
    def stance(self) -> Footstep:
        """The stance foot of a single-support phase."""
        if self.kind != "single":
            raise ValueError(f"phase {self.index} is a double-support phase: it has two stance feet")
        return self.feet[0]

    def support_polygon(self) -> SupportPolygon:
        """The stance sole, or the convex hull of both soles."""
        soles = [f.sole() for f in self.feet]
        return soles[0] if len(soles) == 1 else SupportPolygon.hull_of(soles)


@dataclass(frozen=True)
class FootstepPlan:
    """Footprints and phase timing of a walk (module docstring: phase layout).

    Attributes
    ----------
    footsteps:
        ``(f_0, f_1, ..., f_{n+1})``: ``f_0``, ``f_1`` stand at ``t = 0``
        (``f_0`` swings first), ``f_{k+1}`` is step ``k``; sides alternate.
    single_support_s:
        Duration of every single-support phase, in [s].
    double_support_s:
        Duration of every double support between two steps (the paper's td,
        the DSP-to-SSP change time, Table I: 0.1 s), in [s].
    initial_double_support_s:
        Both feet down before the first step; the FRI goes from the
        midpoint of the feet to the first stance foot, in [s]. It must be
        long enough for the CoM to start at rest (module docstring); 0.5 s
        suits NAO.
    final_double_support_s:
        The FRI settles from the last stance foot to the midpoint of the last
        two feet, in [s]. 0.5 s is about three CoM time constants ``1/w``.
    """

    footsteps: tuple[Footstep, ...]
    single_support_s: float = 0.4
    double_support_s: float = 0.1
    initial_double_support_s: float = 0.5
    final_double_support_s: float = 0.5

    def __post_init__(self) -> None:
        try:
            steps = tuple(self.footsteps)
        except TypeError:
            raise ParameterError("reference.footsteps", self.footsteps, "a sequence of Footstep") from None
        if len(steps) < 3 or not all(isinstance(f, Footstep) for f in steps):
            raise ParameterError(
                "reference.footsteps", self.footsteps, "at least 3 Footstep (two standing feet, one step)"
            )
        for k in range(len(steps) - 1):
            if steps[k].side == steps[k + 1].side:
                raise ParameterError(
                    "reference.footsteps",
                    self.footsteps,
                    f"alternating sides (footsteps {k} and {k + 1} are both {steps[k].side})",
                )
        object.__setattr__(self, "footsteps", steps)
        for name in ("single_support_s", "double_support_s", "initial_double_support_s", "final_double_support_s"):
            object.__setattr__(self, name, _duration(f"reference.{name}", getattr(self, name)))
        soles = self.foot_polygons()
        for k in range(len(steps) - 1):  # the two feet of each double support
            if _overlap(soles[k], soles[k + 1]):
                raise ParameterError(
                    "reference.footsteps", self.footsteps, f"soles that do not overlap (footsteps {k} and {k + 1} do)"
                )

    # -- constructors -------------------------------------------------------

    @classmethod
    def straight(
        cls,
        n_steps: int = 10,
        step_length_m: float = 0.04,
        step_width_m: float = 0.10,
        single_support_s: float = 0.4,
        double_support_s: float = 0.1,
        *,
        initial_double_support_s: float = 0.5,
        final_double_support_s: float = 0.5,
        first_swing: str = "right",
        start_m=(0.0, 0.0),
        heading_rad: float = 0.0,
    ) -> "FootstepPlan":
        """A straight walk: step ``k`` lands ``k * step_length_m`` ahead of the start.

        ``start_m`` is where the CoM starts at rest: the midpoint of the two
        initial sole centroids, in [m] (the ankles are 0.0315 m behind it).
        ``first_swing`` is the side of the first step. The last two feet are
        ``step_length_m`` apart along the walk.
        """
        return cls.turning(
            n_steps,
            step_length_m,
            step_width_m,
            0.0,
            single_support_s,
            double_support_s,
            initial_double_support_s=initial_double_support_s,
            final_double_support_s=final_double_support_s,
            first_swing=first_swing,
            start_m=start_m,
            heading_rad=heading_rad,
        )

    @classmethod
    def turning(
        cls,
        n_steps: int = 10,
        step_length_m: float = 0.04,
        step_width_m: float = 0.10,
        turn_per_step_rad: float = 0.15,
        single_support_s: float = 0.4,
        double_support_s: float = 0.1,
        *,
        initial_double_support_s: float = 0.5,
        final_double_support_s: float = 0.5,
        first_swing: str = "right",
        start_m=(0.0, 0.0),
        heading_rad: float = 0.0,
    ) -> "FootstepPlan":
        """A walk along a circular arc (positive turn: to the left).

        The walk's midline advances ``step_length_m`` per step along chords
        of a circle of radius ``step_length_m / (2 sin(turn / 2))``, turning
        by ``turn_per_step_rad`` per step; step ``k`` is yawed by
        ``heading_rad + k * turn_per_step_rad`` and placed
        ``step_width_m / 2`` to its side of the midline. Other arguments as
        in :meth:`straight`.
        """
        if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or not 1 <= n_steps <= MAX_STEPS:
            raise ParameterError("reference.n_steps", n_steps, f"an integer in [1, {MAX_STEPS}]")
        length = _real("reference.step_length_m", step_length_m)
        if abs(length) > MAX_STEP_LENGTH_M:
            raise ParameterError(
                "reference.step_length_m", step_length_m, f"a length in [-{MAX_STEP_LENGTH_M}, {MAX_STEP_LENGTH_M}] m (NAO)"
            )
        width = _real("reference.step_width_m", step_width_m)
        lo, hi = STEP_WIDTH_RANGE_M
        if not lo <= width <= hi:
            raise ParameterError(
                "reference.step_width_m", step_width_m, f"a width in [{lo}, {hi}] m (NAO soles must not overlap)"
            )
        turn = _real("reference.turn_per_step_rad", turn_per_step_rad)
        if abs(turn) > MAX_TURN_PER_STEP_RAD:
            raise ParameterError(
                "reference.turn_per_step_rad",
                turn_per_step_rad,
                f"an angle in [-{MAX_TURN_PER_STEP_RAD}, {MAX_TURN_PER_STEP_RAD}] rad",
            )
        if first_swing not in SIDES:
            raise ParameterError("reference.first_swing", first_swing, "'left' or 'right'")
        start = np.asarray(_pair("reference.start_m", start_m))
        heading = _real("reference.heading_rad", heading_rad)

        other = {"left": "right", "right": "left"}
        offset = {"left": 0.5 * width, "right": -0.5 * width}
        # initial ankle midpoint: the sole centroids are 0.0315 m ahead of the ankles
        ahead = polygon_centroid(nao_sole("left"))[0]
        mid = start - ahead * np.array([math.cos(heading), math.sin(heading)])

        def foot(midline, yaw, side):
            lateral = np.array([-math.sin(yaw), math.cos(yaw)]) * offset[side]
            return Footstep(tuple(midline + lateral), yaw, side)

        side = first_swing
        steps = [foot(mid, heading, side), foot(mid, heading, other[side])]
        yaw = heading
        for _ in range(int(n_steps)):
            chord = yaw + 0.5 * turn  # direction of the chord of the arc
            mid = mid + length * np.array([math.cos(chord), math.sin(chord)])
            yaw += turn
            steps.append(foot(mid, yaw, side))
            side = other[side]
        try:
            return cls(
                tuple(steps), single_support_s, double_support_s, initial_double_support_s, final_double_support_s
            )
        except ParameterError as exc:
            if exc.name != "reference.footsteps":
                raise
            if turn:
                key, value = "reference.turn_per_step_rad", turn_per_step_rad
            else:
                key, value = "reference.step_width_m", step_width_m
            raise ParameterError(key, value, f"a walk whose feet do not collide ({exc.expected})") from None

    # -- phases -------------------------------------------------------------

    @property
    def n_steps(self) -> int:
        return len(self.footsteps) - 2

    @cached_property
    def phases(self) -> tuple[WalkingPhase, ...]:
        """All phases in order: DSP_0, SSP_1, DSP_1, ..., SSP_n, DSP_n."""
        f, n = self.footsteps, self.n_steps
        out = [WalkingPhase("double", 0, 0.0, self.initial_double_support_s, (f[0], f[1]))]
        t = self.initial_double_support_s
        for k in range(1, n + 1):
            out.append(WalkingPhase("single", len(out), t, t + self.single_support_s, (f[k],)))
            t += self.single_support_s
            dur = self.double_support_s if k < n else self.final_double_support_s
            out.append(WalkingPhase("double", len(out), t, t + dur, (f[k], f[k + 1])))
            t += dur
        return tuple(out)

    @cached_property
    def _starts(self) -> list[float]:
        return [ph.start_s for ph in self.phases]

    @property
    def duration_s(self) -> float:
        """End of the final double support, in [s]; the FRI reference is constant after it."""
        return self.phases[-1].end_s

    @property
    def switch_times_s(self) -> np.ndarray:
        """Times of every DSP-to-SSP change (the paper's td), in [s]."""
        return np.array([ph.start_s for ph in self.phases if ph.kind == "single"])

    def phase_index(self, time_s: float) -> int:
        """Index of the phase in force at ``time_s``: 0 before the start, the last one after the end."""
        return max(bisect.bisect_right(self._starts, float(time_s)) - 1, 0)

    def phase_at(self, time_s: float) -> WalkingPhase:
        """The phase in force at ``time_s`` (intervals ``[start, end)``)."""
        return self.phases[self.phase_index(time_s)]

    @cached_property
    def _polygons(self) -> tuple[SupportPolygon, ...]:
        return tuple(f.sole() for f in self.footsteps)

    def foot_polygons(self) -> tuple[SupportPolygon, ...]:
        """The sole of every footstep, in the order of :attr:`footsteps`."""
        return self._polygons

    def initial_com_m(self) -> np.ndarray:
        """Where the CoM starts at rest: the midpoint of the two initial sole centroids, in [m]."""
        return 0.5 * (self.footsteps[0].centre_m + self.footsteps[1].centre_m)


# --------------------------------------------------------------------------
# Support schedule
# --------------------------------------------------------------------------


class WalkingSchedule(SupportSchedule):
    """Support polygon of each phase of a plan: stance sole, or both soles' hull.

    Before the start the initial feet's hull holds, after the end the last
    two feet's hull. Polygons are built once per phase; a look-up is a
    bisection over the phase start times.
    """

    def __init__(self, plan: FootstepPlan) -> None:
        self.plan = plan
        self._phase_polygons = tuple(ph.support_polygon() for ph in plan.phases)
        self._starts = np.array([ph.start_s for ph in plan.phases])
        self._start_list = self._starts.tolist()
        super().__init__(self._phase_polygons[0])

    @property
    def phase_polygons(self) -> tuple[SupportPolygon, ...]:
        """One polygon per phase, in the order of ``plan.phases``."""
        return self._phase_polygons

    def known_polygons(self) -> tuple[SupportPolygon, ...]:
        """Every phase's polygon (the schedule returns no other)."""
        return self._phase_polygons

    def polygon_at(self, time_s: float) -> SupportPolygon:
        i = bisect.bisect_right(self._start_list, time_s) - 1
        return self._phase_polygons[i if i > 0 else 0]

    def polygons_over(self, times_s) -> list[SupportPolygon]:
        idx = np.searchsorted(self._starts, np.asarray(times_s, dtype=float).ravel(), side="right") - 1
        polys = self._phase_polygons
        return [polys[i] for i in np.maximum(idx, 0).tolist()]


# --------------------------------------------------------------------------
# Reference
# --------------------------------------------------------------------------


def _dcm_at_knots(omega: float, times: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bounded DCM at every knot, by the backward recursion of the module docstring."""
    h = np.diff(times)[:, None]
    m = np.diff(points, axis=0) / h
    decay = np.exp(-omega * h)
    xi = np.empty_like(points)
    xi[-1] = points[-1]
    for i in range(len(h) - 1, -1, -1):
        xi[i] = points[i] + m[i] / omega + decay[i] * (xi[i + 1] - points[i + 1] - m[i] / omega)
    return xi


@dataclass(frozen=True)
class WalkingReference(Reference):
    """LIPM CoM reference of a footstep plan; its eq.-(9) FRI is the plan's CoP path.

    Attributes
    ----------
    params:
        Model the reference is expressed with (sets ``w``).
    plan:
        The footsteps and timing; default: the NAO straight walk.

    Raises :class:`ParameterError` naming ``reference.initial_double_support_s``
    when the initial DSP is too short for the CoM to start at rest with the
    CoP inside the feet (module docstring).
    """

    params: LIPMParameters
    plan: FootstepPlan = field(default_factory=FootstepPlan.straight)
    #: the CoP shift at the middle of the initial DSP that starts the CoM at rest, in [m]
    initiation_point_m: np.ndarray = field(init=False, repr=False, compare=False)
    _knot_t: np.ndarray = field(init=False, repr=False, compare=False)
    _knot_p: np.ndarray = field(init=False, repr=False, compare=False)
    _seg: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.plan, FootstepPlan):
            raise ParameterError("reference.plan", self.plan, "a FootstepPlan")
        w = self.params.omega
        plan = self.plan
        p0 = plan.initial_com_m()
        t_init = plan.initial_double_support_s
        times = [0.0, 0.5 * t_init, t_init]
        points = [p0, p0, plan.footsteps[1].centre_m]  # the middle knot is solved for below
        for ph in plan.phases[1:]:
            times.append(ph.end_s)
            if ph.kind == "single":
                points.append(ph.stance.centre_m)
            elif ph.index < len(plan.phases) - 1:
                points.append(ph.feet[1].centre_m)
            else:
                points.append(0.5 * (ph.feet[0].centre_m + ph.feet[1].centre_m))
        t = np.array(times)
        pts = np.array(points, dtype=float)
        # xi(0) is affine in the middle knot q: xi0(q) = alpha + beta q (same beta on both axes)
        pts[1] = 0.0
        alpha = _dcm_at_knots(w, t, pts)[0]
        pts[1] = 1.0
        beta = _dcm_at_knots(w, t, pts)[0] - alpha
        q = (p0 - alpha) / beta
        pts[1] = q
        first = plan.phases[0].support_polygon()
        margin = float(first.signed_margin(q))
        if not margin < 0.0:
            raise ParameterError(
                "reference.initial_double_support_s",
                plan.initial_double_support_s,
                f"a longer initial double support: starting the CoM at rest needs the CoP at {q.round(4).tolist()} m, "
                f"{margin:.3g} m outside the feet",
            )
        object.__setattr__(self, "initiation_point_m", q)
        object.__setattr__(self, "_knot_t", t)
        object.__setattr__(self, "_knot_p", pts)
        object.__setattr__(self, "_seg", self._segments(w, t, pts))

    @staticmethod
    def _segments(w: float, t: np.ndarray, p: np.ndarray) -> tuple:
        """Per-segment constants: a head (t < 0), the K segments, a tail (t > t_K)."""
        h = np.diff(t)[:, None]
        m = np.diff(p, axis=0) / h
        xi = _dcm_at_knots(w, t, p)
        decay = np.exp(-w * h)
        E = xi[1:] - p[1:] - m / w
        x = np.empty_like(p)
        x[0] = p[0]  # at rest at the start point (xi[0] = p[0] to round-off)
        C = np.empty_like(m)
        for i in range(len(h)):
            C[i] = x[i] - p[i] - 0.5 * E[i] * decay[i]
            x[i + 1] = p[i + 1] + 0.5 * E[i] + C[i] * decay[i]
        z = np.zeros((1, 2))
        start = np.concatenate([[t[0]], t[:-1], [t[-1]]])
        end = np.concatenate([[t[0]], t[1:], [t[-1]]])
        p_start = np.concatenate([p[:1], p[:-1], p[-1:]])
        slope = np.concatenate([z, m, z])
        E_all = np.concatenate([z, E, z])
        C_all = np.concatenate([z, C, x[-1:] - p[-1:]])
        return start, end, p_start, slope, E_all, C_all

    # -- evaluation -----------------------------------------------------------

    def _evaluate(self, time_s):
        """``(p, xi - p, x - p)`` at ``time_s``, each of shape ``t.shape + (2,)``."""
        t = np.asarray(time_s, dtype=float)
        flat = t.reshape(-1)
        start, end, p_start, slope, E, C = self._seg
        j = np.searchsorted(self._knot_t, flat, side="right")  # 0: head, K+1: tail
        tau = np.maximum(flat - start[j], 0.0)[:, None]
        sigma = np.maximum(end[j] - flat, 0.0)[:, None]
        w = self.params.omega
        e_sigma = np.exp(-w * sigma)
        p = p_start[j] + slope[j] * tau
        dev_xi = slope[j] / w + E[j] * e_sigma
        dev_x = 0.5 * E[j] * e_sigma + C[j] * np.exp(-w * tau)
        shape = t.shape + (2,)
        return p.reshape(shape), dev_xi.reshape(shape), dev_x.reshape(shape)

    def sample(self, time_s) -> ReferenceSample:
        p, dev_xi, dev_x = self._evaluate(time_s)
        w, w2 = self.params.omega, self.params.omega2
        return ReferenceSample(p + dev_x, w * (dev_xi - dev_x), w2 * dev_x, p)

    def fri_reference(self, time_s) -> np.ndarray:
        """The planned FRI/CoP path ``p_ref(t)``, in [m] (equal to ``sample(t).fri_m``)."""
        return self._evaluate(time_s)[0]

    def dcm(self, time_s) -> np.ndarray:
        """Divergent component of motion ``xi = x + x'/w`` of the reference, in [m]."""
        p, dev_xi, _ = self._evaluate(time_s)
        return p + dev_xi

    def fri_knots(self) -> tuple[np.ndarray, np.ndarray]:
        """``(times_s, points_m)`` of the piecewise-linear FRI path (copies)."""
        return self._knot_t.copy(), self._knot_p.copy()

    def schedule(self) -> WalkingSchedule:
        """The support schedule of the same plan."""
        return WalkingSchedule(self.plan)

    @property
    def initial_com_m(self) -> np.ndarray:
        """CoM at ``t <= 0`` (at rest), in [m]: a simulation should start there."""
        return self._knot_p[0].copy()

    @property
    def final_fri_m(self) -> np.ndarray:
        """Where the FRI and the CoM settle: the midpoint of the last two sole centroids, in [m]."""
        return self._knot_p[-1].copy()

    def max_abs_com_m(self, duration_s: float) -> float:
        """Largest ``|x_des|`` per coordinate over ``[0, duration_s]`` (sampled finely), in [m]."""
        t = np.linspace(0.0, float(duration_s), 4001)
        return float(np.max(np.abs(self.sample(t).com_m)))
