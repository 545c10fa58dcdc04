"""Footstep plans: footprints, the phases they make, and their timing.

The phases and the choice of a foot's reference point (its sole's centroid)
are described in :mod:`fri_mpc.walking`.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..config.settings import NAO_MAX_STEP_LENGTH_M, NAO_STEP_WIDTH_RANGE_M, ReferenceSettings, field_spec
from ..errors import ParameterError
from ..support import SupportPolygon, nao_sole

SIDES = ("left", "right")

# Bounds of the generated walks (docs/formulation.md, section 13 (Walking references)), read from the settings
# so that the settings and the plan hold one rule: the ranges of the [reference] fields, and the NAO's own step
# length and width (fri_mpc.config.settings.NAO_*; the [reference] ranges also admit a larger robot's feet,
# reference.feet, whose plan has its own limits: fri_mpc/walking/feet.py).
MAX_STEPS = int(field_spec(ReferenceSettings, "n_steps").high)
MAX_STEP_LENGTH_M = NAO_MAX_STEP_LENGTH_M
STEP_WIDTH_RANGE_M = NAO_STEP_WIDTH_RANGE_M
MAX_TURN_PER_STEP_RAD = field_spec(ReferenceSettings, "turn_per_step_rad").high
#: every phase duration shares one bound (single, double, initial and final double support)
MAX_PHASE_S = field_spec(ReferenceSettings, "single_support_s").high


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


#: the [reference] keys a generated walk reads (fri_mpc.config.settings.ReferenceSettings)
WALK_KEYS = ("n_steps", "step_length_m", "step_width_m", "turn_per_step_rad", "single_support_s",
             "double_support_s", "initial_double_support_s", "final_double_support_s", "first_swing")


def walk_arguments(reference: ReferenceSettings) -> dict:
    """The generator's arguments from ``[reference]``: a straight walk (``kind = "walk"``) is a turn of 0."""
    args = {key: getattr(reference, key) for key in WALK_KEYS}
    if reference.kind != "walk_turn":
        args["turn_per_step_rad"] = 0.0
    return args


def check_walk(n_steps, turn_per_step_rad, first_swing) -> float:
    """Refuse a step count, a turn or a first swing side no walk may have; return the turn in [rad]."""
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or not 1 <= n_steps <= MAX_STEPS:
        raise ParameterError("reference.n_steps", n_steps, f"an integer in [1, {MAX_STEPS}]")
    turn = _real("reference.turn_per_step_rad", turn_per_step_rad)
    if abs(turn) > MAX_TURN_PER_STEP_RAD:
        raise ParameterError("reference.turn_per_step_rad", turn_per_step_rad,
                             f"an angle in [-{MAX_TURN_PER_STEP_RAD}, {MAX_TURN_PER_STEP_RAD}] rad")
    if first_swing not in SIDES:
        raise ParameterError("reference.first_swing", first_swing, "'left' or 'right'")
    return turn


