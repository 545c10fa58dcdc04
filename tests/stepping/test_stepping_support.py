"""SteppingSupport: the polygon in force switches at touchdown, landings stay in the reachable region."""

from __future__ import annotations

import numpy as np
import pytest

from fri_mpc.stepping.region import ReachableRegion, mirrored
from fri_mpc.stepping.support import Footstep, SteppingSupport
from fri_mpc.support import SupportPolygon, nao_sole

REGION = ReachableRegion(0.19, 0.09, 0.19)


def _support(max_steps=1, swing_s=0.2):
    return SteppingSupport(nao_sole("left"), (0.0, 0.0), REGION, "right", swing_s, max_steps)


def _same(p: SupportPolygon, q: SupportPolygon) -> bool:
    return p.vertices_m.shape == q.vertices_m.shape and np.allclose(np.sort(p.vertices_m, 0), np.sort(q.vertices_m, 0))


def test_stance_sole_until_touchdown_then_double_support():
    """Before touchdown only the left sole carries the CoP; after it the hull of both soles."""
    s = _support()
    s.command_step(0.0, Footstep((0.1, -0.12), 0.2))
    left = nao_sole("left")
    assert _same(s.polygon_at(0.0), left) and _same(s.polygon_at(0.199), left)
    landed = nao_sole("right").transformed((0.1, -0.12))  # the mirror of the left sole is the right one
    assert _same(mirrored(left), nao_sole("right"))
    assert _same(s.polygon_at(0.2), SupportPolygon.hull_of([left, landed]))
    assert s.polygon_at(0.2).contains(np.array([0.1 + 0.11, -0.12]), tol_m=1e-12)  # the landed toe


def test_touchdown_no_earlier_than_the_minimum_swing():
    """A touchdown asked for 0.05 s after lift-off comes at lift-off + min_swing_time_s."""
    s = _support(swing_s=0.25)
    s.command_step(0.1, Footstep((0.1, -0.12), 0.15))
    (step,) = s.steps_taken
    assert step.lift_off_s == 0.1 and step.touchdown_s == pytest.approx(0.35)


def test_landing_clipped_to_the_reachable_region_and_counted():
    """A landing 0.5 m ahead and across the stance foot lands at the region's corner (0.19, -0.09)."""
    s = _support()
    s.command_step(0.0, Footstep((0.5, 0.05), 0.2))
    (step,) = s.steps_taken
    assert step.clipped and step.landing_m == pytest.approx((0.19, -0.09))
    assert s.report()["steps"]["taken"][0]["clipped_to_region"] is True


def test_landing_moved_during_the_swing_and_steps_beyond_the_limit_ignored():
    """While swinging the landing may change; after touchdown a step beyond max_steps is refused and counted."""
    s = _support()
    s.command_step(0.0, Footstep((0.1, -0.12), 0.2))
    s.command_step(0.1, Footstep((0.15, -0.15), 0.3))
    (step,) = s.steps_taken
    assert step.landing_m == pytest.approx((0.15, -0.15)) and step.touchdown_s == pytest.approx(0.3)
    assert _same(s.polygon_at(0.25), nao_sole("left"))  # the earlier planned touchdown (0.2) is gone
    s.command_step(0.4, Footstep((0.3, 0.0), 0.6))
    assert len(s.steps_taken) == 1 and s.report()["steps"]["ignored_commands"] == 1


def test_second_step_lifts_the_old_stance_foot():
    """Step 2 lifts the left foot: during its swing only the landed right sole carries the CoP."""
    s = _support(max_steps=2)
    s.command_step(0.0, Footstep((0.1, -0.12), 0.2))
    s.command_step(0.2, Footstep((0.2, -0.1), 0.4))  # the left foot, from the right ankle: y >= -0.12 + 0.09
    _first, second = s.steps_taken
    assert second.foot == "left" and second.landing_m == pytest.approx((0.2, -0.03))
    assert _same(s.polygon_at(0.3), nao_sole("right").transformed((0.1, -0.12)))
    np.testing.assert_allclose(s.stance_ankles([0.0, 0.25, 0.45]), [[0, 0], [0.1, -0.12], [0.2, -0.03]])


def test_fall_support_reaches_every_landing_while_a_step_remains():
    """The fall test's polygon covers the farthest landed sole (0.19 + 0.110 ahead) until the step is used."""
    s = _support()
    reach = s.fall_support.polygon_at(0.0)
    assert reach.contains(np.array([0.19 + 0.11, -0.09 - 0.05]), tol_m=1e-12)
    assert not reach.contains(np.array([0.19 + 0.11 + 1e-3, -0.1]))
    s.command_step(0.0, Footstep((0.0, -0.1), 0.2))
    assert _same(s.fall_support.polygon_at(0.3), s.polygon_at(0.3))  # no step left: the polygon in force
