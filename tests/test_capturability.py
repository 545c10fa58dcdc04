"""N-step capturability bounds (fri_mpc.stepping.bounds) against Koolen's closed forms and the ankle-only bound."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from fri_mpc.bench.capability import push_bound_N, ray_to_edge_m
from fri_mpc.config import PlantSettings
from fri_mpc.errors import ConfigError
from fri_mpc.model import LIPMParameters
from fri_mpc.stepping.bounds import (
    capture_distance_m,
    capture_pieces,
    impulse_bound_Ns,
    koolen_distance_m,
    pulse_bound_mps2,
    ray_distance_m,
)
from fri_mpc.stepping.region import ReachableRegion, step_sequence
from fri_mpc.support import SupportPolygon, nao_sole

G1 = LIPMParameters.from_settings(PlantSettings(mass_kg=33.34, com_height_m=0.673))
G1_SOLE = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03))
G1_REGION = ReachableRegion(0.4, 0.0, 0.35)  # w_min = 0: landings in line with the stance ankle, Koolen's case
SWING_S = 0.3


def _distance(params, sole, region, n, direction, first="right"):
    soles, regions = step_sequence(region, sole, first, n)
    return capture_distance_m(params.omega, SWING_S, soles, regions, direction)


@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_forward_push_matches_koolen(n):
    """Along +x on a rectangle: r = 0.12 m (sole edge), l_max = 0.4 m, so rho_N is Koolen's d_N (eq. 26)."""
    got = _distance(G1, G1_SOLE, G1_REGION, n, (1.0, 0.0))
    assert got == pytest.approx(koolen_distance_m(0.12, 0.4, G1.omega, SWING_S, n), rel=1e-12)


def test_many_steps_tend_to_the_geometric_limit():
    """N -> inf: the geometric sum gives d_inf = r + l a / (1 - a), a = e^{-w dt_s}; 40 steps leave a^41 / (1-a)."""
    a = math.exp(-G1.omega * SWING_S)
    limit = 0.12 + 0.4 * a / (1 - a)
    assert koolen_distance_m(0.12, 0.4, G1.omega, SWING_S, math.inf) == pytest.approx(limit, rel=1e-14)
    got = _distance(G1, G1_SOLE, G1_REGION, 40, (1.0, 0.0))
    assert abs(got - limit) <= 0.4 * a ** 41 / (1 - a) + 1e-12
    assert got < limit


@pytest.mark.parametrize("duration_s", [0.1, 0.2])
@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.0, -1.0), (1.0, 1.0)])
def test_zero_steps_is_the_ankle_only_pulse_bound(duration_s, direction):
    """N = 0: C_0 is the sole, and the bound is bench.capability's push_bound_N (its own route) divided by m."""
    nao = LIPMParameters.from_settings(PlantSettings())
    sole = nao_sole("left")
    rho = _distance(nao, sole, ReachableRegion(0.15, 0.08, 0.2), 0, direction)
    assert rho == pytest.approx(ray_to_edge_m(sole, direction), rel=1e-12)
    expected = push_bound_N(nao, ray_to_edge_m(sole, direction), duration_s) / nao.mass_kg
    assert pulse_bound_mps2(nao.omega, rho, duration_s) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("n", [0, 1, 2])
def test_short_push_tends_to_the_impulsive_limit(n):
    """At fixed impulse J = m a T_p, a_max T_p m -> m w rho as T_p -> 0 (Koolen's impulse), with error ~ w T_p / 2."""
    rho = _distance(G1, G1_SOLE, G1_REGION, n, (1.0, 0.0))
    J = impulse_bound_Ns(G1.mass_kg, G1.omega, rho)
    assert J == pytest.approx(G1.mass_kg * G1.omega * koolen_distance_m(0.12, 0.4, G1.omega, SWING_S, n))
    errors = []
    for T in (1e-1, 1e-2, 1e-3, 1e-4):
        J_T = G1.mass_kg * pulse_bound_mps2(G1.omega, rho, T) * T
        assert J_T > J  # a finite push needs more impulse: part of it comes while the CoP already pushes back
        errors.append(J_T / J - 1.0)
    assert errors[-1] == pytest.approx(G1.omega * 1e-4 / 2, rel=1e-3)  # (wT) / (1 - e^{-wT}) = 1 + wT/2 + ...
    assert all(e2 < e1 / 9 for e1, e2 in itertools.pairwise(errors))


