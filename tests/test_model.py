"""The LIPM model: parameters, FRI identities, exact discretisation."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from fri_mpc.config import PlantSettings
from fri_mpc.errors import ParameterError
from fri_mpc.model import (
    LIPMParameters,
    acceleration,
    continuous_matrices,
    cop_from_torque,
    dcm,
    discretise,
    free_response,
    fri_eq7,
    fri_eq9,
    torque_from_cop,
)

NAO = LIPMParameters.from_settings(PlantSettings())


def test_table_one_defaults():
    """Defaults are Table I: m = 5.18 kg, Zc = 0.32 m, g = 9.81; w2 = g / Zc."""
    assert (NAO.mass_kg, NAO.com_height_m, NAO.gravity_mps2) == (5.18, 0.32, 9.81)
    assert NAO.omega2 == pytest.approx(9.81 / 0.32, rel=1e-15)
    assert NAO.torque_gain == pytest.approx(1 / (5.18 * 0.32), rel=1e-15)


@pytest.mark.parametrize("field", ["mass_kg", "com_height_m", "gravity_mps2"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_invalid_parameters_are_refused_by_name(field, bad):
    """A non-positive or non-finite parameter raises ParameterError naming the field."""
    with pytest.raises(ParameterError, match=field):
        replace(NAO, **{field: bad})


def test_fri_identities_hold_for_any_torque():
    """Eq. (9) FRI = p - d / w2 and eq. (7) FRI = -d / w2, since b / w2 = 1 / (m g)."""
    rng = np.random.default_rng(1)
    x, u, d = rng.normal(size=(3, 1000)) * [[0.1], [20.0], [3.0]]
    acc = acceleration(NAO, x, u, d)
    np.testing.assert_allclose(fri_eq9(NAO, x, acc), cop_from_torque(NAO, u) - d / NAO.omega2, atol=1e-14)
    np.testing.assert_allclose(fri_eq7(NAO, x, acc, u), -d / NAO.omega2, atol=1e-14)


def test_cop_torque_round_trip_and_sign():
    """p = -u / (m g): a positive torque moves the CoP backwards; the maps are inverse."""
    assert cop_from_torque(NAO, 1.0) == pytest.approx(-1.0 / (5.18 * 9.81))
    p = np.linspace(-0.1, 0.1, 7)
    np.testing.assert_allclose(cop_from_torque(NAO, torque_from_cop(NAO, p)), p, atol=1e-16)
    # xdd = w2 (x - p): the torque form and the CoP form of the dynamics agree
    np.testing.assert_allclose(acceleration(NAO, 0.02, torque_from_cop(NAO, p)), NAO.omega2 * (0.02 - p), atol=1e-13)


def test_free_response_matches_closed_form():
    """Iterating the exact discretisation reproduces x0 cosh(w t) + (v0 / w) sinh(w t)."""
    disc = discretise(NAO, 0.01)
    s = np.array([0.01, -0.02])
    t = np.arange(201) * 0.01
    xs = [s[0]]
    for _ in range(200):
        s = disc.Ad @ s
        xs.append(s[0])
    np.testing.assert_allclose(xs, free_response(NAO, 0.01, -0.02, t), rtol=1e-10, atol=1e-14)


@settings(max_examples=40, deadline=None)
@given(
    period=st.floats(1e-4, 0.2),
    x0=st.floats(-0.1, 0.1),
    v0=st.floats(-0.5, 0.5),
    u=st.floats(-30, 30),
    d=st.floats(-5, 5),
)
def test_discretisation_matches_continuous_solution(period, x0, v0, u, d):
    """Ad, Bd, Ed equal the continuous solution with held u and d (solve_ivp, rtol 1e-12)."""
    A, B, E = continuous_matrices(NAO)
    sol = solve_ivp(lambda t, s: A @ s + B * u + E * d, (0, period), [x0, v0], rtol=1e-12, atol=1e-14)
    disc = discretise(NAO, period)
    pred = disc.Ad @ [x0, v0] + disc.Bd * u + disc.Ed * d
    np.testing.assert_allclose(pred, sol.y[:, -1], rtol=1e-8, atol=1e-11)


def test_cop_input_gain():
    """A CoP p held from rest gives x = p (1 - cosh(wT)), v = -p w sinh(wT) (solution of xdd = w2 (x - p))."""
    T, w = 0.01, NAO.omega
    disc = discretise(NAO, T)
    np.testing.assert_allclose(disc.Bcop, [1 - np.cosh(w * T), -w * np.sinh(w * T)], rtol=1e-12)


def test_dcm_is_the_unstable_mode():
    """xi = x + xdot / w is the left eigenvector of A for +w (xi' = w xi when p = d = 0)."""
    A, _, _ = continuous_matrices(NAO)
    row = np.array([1.0, 1.0 / NAO.omega])
    np.testing.assert_allclose(row @ A, NAO.omega * row, rtol=1e-14)
    assert dcm(NAO, 0.01, NAO.omega * 0.01) == pytest.approx(0.02)


# --------------------------------------------------------------------------
# Ankle above the sole: the CoP form and the torque form of one model
# --------------------------------------------------------------------------

from fri_mpc.model import ground_cop_from_acceleration, ground_cop_from_torque, torque_from_ground_cop, zoh  # noqa: E402

NAO_ANKLE = replace(NAO, ankle_height_m=0.045)  # NAO's ankle is about 45 mm above its sole


def test_two_forms_of_the_ankle_height_model_agree():
    """Torque form (pendulum Zc - h_a) and CoP form (g / Zc, ground CoP) are one dynamics.

    Identity: ``acceleration(x, u) = g x / (Zc - h_a) + u / (m (Zc - h_a)) + d`` must equal
    ``(g / Zc) (x - p) + d`` with ``p = ground_cop_from_torque(u, x)`` (both derived from the
    foot's and the whole body's moment balances, model.py); and the massless foot's measured form
    ``-u / (m g) - h_a (xdd - d) / g`` must give the same p.
    """
    rng = np.random.default_rng(3)
    x, u, d = rng.normal(0, 0.05, 50), rng.normal(0, 3.0, 50), rng.normal(0, 1.0, 50)
    p = ground_cop_from_torque(NAO_ANKLE, u, x)
    xdd = acceleration(NAO_ANKLE, x, u, d)
    np.testing.assert_allclose(xdd, NAO_ANKLE.omega2 * (x - p) + d, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ground_cop_from_acceleration(NAO_ANKLE, u, xdd, d), p, rtol=0, atol=1e-15)
    np.testing.assert_allclose(torque_from_ground_cop(NAO_ANKLE, p, x), u, rtol=1e-12, atol=1e-12)
    # the forms' matrices: torque form of (Zc, h_a) = the paper's model of a pendulum Zc - h_a long
    A_t, B_t, _ = continuous_matrices(NAO_ANKLE, "torque")
    A_s, B_s, _ = continuous_matrices(replace(NAO, com_height_m=0.32 - 0.045), "torque")
    np.testing.assert_allclose(A_t, A_s, rtol=1e-15)
    np.testing.assert_allclose(B_t, B_s, rtol=1e-15)
    A_c, B_c, _ = continuous_matrices(NAO_ANKLE, "cop")
    assert A_c[1, 0] == NAO.omega2 and B_c[1] == -NAO.omega2  # CoP form: g / Zc whatever h_a
    with pytest.raises(ParameterError):  # a held torque is not a held ground CoP when h_a > 0
        _ = discretise(NAO_ANKLE, 0.001).Bcop
    np.testing.assert_allclose(discretise(NAO_ANKLE, 0.001, "cop").Bcop, discretise(NAO, 0.001).Bcop, rtol=1e-12)
    # the CoP form from its own matrices (h_a > 0 route) is the torque form's -m g Bd at h_a = 0
    A0, B0, E0 = continuous_matrices(NAO, "cop")
    Ad0, (Bc0, _) = zoh(A0, [B0, E0], 0.02)
    np.testing.assert_allclose(discretise(NAO, 0.02, "cop").Bcop, Bc0, rtol=1e-12)
    assert np.array_equal(discretise(NAO, 0.02, "cop").Bcop, discretise(NAO, 0.02).Bcop)  # bit for bit


def test_ankle_on_the_sole_is_the_paper_model_bit_for_bit():
    """h_a = 0: the ground-CoP conversions are exactly -u / (m g) and -m g p (the paper's LIPM)."""
    rng = np.random.default_rng(4)
    u, x = rng.normal(0, 3.0, 20), rng.normal(0, 0.05, 20)
    assert np.array_equal(ground_cop_from_torque(NAO, u, x), cop_from_torque(NAO, u))
    assert np.array_equal(torque_from_ground_cop(NAO, x, u), torque_from_cop(NAO, x))
    assert NAO.torque_form_omega2 == NAO.omega2 and NAO.torque_gain == 1.0 / (NAO.mass_kg * NAO.com_height_m)


def test_ankle_at_or_above_the_com_is_refused():
    with pytest.raises(ParameterError) as e:
        replace(NAO, ankle_height_m=0.32)
    assert e.value.name == "ankle_height_m" and "\n" not in str(e.value)
    with pytest.raises(ParameterError):
        replace(NAO, ankle_height_m=-0.01)
