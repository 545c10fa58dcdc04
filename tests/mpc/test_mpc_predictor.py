"""The disturbance forecast: held is the estimate; harmonic recovers a filtered sinusoid and its terminal equivalent."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mpc_helpers import MODEL, SMALL, constant_window, controller
from scipy.integrate import quad

from fri_mpc.errors import ParameterError
from fri_mpc.mpc.predictor import DisturbancePredictor
from fri_mpc.mpc.qp import build_qp
from fri_mpc.support import nao_double_support, nao_sole

OFFSETS = np.concatenate([[0.0], 0.001 + 0.01 * np.arange(100)])  # T_0 = 1 ms, T = 10 ms, N = 100
TAU, OM, DT = 0.05, 1.0, 1e-3


def test_held_forecast_is_the_estimate_and_the_qp_reads_it_as_a_constant_forecast():
    """A (2,) estimate and the (N + 1, 2) forecast repeating it give the same g and h (same QP)."""
    p = DisturbancePredictor("held", OFFSETS, MODEL.omega, DT, OM, TAU)
    dhat = np.array([0.7, -1.2])
    assert p.forecast(dhat) is dhat or np.array_equal(p.forecast(dhat), dhat)
    qp = build_qp(SMALL)
    win = constant_window(SMALL, nao_sole("left"), fri_ref=(0.01, 0.0))
    qp.set_polygons(win.poly_A, win.poly_b, None, True, win.reserve_m)
    args = (np.array([0.01, 0.0, 0.1, -0.05]),)
    qp.prepare(*args, dhat, np.zeros(2), win.fri_ref_m, win.dcm_ref_m)
    u1 = qp.update()
    qp.prepare(*args, np.tile(dhat, (SMALL.horizon + 1, 1)), np.zeros(2), win.fri_ref_m, win.dcm_ref_m)
    u2 = qp.update()
    np.testing.assert_array_equal(u1.g, u2.g)
    np.testing.assert_array_equal(u1.h, u2.h)


def test_harmonic_forecast_recovers_a_sinusoid_seen_through_the_first_order_ude():
    """Fed the steady-state first-order-filtered estimate of d = A sin(om t), the forecast is d(t + s).

    dhat = A sin(om t - phi) / sqrt(1 + (om tau)^2), phi = atan(om tau) (the filter's
    steady state); the model's corrections are first order in om tau, so the
    forecast errs by O((om tau)^2 A) = 0.25 % of A: 1 % is the bound asserted.
    """
    A = 2.0
    p = DisturbancePredictor("harmonic", OFFSETS, MODEL.omega, DT, OM, TAU, lag_s=(TAU, TAU))
    gain, phi = 1.0 / math.hypot(1.0, OM * TAU), math.atan(OM * TAU)
    t_end = 3.0
    for k in range(int(t_end / DT) + 1):
        t = k * DT
        dhat = np.full(2, A * gain * math.sin(OM * t - phi))
        out = p.forecast(dhat)
    mid = 0.5 * (OFFSETS[:-1] + OFFSETS[1:])
    truth = A * np.sin(OM * (t_end + mid))
    np.testing.assert_allclose(out[:-1, 0], truth, rtol=0, atol=0.01 * A)
    # terminal equivalent: w integral_0^inf e^{-w u} d(t_N + u) du, integrated numerically
    w = MODEL.omega
    t_N = t_end + OFFSETS[-1]
    expected = quad(lambda u: w * math.exp(-w * u) * A * math.sin(OM * (t_N + u)), 0.0, 50.0 / w, limit=200)[0]
    assert out[-1, 0] == pytest.approx(expected, abs=0.01 * A)


def test_harmonic_model_of_a_held_estimate_decays_as_a_cosine():
    """With no rate (a constant estimate from the first step) the harmonic model is dhat cos(om s)."""
    p = DisturbancePredictor("harmonic", OFFSETS, MODEL.omega, DT, OM, 0.0, lag_s=(0.0, 0.0))
    dhat = np.array([1.0, -0.5])
    out = p.forecast(dhat)
    mid = 0.5 * (OFFSETS[:-1] + OFFSETS[1:])
    np.testing.assert_allclose(out[:-1], np.cos(OM * mid)[:, None] * dhat, rtol=1e-12)


@pytest.mark.parametrize("key,value", [("disturbance_model", "trend"), ("disturbance_frequency_radps", 0.0),
                                       ("disturbance_rate_time_constant_s", -0.1)])
def test_bad_predictor_settings_are_refused_by_name(key, value):
    """Each predictor key is validated (ValueError subclass naming controller.<key>)."""
    with pytest.raises(ParameterError, match=f"controller.{key}"):
        controller("mpc_ude", nao_double_support(), **{key: value})
