"""The UDE inside the closed loop of the paper scenario (eqs. (18)-(21))."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from fri_mpc.disturbance import Disturbance

TAU = 0.05
T = 1e-3


def test_estimate_obeys_the_filter_equation_exactly(paper_runs):
    """dhat[k+1] = a dhat[k] + (1 - a) dbar[k], a = e^{-T/tau}: the exact sampled tau dhat' + dhat = d.

    dbar[k] is the mean of the true d over [t_k, t_k+1] (quadrature of the
    known signal); what the estimator measures differs from it only by the
    pendulum's coupling over one period, O(w2 T^2 |d'|) ~ 1e-7 m/s^2.
    """
    log, _ = paper_runs["sfc_ude"]
    dist = Disturbance.paper()
    t = log["time_s"]
    dhat = log["disturbance_estimate_mps2"]
    a = math.exp(-T / TAU)
    k = np.arange(1, 2000)
    for axis in range(2):
        dbar = np.array([quad(lambda s: dist.value(s)[axis], t[i], t[i] + T)[0] / T for i in k])
        pred = a * dhat[k, axis] + (1 - a) * dbar
        np.testing.assert_allclose(dhat[k + 1, axis], pred, atol=2e-7)


def test_filter_equation_in_continuous_time(paper_runs):
    """tau dhat' + dhat = d holds along the run to the sampling accuracy O(T |d'|) ~ 2e-3 m/s^2."""
    log, _ = paper_runs["sfc_ude"]
    dhat, d = log["disturbance_estimate_mps2"], log["disturbance_mps2"]
    rate = np.gradient(dhat, T, axis=0)
    resid = TAU * rate + dhat - d
    assert np.max(np.abs(resid[600:-1])) < 2e-3


def test_steady_error_amplitude_matches_closed_form(paper_runs):
    """|d - dhat| peaks at A tau om / sqrt(1 + (tau om)^2) = 0.0999 m/s^2 (A = 2, om = 1), within 2 %."""
    _, m = paper_runs["sfc_ude"]
    expected = 2.0 * TAU / math.sqrt(1 + TAU**2)
    for axis in "xy":
        assert m["axes"][axis]["ude_error_max_mps2"] == pytest.approx(expected, rel=0.02)
        # a sinusoidal error: RMS = peak / sqrt 2
        assert m["axes"][axis]["ude_error_rms_mps2"] == pytest.approx(expected / math.sqrt(2), rel=0.02)


@pytest.mark.parametrize("name", ["sfc", "sfc_ude"])
def test_eq7_fri_reads_out_the_disturbance(paper_runs, name):
    """Eq. (7) FRI = -d / w2 in closed loop whatever the controller (docs/formulation.md, section 2 (The three FRI quantities))."""
    log, _ = paper_runs[name]
    w2 = 9.81 / 0.32
    np.testing.assert_allclose(log["fri_eq7_m"], -log["disturbance_mps2"] / w2, atol=1e-12)


def test_eq9_fri_is_cop_minus_disturbance(paper_runs):
    """Eq. (9) FRI = p - d / w2 with the applied CoP (the identity the tracking output rests on)."""
    log, _ = paper_runs["sfc_ude"]
    w2 = 9.81 / 0.32
    np.testing.assert_allclose(log["fri_eq9_m"], log["cop_applied_m"] - log["disturbance_mps2"] / w2, atol=1e-12)
