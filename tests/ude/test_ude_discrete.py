"""Tests of ude.DiscreteUDE: accuracy against closed forms and ContinuousUDE, protocol, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ude_sim import RAMP_FILTERS, Ramp, Sinusoid, simulate_discrete, sinusoid_amplitude

from ude import (
    DiscreteUDE,
    DoubleZeroErrorFilter,
    EstimatorUsageError,
    FirstOrderFilter,
    InvalidParameterError,
    NonFiniteInputError,
    SecondOrderFilter,
)

T_S = 1e-3
TAU_S = 0.05
AMPLITUDE = 2.0
OMEGAS_RADPS = (4.0, 20.0, 40.0)  # periods divide the pi/2 s fit window
SETTLE_STEPS = 1000
WINDOW_STEPS = 1571  # ~ pi/2 s at 1 kHz
FILTERS_UNDER_TEST = [
    FirstOrderFilter(time_constant_s=TAU_S),
    SecondOrderFilter(natural_frequency_radps=20.0, damping_ratio=0.7),
    DoubleZeroErrorFilter(time_constant_s=TAU_S),
]


def _abs_impulse_sums(filt, sample_time_s, n_terms):
    """(sum_j |C Ad^j A B|, sum_j |C Ad^j Bd|, C B, C A B) over the filter memory."""
    a, b, c = filt.state_space()
    ad, bd, _ = filt.discrete_state_space(sample_time_s)
    x_ab, x_bd = a @ b, bd.copy()
    s_ab = s_bd = 0.0
    for _ in range(n_terms):
        s_ab += abs((c @ x_ab)[0, 0])
        s_bd += abs((c @ x_bd)[0, 0])
        x_ab, x_bd = ad @ x_ab, ad @ x_bd
    return s_ab, s_bd, (c @ b)[0, 0], (c @ a @ b)[0, 0]


@pytest.mark.parametrize("filt", FILTERS_UNDER_TEST, ids=repr)
def test_sinusoid_error_amplitude_matches_error_response(filt):
    """T = 1 ms, exact interval-mean acceleration: error amplitude at 3 frequencies is |1 - Gf(j om)| A within 2 %."""
    dists = [Sinusoid(AMPLITUDE, om) for om in OMEGAS_RADPS]
    run = simulate_discrete(filt, dists, T_S, SETTLE_STEPS + WINDOW_STEPS)
    window = slice(SETTLE_STEPS, SETTLE_STEPS + WINDOW_STEPS)
    error = run.disturbance - run.estimate
    for i, om in enumerate(OMEGAS_RADPS):
        expected = abs(filt.error_response(om)) * AMPLITUDE
        measured = sinusoid_amplitude(run.t[window], error[window, i], om)
        assert measured == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize("filt", FILTERS_UNDER_TEST, ids=repr)
def test_agrees_with_continuous_ude_to_second_order_with_mean_acceleration(filt):
    """With the exact interval-mean a_model, |dhat_discrete - dhat_continuous| <= 1.5 T^3/12 max|d'| sum_j |C Ad^j A B|.

    Derivation (module docstring of ude.estimator): replacing d by its
    interval mean moves the filter state by -A B d' T^3/12 per step; summing
    the filter's response to these kicks bounds the gap at the samples
    (~ C B d' T^2/12 when C B != 0). Factor 1.5 covers the next, O(T |A|), term.
    """
    n = 1500
    dists = [Sinusoid(AMPLITUDE, om) for om in OMEGAS_RADPS]
    run = simulate_discrete(filt, dists, T_S, n, acceleration="mean")
    s_ab, _, _, _ = _abs_impulse_sums(filt, T_S, n)
    gap = np.abs(run.estimate - run.continuous_estimate).max(axis=0)
    for i, dist in enumerate(dists):
        bound = 1.5 * T_S**3 / 12 * dist.max_rate() * s_ab + 1e-10
        assert gap[i] <= bound
    # The bound is not vacuous: it is second order, far below the error itself.
    assert np.all(gap < 1e-3 * np.abs(run.disturbance - run.continuous_estimate).max(axis=0))


@pytest.mark.parametrize("filt", FILTERS_UNDER_TEST, ids=repr)
def test_agrees_with_continuous_ude_to_first_order_with_point_acceleration(filt):
    """With a_model(t_k) instead of its mean, the gap is O(T): <= 1.1 (T/2) max|a_model'| sum_j |C Ad^j Bd| + the O(T^2) bound.

    |mean over [t_k, t_k+T] of a_model - a_model(t_k)| <= (T/2) max|a_model'|,
    and this input error reaches dhat through the discrete impulse response
    C Ad^j Bd (l1 norm). 1.1 covers sampling the max at the interval ends.
    """
    n = 1500
    dists = [Sinusoid(AMPLITUDE, om) for om in OMEGAS_RADPS]
    run = simulate_discrete(filt, dists, T_S, n, acceleration="point")
    s_ab, s_bd, _, _ = _abs_impulse_sums(filt, T_S, n)
    gap = np.abs(run.estimate - run.continuous_estimate).max(axis=0)
    for i, dist in enumerate(dists):
        second_order = 1.5 * T_S**3 / 12 * dist.max_rate() * s_ab
        bound = 1.1 * T_S / 2 * run.max_model_rate[i] * s_bd + second_order + 1e-10
        assert gap[i] <= bound
    # The bound is not vacuous: it is far below the estimation error itself.
    error = np.abs(run.disturbance - run.continuous_estimate)[500:].max(axis=0)
    assert np.all(gap < 1e-2 * error)


@pytest.mark.parametrize("filt", RAMP_FILTERS, ids=repr)
def test_ramp_steady_error_matches_closed_form(filt):
    """d = k t, T = 1 ms: steady error = steady_ramp_error(k) within 1.5 k (|C B| T^2 + |C A B| T^3)/12 + 1e-9.

    The sampled estimate's only bias on a ramp is the interval-mean effect,
    C (I - Ad)^-1 (-A B k T^3/12 - A^2 B k T^4/24) = k (C B T^2 + C A B T^3)/12 + ...
    (first order: k T^2/(12 tau) = 5e-5 k; zero-ramp-error filter: k T^2/(6 tau)).
    """
    slope, n = 3.0, 5000
    run = simulate_discrete(filt, [Ramp(slope)], T_S, n)
    _, _, cb, cab = _abs_impulse_sums(filt, T_S, 1)
    tol = 1.5 * slope * (abs(cb) * T_S**2 + abs(cab) * T_S**3) / 12 + 1e-9
    error = run.disturbance[-100:, 0] - run.estimate[-100:, 0]
    np.testing.assert_allclose(error, filt.steady_ramp_error(slope), rtol=0, atol=tol)


def test_first_order_ramp_error_exact_discrete_value():
    """First order on a ramp: steady error is exactly k (T/(1 - e^{-T/tau}) - T/2) = k (tau + T^2/(12 tau) + ...)."""
    slope = 3.0
    run = simulate_discrete(FirstOrderFilter(TAU_S), [Ramp(slope)], T_S, 2000)
    expected = slope * (T_S / -math.expm1(-T_S / TAU_S) - T_S / 2)
    assert run.disturbance[-1, 0] - run.estimate[-1, 0] == pytest.approx(expected, rel=1e-9)


@settings(max_examples=150, deadline=None)
@given(
    tau=st.floats(1e-3, 1.0),
    sample_time=st.floats(1e-4, 0.1),
    dhat0=st.floats(-10.0, 10.0),
    v0=st.floats(-10.0, 10.0),
    steps=st.lists(st.tuples(st.floats(-100.0, 100.0), st.floats(-100.0, 100.0)), min_size=1, max_size=30),
)
def test_first_order_exact_discrete_identity(tau, sample_time, dhat0, v0, steps):
    """First order: dhat_{k+1} = e^{-T/tau} dhat_k + (1 - e^{-T/tau}) dbar_k, dbar_k = (v_{k+1} - v_k)/T - a_k."""
    ude = DiscreteUDE(FirstOrderFilter(tau), sample_time)
    ude.reset(v0, dhat0)
    decay = math.exp(-sample_time / tau)
    dhat, v = dhat0, v0
    for acceleration, velocity in steps:
        ude.hold(acceleration)
        out = ude.update(velocity)[0]
        dbar = (velocity - v) / sample_time - acceleration
        dhat = decay * dhat + (1.0 - decay) * dbar
        v = velocity
        assert out == pytest.approx(dhat, rel=1e-9, abs=1e-9 * (1.0 + abs(dbar)))


def test_constant_disturbance_from_reset_is_an_equilibrium():
    """reset(v, e) then a sample whose mean disturbance is e leaves the estimate at e, for each filter."""
    for filt in FILTERS_UNDER_TEST:
        ude = DiscreteUDE(filt, T_S, n_channels=2)
        e, v, a = np.array([0.5, -2.0]), np.array([1.0, 0.0]), np.array([0.3, 0.1])
        ude.reset(v, e)
        np.testing.assert_allclose(ude.estimate, e, rtol=1e-13)
        for _ in range(3):
            ude.hold(a)
            v = v + T_S * (a + e)
            np.testing.assert_allclose(ude.update(v), e, rtol=1e-9)


def test_channels_are_independent():
    """A 2-channel estimator equals two 1-channel estimators fed the same per-channel data."""
    rng = np.random.default_rng(1)
    filt = SecondOrderFilter(natural_frequency_radps=30.0, damping_ratio=0.6)
    both = DiscreteUDE(filt, T_S, n_channels=2)
    singles = [DiscreteUDE(filt, T_S), DiscreteUDE(filt, T_S)]
    v0 = rng.normal(size=2)
    both.reset(v0, [0.1, -0.2])
    for i, s in enumerate(singles):
        s.reset(v0[i], [0.1, -0.2][i])
    for _ in range(50):
        a, v = rng.normal(size=2), rng.normal(size=2)
        both.hold(a)
        out = both.update(v)
        for i, s in enumerate(singles):
            s.hold(a[i])
            assert s.update(v[i])[0] == pytest.approx(out[i], rel=1e-14, abs=1e-14)


def _twin_run(filt, actions):
    """Apply (method, arg) actions to a fresh estimator, ignoring NonFiniteInputError; return outputs."""
    ude = DiscreteUDE(filt, T_S, n_channels=2)
    ude.reset([0.0, 0.0])
    outputs = []
    for method, arg in actions:
        try:
            result = getattr(ude, method)(arg)
        except NonFiniteInputError:
            continue
        if method == "update":
            outputs.append(result)
    return ude, outputs


@pytest.mark.parametrize("filt", FILTERS_UNDER_TEST, ids=repr)
def test_non_finite_input_is_refused_and_never_absorbed(filt):
    """NaN/inf velocity or acceleration raise NonFiniteInputError; later results equal a run without the bad call."""
    nan, inf = float("nan"), float("inf")
    clean = [("hold", [0.1, 0.2]), ("update", [0.01, 0.02]), ("hold", [0.3, -0.1]), ("update", [0.02, 0.0])]
    dirty = [
        ("hold", [0.1, 0.2]),
        ("update", [nan, 0.02]),
        ("update", [0.01, 0.02]),
        ("hold", [0.3, inf]),
        ("hold", [0.3, -0.1]),
        ("update", [0.02, -inf]),
        ("update", [0.02, 0.0]),
    ]
    ude, clean_out = _twin_run(filt, clean)
    dirty_ude, dirty_out = _twin_run(filt, dirty)
    assert len(dirty_out) == len(clean_out) == 2
    for a, b in zip(clean_out, dirty_out):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ude.estimate, dirty_ude.estimate)
    # The estimate is unchanged by a refused call.
    before = dirty_ude.estimate
    dirty_ude.hold([0.0, 0.0])
    with pytest.raises(NonFiniteInputError) as info:
        dirty_ude.update([nan, nan])
    assert info.value.name == "velocity"
    np.testing.assert_array_equal(dirty_ude.estimate, before)
    with pytest.raises(NonFiniteInputError):
        dirty_ude.reset([nan, 0.0])
    np.testing.assert_array_equal(dirty_ude.estimate, before)


def test_usage_order_errors():
    """update/hold/estimate before reset, and update twice without hold, raise EstimatorUsageError."""
    ude = DiscreteUDE(FirstOrderFilter(TAU_S), T_S)
    with pytest.raises(EstimatorUsageError):
        ude.update(0.0)
    with pytest.raises(EstimatorUsageError):
        ude.hold(0.0)
    with pytest.raises(EstimatorUsageError):
        _ = ude.estimate
    ude.reset(0.0)
    with pytest.raises(EstimatorUsageError):
        ude.update(0.0)  # no hold since reset
    ude.hold(1.0)
    ude.hold(0.0)  # re-hold is allowed: the last value counts
    assert ude.update(0.0)[0] == 0.0
    with pytest.raises(EstimatorUsageError):
        ude.update(0.0)
    assert isinstance(EstimatorUsageError("x"), RuntimeError)


def test_clipping_clips_output_only_and_counts_clipped_updates():
    """With estimate_bound, output = clip(unbounded output) every step; clip_count = steps with any channel clipped."""
    filt = FirstOrderFilter(TAU_S)
    bound = np.array([0.5, 2.0])
    bounded = DiscreteUDE(filt, T_S, n_channels=2, estimate_bound=bound)
    free = DiscreteUDE(filt, T_S, n_channels=2)
    for u in (bounded, free):
        u.reset([0.0, 0.0])
    v = np.zeros(2)
    expected_count = 0
    for k in range(600):
        d = np.array([1.0, 1.0]) if k < 300 else np.array([0.0, 0.0])  # 1.0 exceeds bound[0] only
        v = v + T_S * d
        for u in (bounded, free):
            u.hold([0.0, 0.0])
        raw, out = free.update(v), bounded.update(v)
        np.testing.assert_allclose(out, np.clip(raw, -bound, bound), rtol=0, atol=0)
        expected_count += bool(np.any(np.abs(raw) > bound))
    assert 0 < bounded.clip_count == expected_count < 600
    # No wind-up: once d returns to 0 the output follows the unbounded estimator.
    np.testing.assert_array_equal(bounded.estimate, free.estimate)
    bounded.reset([0.0, 0.0], [5.0, 5.0])
    assert bounded.clip_count == 0
    np.testing.assert_array_equal(bounded.estimate, [0.5, 2.0])


def test_returned_arrays_are_copies():
    """Mutating the array returned by update/estimate does not change the estimator."""
    ude = DiscreteUDE(FirstOrderFilter(TAU_S), T_S)
    ude.reset(0.0, 1.0)
    ude.hold(0.0)
    out = ude.update(T_S * 1.0)
    out[0] = 99.0
    est = ude.estimate
    est[0] = -99.0
    assert ude.estimate[0] == pytest.approx(1.0)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"sample_time_s": 0.0}, "sample_time_s"),
        ({"sample_time_s": -1e-3}, "sample_time_s"),
        ({"sample_time_s": float("nan")}, "sample_time_s"),
        ({"sample_time_s": float("inf")}, "sample_time_s"),
        ({"n_channels": 0}, "n_channels"),
        ({"n_channels": 2.0}, "n_channels"),
        ({"estimate_bound": 0.0}, "estimate_bound"),
        ({"estimate_bound": -1.0}, "estimate_bound"),
        ({"estimate_bound": float("nan")}, "estimate_bound"),
        ({"estimate_bound": [1.0, 2.0, 3.0]}, "estimate_bound"),
        ({"estimate_bound": "big"}, "estimate_bound"),
        ({"filter": 0.05}, "filter"),
    ],
)
def test_constructor_validation(kwargs, name):
    """Invalid constructor arguments raise InvalidParameterError naming the argument."""
    args = {"filter": FirstOrderFilter(TAU_S), "sample_time_s": T_S, "n_channels": 2, **kwargs}
    with pytest.raises(InvalidParameterError) as info:
        DiscreteUDE(**args)
    assert info.value.name == name
    assert name in str(info.value)


def test_wrong_input_shape_is_refused():
    """A velocity of the wrong length raises InvalidParameterError; a scalar broadcasts to all channels."""
    ude = DiscreteUDE(FirstOrderFilter(TAU_S), T_S, n_channels=2)
    ude.reset(0.0)
    ude.hold(0.0)
    with pytest.raises(InvalidParameterError):
        ude.update([0.0, 0.0, 0.0])
    out = ude.update(T_S)  # scalar velocity for both channels
    assert out.shape == (2,) and out[0] == out[1]


@pytest.mark.parametrize("filt", FILTERS_UNDER_TEST, ids=repr)
def test_float_list_route_equals_the_array_route(filt):
    """update_values/hold_values are update/hold without the array conversions: the same numbers, bit for bit.

    Independent route: the array methods, whose arithmetic is checked against closed forms above.
    """
    rng = np.random.default_rng(3)
    arrays = DiscreteUDE(filt, T_S, n_channels=2, estimate_bound=0.5)
    floats = DiscreteUDE(filt, T_S, n_channels=2, estimate_bound=0.5)
    arrays.reset([0.1, -0.2])
    floats.reset([0.1, -0.2])
    for _ in range(300):
        a, v = rng.normal(size=2), rng.normal(size=2) * 1e-2
        arrays.hold(a)
        floats.hold_values(a.tolist())
        out = floats.update_values(v.tolist())
        assert isinstance(out, list)
        np.testing.assert_array_equal(arrays.update(v), out)
    assert arrays.clip_count == floats.clip_count > 0  # the bound of 0.5 is reached by the random input


def test_float_list_route_refuses_what_the_array_route_refuses():
    """A wrong length, a non-number or a NaN is refused before the state changes (the next result is unchanged)."""
    ude = DiscreteUDE(FirstOrderFilter(TAU_S), T_S, n_channels=2)
    twin = DiscreteUDE(FirstOrderFilter(TAU_S), T_S, n_channels=2)
    for est in (ude, twin):
        est.reset([0.0, 0.0])
        est.hold_values([0.5, -0.5])
    with pytest.raises(InvalidParameterError) as info:
        ude.update_values([0.01])  # a scalar broadcasts in update(); a list for a hot loop must be complete
    assert info.value.name == "velocity"
    with pytest.raises(InvalidParameterError):
        ude.update_values(["a", "b"])
    with pytest.raises(NonFiniteInputError):
        ude.update_values([float("nan"), 0.0])
    with pytest.raises(NonFiniteInputError):
        ude.hold_values([0.5, float("inf")])
    assert ude.update_values([0.01, 0.02]) == twin.update_values([0.01, 0.02])
