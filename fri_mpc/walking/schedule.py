"""The support polygon of each phase of a footstep plan, as a :class:`~fri_mpc.support.SupportSchedule`."""

from __future__ import annotations

import bisect

import numpy as np

from ..support import SupportPolygon, SupportSchedule
from .plan import FootstepPlan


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
