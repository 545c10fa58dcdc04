"""fri_mpc.metrics on synthetic logs whose metrics have closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from fri_mpc.metrics import NOISE_WINDOW, _high_pass, compute_metrics, percentiles_us
from fri_mpc.simulation import SIGNALS, SimulationLog, SimulationSettings

T = 1e-3


def _log(duration_s=2.0 * np.pi, transient_s=0.0, **signals) -> SimulationLog:
    """A log of zeros on a 1 ms grid with the given signals replaced (functions of t)."""
    t = np.arange(int(round(duration_s / T)) + 1) * T
    sig = {}
    for name in SIGNALS:
        sig[name] = np.zeros_like(t) if name in ("time_s", "cop_outside_m", "controller_step_us") else np.zeros((t.size, 2))
    sig["time_s"] = t
    sig["disturbance_estimate_mps2"] = np.full((t.size, 2), np.nan)
    sig["controller_step_us"] = np.full(t.size, 10.0)
    for name, fn in signals.items():
        sig[name] = fn(t)
    settings = SimulationSettings(duration_s=duration_s, transient_s=transient_s)
    return SimulationLog(sig, False, None, {}, settings, "lipm", "ideal")


def test_percentiles_of_one_to_hundred():
    """numpy's linear percentile of 1..100: p50 = 1 + 0.50 * 99 = 50.5, p95 = 1 + 0.95 * 99 = 95.05; max 100."""
    p = percentiles_us(np.concatenate([np.arange(1, 101), [np.nan]]))  # a NaN sample is dropped
    assert p["median"] == pytest.approx(50.5) and p["p95"] == pytest.approx(95.05) and p["max"] == 100.0


def test_percentiles_without_samples_are_null():
    """No finite sample: every percentile is None (null in metrics.json), not 0."""
    assert percentiles_us(np.array([np.nan])) == {"median": None, "p95": None, "p99": None, "max": None}


def test_high_pass_removes_lines_exactly():
    """A centred moving average reproduces a straight line, so its high-pass part is 0 (and a sine survives)."""
    t = np.arange(1000) * T
    assert np.max(np.abs(_high_pass(3.0 + 2.0 * t, NOISE_WINDOW))) < 1e-12
    fast = np.sin(2 * np.pi * 200 * t)  # 200 Hz, far above the ~20 Hz the 51-sample average passes
    assert np.sqrt(np.mean(_high_pass(fast, NOISE_WINDOW) ** 2)) == pytest.approx(1 / np.sqrt(2), rel=0.05)


def test_rms_and_max_of_a_sine_error():
    """FRI error A sin t over one whole period: RMS A / sqrt(2), max A (sampled at 1 ms: to 1e-6)."""
    A = 0.02
    log = _log(fri_eq9_m=lambda t: np.column_stack([A * np.sin(t), np.zeros_like(t)]))
    m = compute_metrics(log, "sfc", "test.toml")
    assert m["axes"]["x"]["fri_error_rms_m"] == pytest.approx(A / np.sqrt(2), rel=1e-3)
    assert m["axes"]["x"]["fri_error_max_m"] == pytest.approx(A, rel=1e-6)
    assert m["axes"]["y"]["fri_error_rms_m"] == 0.0


def test_error_window_starts_at_the_transient():
    """An error of 1 before transient_s and 0 after it: the window sees none of it."""
    log = _log(duration_s=1.0, transient_s=0.5,
               fri_eq9_m=lambda t: np.column_stack([np.where(t < 0.5, 1.0, 0.0)] * 2))
    m = compute_metrics(log, "sfc", "test.toml")
    assert m["window_s"] == [0.5, 1.0]
    assert m["axes"]["x"]["fri_error_rms_m"] == 0.0


def test_no_estimator_gives_null_estimation_errors():
    """An estimate that is NaN throughout (no estimator): ude_* keys are None, not 0 or NaN."""
    m = compute_metrics(_log(duration_s=0.5), "sfc", "test.toml")
    assert m["axes"]["x"]["ude_error_rms_mps2"] is None and m["axes"]["y"]["ude_noise_rms_mps2"] is None


def test_cop_outside_fraction_and_time():
    """The demanded CoP 1 mm outside for the last quarter of a 1 s run: fraction 0.25 (of 1001 samples), time 0.25 s."""
    log = _log(duration_s=1.0, cop_outside_m=lambda t: np.where(t >= 0.75, 1e-3, 0.0))
    s = compute_metrics(log, "sfc", "test.toml")["support"]
    n_out = 251  # samples at t = 0.750, 0.751, ..., 1.000
    assert s["cop_outside_fraction"] == pytest.approx(n_out / 1001)
    assert s["cop_outside_time_s"] == pytest.approx(n_out * T)
    assert s["cop_outside_max_m"] == 1e-3
