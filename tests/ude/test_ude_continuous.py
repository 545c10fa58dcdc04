"""Tests of ude.ContinuousUDE integrated with solve_ivp alongside a generic plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ude_sim import RAMP_FILTERS, Ramp, Sinusoid, simulate_continuous, sinusoid_amplitude

from ude import (
    ContinuousUDE,
    DoubleZeroErrorFilter,
    FirstOrderFilter,
    InvalidParameterError,
    NonFiniteInputError,
    SecondOrderFilter,
)

TAU_S = 0.05
FILTERS_UNDER_TEST = [
    FirstOrderFilter(time_constant_s=TAU_S),
    SecondOrderFilter(natural_frequency_radps=20.0, damping_ratio=0.7),
    DoubleZeroErrorFilter(time_constant_s=TAU_S),
]
# Three frequencies whose periods all divide the fit window pi/2 s (1, 5 and 10 periods).
OMEGAS_RADPS = (4.0, 20.0, 40.0)
AMPLITUDE = 2.0
SETTLE_S = 1.0
WINDOW_S = math.pi / 2


def test_first_order_estimate_solves_tau_dhat_dot_plus_dhat_equals_d():
    """First order, d = A sin(om t): dhat(t) equals the closed-form solution of tau dhat' + dhat = d (eq. (19))."""
    om, dhat0, v0 = 3.0, 0.7, 0.4
    t = np.linspace(0.0, 2.0, 401)
    run = simulate_continuous(
        FirstOrderFilter(TAU_S), [Sinusoid(AMPLITUDE, om)], 2.0, t, velocity0=v0, estimate0=dhat0
    )
    p = TAU_S * om
    particular = AMPLITUDE / (1 + p * p) * (np.sin(om * t) - p * np.cos(om * t))
    exact = particular + (dhat0 + AMPLITUDE * p / (1 + p * p)) * np.exp(-t / TAU_S)
    np.testing.assert_allclose(run.estimate[:, 0], exact, rtol=0, atol=1e-8)
    # The ODE residual itself, with dhat' from central differences of the dense output.
    ude = ContinuousUDE(FirstOrderFilter(TAU_S))

    def est(times):
        return np.array([ude.estimate(y[2:], y[1])[0] for y in run.solution.sol(times).T])

    h = 1e-5
    tm = t[1:-1]
    dhat_dot = (est(tm + h) - est(tm - h)) / (2 * h)
    residual = TAU_S * dhat_dot + est(tm) - AMPLITUDE * np.sin(om * tm)
    assert np.max(np.abs(residual)) < 1e-5


@pytest.mark.parametrize("filt", FILTERS_UNDER_TEST, ids=repr)
def test_sinusoid_error_amplitude_matches_error_response(filt):
    """Steady error amplitude for d = A sin(om t) at 3 frequencies is |1 - Gf(j om)| A within 2 % (closed form)."""
    t = np.linspace(SETTLE_S, SETTLE_S + WINDOW_S, 4001)
    dists = [Sinusoid(AMPLITUDE, om) for om in OMEGAS_RADPS]
    run = simulate_continuous(filt, dists, SETTLE_S + WINDOW_S, t)
    error = run.disturbance - run.estimate
    for i, om in enumerate(OMEGAS_RADPS):
        expected = abs(filt.error_response(om)) * AMPLITUDE
        assert sinusoid_amplitude(run.t, error[:, i], om) == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize("filt", RAMP_FILTERS, ids=repr)
def test_ramp_steady_error_matches_closed_form(filt):
    """d = k t: steady error is tau k / 2 zeta k/wf / 0 (filter.steady_ramp_error) to 1e-7 relative to k."""
    slope, t_end = 3.0, 5.0
    run = simulate_continuous(filt, [Ramp(slope)], t_end, np.array([t_end - 0.5, t_end]))
    error = run.disturbance[:, 0] - run.estimate[:, 0]
    np.testing.assert_allclose(error, filt.steady_ramp_error(slope), rtol=0, atol=1e-7 * slope)


def test_double_zero_filter_parabola_error():
    """d = c t^2/2 with the double-zero filter: steady error c tau^2 (final-value theorem)."""

    class Parabola:
        def value(self, t):
            return 0.5 * curvature * t * t

    curvature = 4.0
    filt = DoubleZeroErrorFilter(time_constant_s=TAU_S)
    run = simulate_continuous(filt, [Parabola()], 3.0, np.array([3.0]))
    error = run.disturbance[-1, 0] - run.estimate[-1, 0]
    assert error == pytest.approx(filt.steady_parabola_error(curvature), rel=1e-6)


@pytest.mark.parametrize("filt", FILTERS_UNDER_TEST, ids=repr)
def test_initial_state_sets_estimate_and_is_at_rest_for_constant_disturbance(filt):
    """initial_state(v, e) gives estimate e, and eta' = -B (a + e) there (filter at rest when d = e)."""
    ude = ContinuousUDE(filt, n_channels=2)
    v, e, a = np.array([0.3, -1.2]), np.array([0.5, 2.0]), np.array([-0.1, 0.4])
    state = ude.initial_state(v, e)
    assert state.shape == (2, filt.order) == ude.state_shape
    np.testing.assert_allclose(ude.estimate(state, v), e, rtol=1e-13)
    b = filt.state_space()[1][:, 0]
    np.testing.assert_allclose(ude.derivative(state, v, a), -np.outer(a + e, b), rtol=1e-12, atol=1e-12)
    flat = ude.derivative(state.ravel(), v, a)
    assert flat.shape == (2 * filt.order,)


def test_continuous_validation():
    """Bad filter / n_channels / shapes raise InvalidParameterError; NaN inputs raise NonFiniteInputError."""
    with pytest.raises(InvalidParameterError) as info:
        ContinuousUDE("first_order")  # type: ignore[arg-type]
    assert info.value.name == "filter"
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InvalidParameterError) as info:
            ContinuousUDE(FirstOrderFilter(0.1), n_channels=bad)
        assert info.value.name == "n_channels"
    ude = ContinuousUDE(FirstOrderFilter(0.1), n_channels=2)
    with pytest.raises(InvalidParameterError):
        ude.derivative(np.zeros((3, 1)), 0.0, 0.0)
    with pytest.raises(InvalidParameterError):
        ude.derivative(np.zeros((2, 1)), [1.0, 2.0, 3.0], 0.0)
    with pytest.raises(NonFiniteInputError):
        ude.derivative(np.zeros((2, 1)), [0.0, float("nan")], 0.0)
    with pytest.raises(NonFiniteInputError):
        ude.initial_state(0.0, float("inf"))