@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.0, -1.0), (1.0, -1.0), (-1.0, 0.0)])
def test_monotonic_in_the_number_of_steps(direction):
    """At most N + 1 steps survive everything at most N steps survive."""
    nao = LIPMParameters.from_settings(PlantSettings())
    values = [_distance(nao, nao_sole("left"), ReachableRegion(0.15, 0.08, 0.2), n, direction) for n in range(5)]
    assert all(b >= a for a, b in itertools.pairwise(values))
    assert values[2] > values[0]


def test_sideways_step_lands_the_mirrored_sole():
    """NAO left stance, right foot steps along -y: eq. (2) with N = 1 is (1 - a) 0.038 + a (w_max + 0.050) by hand.

    The left sole reaches 0.038 m to the right of its ankle, the right sole (the mirror) 0.050 m.
    """
    nao = LIPMParameters.from_settings(PlantSettings())
    a = math.exp(-nao.omega * SWING_S)
    got = _distance(nao, nao_sole("left"), ReachableRegion(0.15, 0.08, 0.2), 1, (0.0, -1.0))
    assert got == pytest.approx((1 - a) * 0.038 + a * (0.2 + 0.050), rel=1e-12)


def test_step_towards_the_stance_side_does_not_help_with_one_step():
    """A right-foot step cannot land left of the left ankle: along +y one step adds nothing (the ankle's 0.050 m)."""
    nao = LIPMParameters.from_settings(PlantSettings())
    region = ReachableRegion(0.15, 0.08, 0.2)
    d0, d1, d2 = (_distance(nao, nao_sole("left"), region, n, (0.0, 1.0)) for n in range(3))
    assert d1 == pytest.approx(d0) and d0 == pytest.approx(0.050)
    assert d2 >= d0


def test_diagonal_ray_distance_is_inside_the_support_function():
    """A ray leaves C_N at a point of it, so rho(u) <= h(u) = max over vertices of v . u (of the hull)."""
    soles, regions = step_sequence(G1_REGION, G1_SOLE, "right", 2)
    pieces = capture_pieces(G1.omega, SWING_S, soles, regions)
    u = np.array([1.0, -1.0]) / math.sqrt(2)
    rho = ray_distance_m(pieces, u)
    C = SupportPolygon.hull_of(pieces)
    assert rho <= float(np.max(C.vertices_m @ u)) + 1e-12
    assert C.contains(rho * u, tol_m=1e-12) and not C.contains((rho + 1e-6) * u)


def test_empty_region_refused_naming_the_key():
    """A lateral range with max below min has no landing point."""
    with pytest.raises(ConfigError, match=r"stepping\.max_step_width_m"):
        ReachableRegion(0.3, 0.2, 0.1)
    with pytest.raises(ConfigError, match=r"stepping\.max_step_length_m"):
        ReachableRegion(0.0, 0.1, 0.2)


def test_sideways_landing_gains_less_forward_than_in_line():
    """Legs apart (w_min > 0): the landed sole is off the push line, so one step gains less than Koolen's l_max a.

    Bounds from both sides: more than the ankle alone (a step helps), less than the in-line value.
    """
    apart = _distance(G1, G1_SOLE, ReachableRegion(0.4, 0.15, 0.35), 1, (1.0, 0.0))
    inline = koolen_distance_m(0.12, 0.4, G1.omega, SWING_S, 1)
    assert 0.12 < apart < inline