def arc_footprints(mid_m, heading_rad: float, width_m: float, n_steps: int, step_length_m: float,
                   turn_per_step_rad: float, first_swing: str) -> list[tuple[tuple[float, float], float, str]]:
    """``(position, yaw, side)`` of the two standing feet and of every step of a walk along a circular arc.

    The walk's midline starts at ``mid_m`` (the standing ankles' midpoint)
    heading ``heading_rad`` and advances ``step_length_m`` per step along
    chords of a circle of radius ``step_length_m / (2 sin(turn / 2))``,
    turning by ``turn_per_step_rad`` per step; each foot sits ``width_m / 2``
    to its side of the midline, yawed with it; ``first_swing`` stands first
    in the list and steps first. The one geometry of every generated walk
    (NAO soles: :meth:`FootstepPlan.turning`; a robot's own:
    :func:`fri_mpc.walking.feet.walk_on_feet`).
    """
    other = {"left": "right", "right": "left"}
    offset = {"left": 0.5 * width_m, "right": -0.5 * width_m}

    def foot(midline, yaw, side):
        lateral = np.array([-math.sin(yaw), math.cos(yaw)]) * offset[side]
        return tuple(midline + lateral), yaw, side

    mid = np.asarray(mid_m, dtype=float)
    side = first_swing
    prints = [foot(mid, heading_rad, side), foot(mid, heading_rad, other[side])]
    yaw = heading_rad
    for _ in range(n_steps):
        chord = yaw + 0.5 * turn_per_step_rad  # direction of the chord of the arc
        mid = mid + step_length_m * np.array([math.cos(chord), math.sin(chord)])
        yaw += turn_per_step_rad
        prints.append(foot(mid, yaw, side))
        side = other[side]
    return prints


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
    single_support_s: float
    double_support_s: float
    initial_double_support_s: float
    final_double_support_s: float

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
    def from_settings(cls, reference: ReferenceSettings) -> "FootstepPlan":
        """The walk of a ``[reference]`` section on NAO soles: ``kind = "walk_turn"`` turns, any other is straight."""
        return cls.turning(**walk_arguments(reference))

    @classmethod
    def straight(
        cls,
        n_steps: int,
        step_length_m: float,
        step_width_m: float,
        single_support_s: float,
        double_support_s: float,
        initial_double_support_s: float,
        final_double_support_s: float,
        first_swing: str,
        *,
        start_m=(0.0, 0.0),
        heading_rad: float = 0.0,
    ) -> "FootstepPlan":
        """A straight walk: step ``k`` lands ``k * step_length_m`` ahead of the start.

        ``start_m`` is where the CoM starts at rest: the midpoint of the two
        initial sole centroids, in [m] (the ankles are 0.0315 m behind it).
        ``first_swing`` is the side of the first step. The last two feet are
        ``step_length_m`` apart along the walk. The durations are those of
        the ``[reference]`` keys of the same names.
        """
        return cls.turning(
            n_steps, step_length_m, step_width_m, 0.0, single_support_s, double_support_s,
            initial_double_support_s, final_double_support_s, first_swing, start_m=start_m, heading_rad=heading_rad,
        )

    @classmethod
    def turning(
        cls,
        n_steps: int,
        step_length_m: float,
        step_width_m: float,
        turn_per_step_rad: float,
        single_support_s: float,
        double_support_s: float,
        initial_double_support_s: float,
        final_double_support_s: float,
        first_swing: str,
        *,
        start_m=(0.0, 0.0),
        heading_rad: float = 0.0,
    ) -> "FootstepPlan":
        """A walk on NAO soles along a circular arc (positive turn: to the left); :func:`arc_footprints`.

        Step ``k`` is yawed by ``heading_rad + k * turn_per_step_rad`` and
        placed ``step_width_m / 2`` to its side of the midline. Other
        arguments as in :meth:`straight`.
        """
        turn = check_walk(n_steps, turn_per_step_rad, first_swing)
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
        start = np.asarray(_pair("reference.start_m", start_m))
        heading = _real("reference.heading_rad", heading_rad)
        # initial ankle midpoint: the sole centroids are 0.0315 m ahead of the ankles
        ahead = polygon_centroid(nao_sole("left"))[0]
        mid = start - ahead * np.array([math.cos(heading), math.sin(heading)])
        prints = arc_footprints(mid, heading, width, int(n_steps), length, turn, first_swing)
        steps = tuple(Footstep(position, yaw, side) for position, yaw, side in prints)
        key, value = ("reference.turn_per_step_rad", turn_per_step_rad) if turn else ("reference.step_width_m", step_width_m)
        return cls.assemble(steps, single_support_s, double_support_s, initial_double_support_s,
                            final_double_support_s, key, value)

    @classmethod
    def assemble(cls, steps, single_support_s, double_support_s, initial_double_support_s, final_double_support_s,
                 key: str, value) -> "FootstepPlan":
        """The plan of generated ``steps``; feet that collide are refused as ``key = value``, the parameter that
        placed them."""
        try:
            return cls(tuple(steps), single_support_s, double_support_s, initial_double_support_s,
                       final_double_support_s)
        except ParameterError as exc:
            if exc.name != "reference.footsteps":
                raise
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
