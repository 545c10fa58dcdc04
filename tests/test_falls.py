"""fri_mpc.falls: the DCM fall test, sample by sample, against the geometry of the sole."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_helpers import nao_walk

from fri_mpc.config import PlantSettings
from fri_mpc.falls import DCMFallTest
from fri_mpc.model import LIPMParameters
from fri_mpc.support import SupportPolygon, SupportSchedule, nao_sole
from fri_mpc.walking import WalkingSchedule

NAO = LIPMParameters.from_settings(PlantSettings())
W = NAO.omega
SOLE = nao_sole()  # x in [-0.047, 0.110], y in [-0.038, 0.050] m
D = 0.10  # the default fall_dcm_distance_m


def _test(support=None, reference_dcm=None):
    return DCMFallTest(W, support or SupportSchedule(SOLE), reference_dcm if reference_dcm is not None else np.zeros((1, 2)), D)


def _at(fall, xi, velocity=(0.0, 0.0), k=0, time_s=0.0):
    """check() at a CoM chosen so that xi = x + xdot / w is the point ``xi``."""
    v = np.asarray(velocity, dtype=float)
    x = np.asarray(xi, dtype=float) - v / W
    return fall.check(k, time_s, x, v)


@pytest.mark.parametrize("beyond_m,fell", [(0.0, False), (0.099, False), (0.101, True)])
def test_a_fall_is_the_dcm_more_than_the_distance_past_the_toe(beyond_m, fell):
    """xi on the toe line's normal, beyond_m past x = 0.110 m: a fall exactly when beyond_m > 0.10 m."""
    assert _at(_test(), (0.110 + beyond_m, 0.0)) is fell


def test_the_dcm_not_the_com_decides():
    """CoM on the sole (x = 0.05 m) but moving forward at w * 0.161 m/s: xi = 0.211 m, 0.101 m past the toe."""
    fall = _test()
    v = W * 0.161
    assert fall.check(0, 0.0, np.array([0.05, 0.0]), np.array([v, 0.0])) is True
    assert fall.check(0, 0.0, np.array([0.05, 0.0]), np.array([0.0, 0.0])) is False


def test_beyond_a_corner_the_distance_is_euclidean():
    """0.08 m past both the toe and the outer edge: each edge line is 0.08 m away (< 0.10) but the corner
    is 0.08 sqrt(2) = 0.113 m away (> 0.10): a fall."""
    assert _at(_test(), (0.110 + 0.08, 0.050 + 0.08)) is True
    assert _at(_test(), (0.110 + 0.06, 0.050 + 0.06)) is False  # 0.085 m from the corner


def test_a_state_that_is_not_finite_is_a_fall():
    """NaN or inf in the CoM or its velocity: xi is not finite, a fall whatever the polygon."""
    fall = _test()
    assert fall.check(0, 0.0, np.array([np.nan, 0.0]), np.zeros(2)) is True
    assert fall.check(0, 0.0, np.zeros(2), np.array([0.0, np.inf])) is True


def test_unbounded_support_measures_from_the_reference_dcm_of_the_sample():
    """No polygon: the distance is |xi - xi_ref[k]|, the row of the sample k (Euclidean, both axes at once)."""
    ref = np.array([[0.0, 0.0], [1.0, 2.0]])
    fall = _test(SupportSchedule(SupportPolygon.unbounded()), ref)
    assert _at(fall, (1.059, 2.079), k=1) is False  # hypot(0.059, 0.079) = 0.0986 m: not more than 0.10
    assert _at(fall, (1.061, 2.081), k=1) is True
    assert _at(fall, (1.06, 2.08), k=0) is True  # against row 0 the same point is 2.3 m away


def test_a_changing_support_is_read_at_the_sample_time():
    """On a walk the polygon of the sample's phase holds: a point beyond the initial feet's hull but on the
    later stance sole's ground is a fall at t = 0 only if it is 0.1 m past the hull."""
    plan = nao_walk()
    schedule = WalkingSchedule(plan)
    fall = _test(schedule)
    start = schedule.polygon_at(0.0)
    end = schedule.polygon_at(plan.duration_s + 1.0)
    # a point inside the final feet's hull lies far ahead of the initial feet (10 steps of 4 cm)
    p = end.vertices_m.mean(axis=0)
    assert float(start.distance_outside(p)) > D
    assert _at(fall, p, time_s=0.0) is True
    assert _at(fall, p, time_s=plan.duration_s + 1.0) is False


def test_the_default_distance_exceeds_the_offset_no_cop_can_undo():
    """Module claim: with |d| up to 3 m/s^2 the offset |d| / w2 = 3 / 30.66 = 0.098 m is below the 0.10 m default."""
    assert 3.0 / NAO.omega2 < D
    assert math.isclose(NAO.omega2, 9.81 / 0.32, rel_tol=1e-3)
