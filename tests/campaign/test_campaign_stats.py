"""Statistics: the Wilson interval against its closed form, the logistic fit against a known curve."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import expit

from fri_mpc.campaign.stats import Z95, direction_rates, logistic_fit, wilson_interval


def wilson_closed_form(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), p = k/n: the roots of the score test."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize("k, n", [(7, 20), (0, 10), (10, 10), (1, 1), (523, 2000)])
def test_wilson_matches_the_closed_form(k, n):
    lo, hi = wilson_interval(k, n)
    elo, ehi = wilson_closed_form(k, n)
    assert lo == pytest.approx(elo, abs=1e-12) and hi == pytest.approx(ehi, abs=1e-12)


def test_wilson_hand_value():
    """k = 7, n = 20 by hand: centre (0.35 + 0.09604) / 1.19208 = 0.37418, half 0.19298 -> [0.1812, 0.5672]."""
    lo, hi = wilson_interval(7, 20)
    assert lo == pytest.approx(0.1812, abs=2e-4) and hi == pytest.approx(0.5671, abs=2e-4)
    assert wilson_interval(0, 0) is None


def _expected_se_x50(a: float, b: float, lo: float, hi: float, n: int) -> float:
    """Asymptotic sd of -a/b: delta method on the inverse expected information n E[p(1-p) [1 x; x x^2]], x ~ U(lo, hi)."""
    x = np.linspace(lo, hi, 20001)
    w = expit(a + b * x) * (1 - expit(a + b * x))
    info = n * np.array([[np.mean(w), np.mean(w * x)], [np.mean(w * x), np.mean(w * x * x)]])
    cov = np.linalg.inv(info)
    g = np.array([-1 / b, a / b**2])
    return float(math.sqrt(g @ cov @ g))


def test_logistic_fit_recovers_a_known_50_percent_point():
    """Survival drawn from P = 1 / (1 + exp(-(6 - 1.5 J))), J ~ U(0, 10): J50 = 6 / 1.5 = 4 N s."""
    rng = np.random.default_rng(1)
    n = 3000
    x = rng.uniform(0, 10, n)
    y = (rng.uniform(size=n) < expit(6 - 1.5 * x)).astype(float)
    fit = logistic_fit(x, y)
    se = _expected_se_x50(6.0, -1.5, 0.0, 10.0, n)
    assert abs(fit["x50"] - 4.0) < 4 * se
    lo, hi = fit["x50_ci95"]
    assert lo < 4.0 < hi
    # the interval is about 2 z se wide and the delta-method se matches the asymptotic one
    assert (hi - lo) == pytest.approx(2 * Z95 * se, rel=0.2)
    assert fit["x50_se_delta"] == pytest.approx(se, rel=0.2)
    assert fit["b"] == pytest.approx(-1.5, rel=0.2) and fit["a"] == pytest.approx(6.0, rel=0.2)


def test_fieller_interval_covers_about_95_percent():
    """Over 300 synthetic campaigns of 300 samples the Fieller interval holds the true J50 in about 95 %.

    Binomial sd of the coverage: sqrt(0.95 * 0.05 / 300) = 1.26 %; the bounds are about 4 sd wide.
    """
    rng = np.random.default_rng(2)
    hits = 0
    for _ in range(300):
        x = rng.uniform(0, 10, 300)
        y = (rng.uniform(size=300) < expit(6 - 1.5 * x)).astype(float)
        ci = logistic_fit(x, y)["x50_ci95"]
        hits += ci is not None and ci[0] <= 4.0 <= ci[1]
    assert 0.90 <= hits / 300 <= 0.995


def test_complete_separation_reports_the_bracket():
    x = np.array([1.0, 2.0, 3.0, 6.0, 7.0])
    y = np.array([1, 1, 1, 0, 0])
    fit = logistic_fit(x, y)
    assert fit["x50"] is None and "separation" in fit["note"] and fit["separation"] == [3.0, 6.0]
    assert logistic_fit([1.0, 2.0, 3.0], [1, 1, 1])["x50"] is None


def test_direction_sectors_wrap_around():
    """-pi/8 wraps to 15 pi / 8 (the last of 8 sectors); pi/8 is in the first."""
    d = np.array([math.pi / 8, -math.pi / 8, math.pi])
    y = np.array([1.0, 0.0, 1.0])
    sec = direction_rates(d, y, 8)
    assert [s["n"] for s in sec] == [1, 0, 0, 0, 1, 0, 0, 1]
    assert sec[7]["survived"] == 0 and sec[0]["survived"] == 1
    assert sec[0]["lo_rad"] == 0.0 and sec[7]["hi_rad"] == pytest.approx(2 * math.pi)
