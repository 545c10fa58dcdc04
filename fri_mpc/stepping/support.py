"""The support polygon of a robot that may step: a schedule that the controller's footstep commands extend.

On the LIPM engine a step is the support polygon switching at touchdown (a
massless swing leg, docs/formulation.md, section 16 (Push recovery by stepping)):

- until the first lift-off (and between a touchdown and the next lift-off)
  the feet on the ground carry the CoP: one sole at the start (the capability
  scenarios stand on one foot, the other free to swing), the double-support
  hull of both soles after a touchdown;
- a lift-off (the first footstep command of a step) leaves the stance sole
  alone; the landing may still be moved until touchdown, which comes at the
  commanded time but no earlier than ``min_swing_time_s`` after lift-off;
- at touchdown the support becomes the hull of the stance sole and the landed
  one (its sole the stance sole mirrored: the other foot), until the next
  lift-off, when the landed foot becomes the stance foot.

Landings are clipped to the reachable region of the swing foot
(:class:`~fri_mpc.stepping.region.ReachableRegion`, relative to the stance
ankle) and counted when clipped; commands beyond ``max_steps`` are ignored
and counted. The same object is the plant's, the controller's and the
metrics' schedule, so all see the polygon in force. :attr:`fall_support` is
the schedule the DCM fall test reads: while steps remain, the hull of the
polygon in force and of every sole the remaining steps can land (a DCM there
may still be caught by stepping).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..support import SupportPolygon, SupportSchedule
from .bounds import minkowski_combination
from .policy import ESTIMATE_EVERYWHERE, StepPolicy
from .region import ReachableRegion, mirrored, other

#: times closer than this are the same instant, in [s] (a touchdown computed as ``t + swing`` is off the
#: control grid ``k T`` by rounding)
TIME_TOL_S = 1e-9


@dataclass(frozen=True)
class Footstep:
    """A footstep command: where the swing ankle lands, in [m] (world), and when, in [s]."""

    landing_m: tuple[float, float]
    touchdown_s: float


@dataclass(frozen=True)
class StepTaken:
    """One step of a run: lift-off and touchdown times in [s], the landed ankle in [m], the foot that moved."""

    lift_off_s: float
    touchdown_s: float
    landing_m: tuple[float, float]
    foot: str
    clipped: bool


class SteppingSupport(SupportSchedule):
    """Support schedule of a robot standing on one sole that may take up to ``max_steps`` steps.

    Parameters
    ----------
    stance_sole:
        The stance sole in world coordinates at ``t = 0``.
    stance_ankle_m:
        Its ankle, in [m] (world).
    region:
        Landing positions relative to the stance ankle.
    first_swing_foot:
        ``"left"`` or ``"right"``: the foot that takes the first step.
    min_swing_time_s:
        Shortest lift-off to touchdown, in [s].
    max_steps:
        Steps allowed in a run.
    standing:
        The polygon in force until the first lift-off, when both feet stand at ``t = 0`` (a humanoid's hull of
        both soles, containing ``stance_sole``); None: the stance sole alone.
    policy:
        Where a stepping controller reads its disturbance estimate (:class:`~fri_mpc.stepping.policy.StepPolicy`,
        from ``[stepping]``); None: :data:`~fri_mpc.stepping.policy.ESTIMATE_EVERYWHERE`.
    """

    can_step = True

    def __init__(self, stance_sole: SupportPolygon, stance_ankle_m, region: ReachableRegion, first_swing_foot: str,
                 min_swing_time_s: float, max_steps: int, standing: SupportPolygon | None = None,
                 policy: StepPolicy | None = None) -> None:
        if not stance_sole.is_bounded:
            raise ConfigError("support.kind", "unbounded", "a sole to step from when stepping.enabled = true")
        super().__init__(stance_sole if standing is None else standing)
        self.region = region
        self.first_swing_foot = other(other(first_swing_foot))  # validates the name
        self.min_swing_time_s = float(min_swing_time_s)
        self.max_steps = int(max_steps)
        self.policy = ESTIMATE_EVERYWHERE if policy is None else policy
        self._ankle0 = np.asarray(stance_ankle_m, dtype=float)
        self._sole0_rel = stance_sole.transformed(-self._ankle0)
        self.reset()

    # -- state ------------------------------------------------------------

    def reset(self) -> None:
        """Back to the single stance sole of ``t = 0`` (a new run)."""
        self._steps: list[StepTaken] = []
        self._ignored = 0
        self._starts: list[float] = [0.0]
        self._phases: list[tuple[SupportPolygon, SupportPolygon]] = [(self._polygon, self._reach(
            self._polygon, self._ankle0, self._sole0_rel, self.first_swing_foot, self.max_steps))]

    def _stance(self, upto: int) -> tuple[np.ndarray, SupportPolygon, str]:
        """Stance ankle, its sole (relative) and the next swing foot after the first ``upto`` steps."""
        ankle, sole, swing = self._ankle0, self._sole0_rel, self.first_swing_foot
        for s in self._steps[:upto]:
            ankle, sole, swing = np.asarray(s.landing_m), mirrored(sole), other(swing)
        return ankle, sole, swing

    def _reach(self, in_force: SupportPolygon, ankle, sole_rel, swing: str, left: int) -> SupportPolygon:
        """Hull of ``in_force`` and every sole that ``left`` more steps from ``ankle`` can land."""
        if left <= 0:
            return in_force
        terms, side, sole = [], swing, sole_rel
        for _ in range(left):
            terms.append((1.0, self.region.polygon(side)))
            sole, side = mirrored(sole), other(side)
        terms.append((1.0, sole))
        return SupportPolygon.hull_of([in_force, minkowski_combination(terms).transformed(ankle)])

    def _truncate(self, t: float) -> None:
        i = bisect.bisect_right(self._starts, t + TIME_TOL_S)
        del self._starts[i:], self._phases[i:]

    def _push_phase(self, t: float, in_force: SupportPolygon, reach: SupportPolygon) -> None:
        self._truncate(t - 2 * TIME_TOL_S)
        self._starts.append(t)
        self._phases.append((in_force, reach))

    def command_step(self, time_s: float, footstep: Footstep) -> None:
        """Lift off (or move the swing foot's landing) at ``time_s`` for ``footstep``."""
        t = float(time_s)
        swinging = bool(self._steps) and self._steps[-1].touchdown_s > t + TIME_TOL_S
        if not swinging and len(self._steps) >= self.max_steps:
            self._ignored += 1
            return
        n_done = len(self._steps) - (1 if swinging else 0)
        ankle, sole, swing = self._stance(n_done)
        lift = self._steps[-1].lift_off_s if swinging else t
        zone = self.region.polygon(swing).transformed(ankle)
        wanted = np.asarray(footstep.landing_m, dtype=float)
        landing = zone.project(wanted)
        clipped = bool(np.any(np.abs(landing - wanted) > 1e-9))
        touchdown = max(float(footstep.touchdown_s), lift + self.min_swing_time_s)
        if swinging:
            last = self._steps[-1]
            if last.touchdown_s == touchdown and np.allclose(last.landing_m, landing, rtol=0.0, atol=1e-12):
                return
            self._steps.pop()
        step = StepTaken(lift, touchdown, (float(landing[0]), float(landing[1])), swing, clipped)
        self._steps.append(step)
        stance_world = sole.transformed(ankle)
        left = self.max_steps - n_done
        if swinging:
            self._truncate(lift)  # the planned touchdown moves: only the lift-off phase stays
        else:
            self._push_phase(lift, stance_world, self._reach(stance_world, ankle, sole, swing, left))
        landed_sole = mirrored(sole)
        double = SupportPolygon.hull_of([stance_world, landed_sole.transformed(landing)])
        self._push_phase(touchdown, double,
                         self._reach(double, landing, landed_sole, other(swing), left - 1))

    def stance(self, time_s: float) -> tuple[np.ndarray, SupportPolygon, str, int]:
        """At ``time_s``: the stance ankle [m], its sole (relative), the next swing foot, the steps left.

        A step whose touchdown is still ahead is not counted as landed.
        """
        landed = sum(1 for s in self._steps if s.touchdown_s <= time_s + TIME_TOL_S)
        ankle, sole, swing = self._stance(landed)
        return ankle, sole, swing, self.max_steps - landed

    # -- the schedule -----------------------------------------------------

    def polygon_at(self, time_s: float) -> SupportPolygon:
        return self._phases[bisect.bisect_right(self._starts, time_s + TIME_TOL_S) - 1][0]

    def polygons_over(self, times_s) -> list[SupportPolygon]:
        """:meth:`polygon_at` at each of ``times_s``: one sorted search for all of them.

        The same phases as :meth:`polygon_at` (``searchsorted(side="right")``
        is ``bisect_right``); the controller's horizon window reads a whole
        block (a thousand times) at a touchdown, where one ``bisect`` per time
        took about 0.5 ms.
        """
        idx = np.searchsorted(self._starts, np.asarray(times_s, dtype=float) + TIME_TOL_S, side="right") - 1
        phases = self._phases
        return [phases[i][0] for i in idx.tolist()]

    def reach_at(self, time_s: float) -> SupportPolygon:
        """Hull of the polygon in force and every sole the steps left at ``time_s`` can land."""
        return self._phases[bisect.bisect_right(self._starts, time_s + TIME_TOL_S) - 1][1]

    def known_polygons(self) -> tuple[SupportPolygon, ...]:
        return (self._polygon,)

    @property
    def fall_support(self) -> SupportSchedule:
        """The schedule of :meth:`reach_at`, for the DCM fall test."""
        return _ReachSchedule(self)

    @property
    def steps_taken(self) -> tuple[StepTaken, ...]:
        return tuple(self._steps)

    def stance_ankles(self, times_s) -> np.ndarray:
        """The ankle of the foot that was in stance last (the newest landed one) at each time, in [m]."""
        t = np.asarray(times_s, dtype=float)
        out = np.tile(self._ankle0, (len(t), 1))
        for s in self._steps:
            out[t >= s.touchdown_s - TIME_TOL_S] = s.landing_m
        return out

    def report(self) -> dict:
        """``steps`` for ``metrics.json``: each step's times, landing and foot, and the commands refused."""
        return {"steps": {
            "taken": [{"lift_off_s": s.lift_off_s, "touchdown_s": s.touchdown_s, "landing_m": list(s.landing_m),
                       "foot": s.foot, "clipped_to_region": s.clipped} for s in self._steps],
            "ignored_commands": self._ignored,
        }}


class _ReachSchedule(SupportSchedule):
    def __init__(self, stepping: SteppingSupport) -> None:
        super().__init__(stepping.polygon_at(0.0))
        self._stepping = stepping

    def polygon_at(self, time_s: float) -> SupportPolygon:
        return self._stepping.reach_at(time_s)
