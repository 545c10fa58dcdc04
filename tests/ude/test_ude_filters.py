"""Tests of ude.filters: realisations, exact ZOH, frequency response, validation, registry."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from ude import (
    FILTERS,
    DoubleZeroErrorFilter,
    Filter,
    FirstOrderFilter,
    InvalidParameterError,
    NonFiniteInputError,
    SecondOrderFilter,
    make_filter,
)

ALL_FILTERS = [
    FirstOrderFilter(time_constant_s=0.05),
    FirstOrderFilter(time_constant_s=1e-3),
    SecondOrderFilter(natural_frequency_radps=20.0, damping_ratio=0.3),
    SecondOrderFilter(natural_frequency_radps=20.0, damping_ratio=0.7),
    SecondOrderFilter(natural_frequency_radps=20.0, damping_ratio=1.0),
    SecondOrderFilter(natural_frequency_radps=20.0, damping_ratio=2.5),
    SecondOrderFilter(natural_frequency_radps=300.0, damping_ratio=1.0 + 1e-9),
    DoubleZeroErrorFilter(time_constant_s=0.05),
    DoubleZeroErrorFilter(time_constant_s=2e-3),
]
SAMPLE_TIMES_S = [1e-4, 1e-3, 5e-3, 2e-2, 0.1, 1.0]


def _ids(f):
    return repr(f)


def _scipy_zoh(filt: Filter, t: float):
    a, b, _ = filt.state_space()
    n = a.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a
    aug[:n, n:] = b
    e = sla.expm(aug * t)
    return e[:n, :n], e[:n, n:]


@pytest.mark.parametrize("filt", ALL_FILTERS, ids=_ids)
@pytest.mark.parametrize("t", SAMPLE_TIMES_S)
def test_discrete_state_space_matches_scipy_expm(filt, t):
    """(Ad, Bd) equal the scipy.linalg.expm ZOH of [[A, B], [0, 0]] T to 1e-12 (norm-relative).

    A 1e-14 absolute floor covers entries that decay far below 1 (e^{-50} at
    T = 0.1 s, tau = 2 ms), where expm itself has absolute errors ~1e-15.
    """
    ad, bd, c = filt.discrete_state_space(t)
    ad_ref, bd_ref = _scipy_zoh(filt, t)
    assert ad.shape == ad_ref.shape and bd.shape == bd_ref.shape
    assert np.max(np.abs(ad - ad_ref)) <= 1e-12 * np.max(np.abs(ad_ref)) + 1e-14
    assert np.max(np.abs(bd - bd_ref)) <= 1e-12 * np.max(np.abs(bd_ref)) + 1e-14
    np.testing.assert_array_equal(c, filt.state_space()[2])


@pytest.mark.parametrize("t", [1e-4, 1e-3, 0.1, 1.0, 10.0])
def test_repeated_pole_exponential_matches_exact_formula(t):
    """zeta = 1 (q = 0 limit): Ad = e^{-wt}[[1 + wt, t], [-w^2 t, 1 - wt]] entrywise to 1e-13 relative."""
    w = 20.0
    ad, _, _ = SecondOrderFilter(natural_frequency_radps=w, damping_ratio=1.0).discrete_state_space(t)
    exact = math.exp(-w * t) * np.array([[1 + w * t, t], [-w * w * t, 1 - w * t]])
    np.testing.assert_allclose(ad, exact, rtol=1e-13, atol=0.0)


def test_first_order_discretisation_is_exponential():
    """First order: Ad = e^{-T/tau}, Bd = 1 - e^{-T/tau} exactly (paper eq. (19) over one sample)."""
    ad, bd, c = FirstOrderFilter(time_constant_s=0.05).discrete_state_space(1e-3)
    assert ad[0, 0] == pytest.approx(math.exp(-0.02), rel=1e-15)
    assert bd[0, 0] == pytest.approx(-math.expm1(-0.02), rel=1e-15)
    assert c[0, 0] == 1.0


@pytest.mark.parametrize("filt", ALL_FILTERS, ids=_ids)
def test_short_sample_time_zoh_is_accurate_per_entry(filt):
    """At T = 1e-4 s every entry of Bd (including the O(T^2) one) matches scipy to 1e-12 relative."""
    _, bd, _ = filt.discrete_state_space(1e-4)
    _, bd_ref = _scipy_zoh(filt, 1e-4)
    np.testing.assert_allclose(bd, bd_ref, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("filt", ALL_FILTERS, ids=_ids)
def test_state_space_shapes_and_unity_dc_gain(filt):
    """A is (n,n) Hurwitz, B (n,1), C (1,n) with n = order, and -C A^-1 B = 1 (DC gain)."""
    a, b, c = filt.state_space()
    n = filt.order
    assert a.shape == (n, n) and b.shape == (n, 1) and c.shape == (1, n)
    assert np.all(np.linalg.eigvals(a).real < 0.0)
    assert (-c @ np.linalg.solve(a, b))[0, 0] == pytest.approx(1.0, rel=1e-13)
    assert complex(filt.frequency_response(0.0)) == 1.0


@pytest.mark.parametrize("filt", ALL_FILTERS, ids=_ids)
def test_frequency_response_matches_state_space(filt):
    """Gf(j om) from the transfer function equals C (j om I - A)^-1 B to 1e-12 over 1e-2..1e4 rad/s."""
    a, b, c = filt.state_space()
    omegas = np.logspace(-2, 4, 61)
    ref = np.array([(c @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b))[0, 0] for w in omegas])
    np.testing.assert_allclose(filt.frequency_response(omegas), ref, rtol=1e-12)
    np.testing.assert_allclose(filt.error_response(omegas), 1.0 - ref, rtol=1e-9, atol=1e-15)


def test_frequency_response_is_vectorised():
    """frequency_response keeps the input shape (0-d for a scalar) and is conjugate-symmetric."""
    filt = SecondOrderFilter(natural_frequency_radps=10.0, damping_ratio=0.5)
    omegas = np.array([[0.5, 1.0, 2.0], [5.0, 10.0, 20.0]])
    g = filt.frequency_response(omegas)
    assert g.shape == (2, 3) and np.iscomplexobj(g)
    assert np.ndim(filt.frequency_response(3.0)) == 0
    np.testing.assert_allclose(filt.frequency_response(-omegas), np.conj(g), rtol=1e-15)


def test_frequency_response_rejects_non_finite():
    """NaN or infinite frequencies raise NonFiniteInputError."""
    with pytest.raises(NonFiniteInputError):
        FirstOrderFilter(0.1).frequency_response([1.0, float("nan")])
    with pytest.raises(NonFiniteInputError):
        FirstOrderFilter(0.1).error_response(float("inf"))


def test_first_order_closed_forms():
    """First order: |1 - Gf(j om)| = tau om / sqrt(1 + (tau om)^2) (docs/formulation.md, section 5 (The UDE and its discretisation)) and ramp error tau k."""
    filt = FirstOrderFilter(time_constant_s=0.05)
    # The paper's case: d = 2 sin(t), tau = 0.05 s -> 0.0999 m/s^2 steady error amplitude.
    assert 2.0 * abs(filt.error_response(1.0)) == pytest.approx(2 * 0.05 / math.sqrt(1 + 0.05**2))
    assert round(2.0 * abs(filt.error_response(1.0)), 4) == 0.0999
    assert filt.steady_ramp_error(3.0) == pytest.approx(0.15)


def test_second_order_ramp_error_closed_form():
    """Second order: ramp error 2 zeta k / wf, equal to lim (1 - Gf(j om))/(j om) * k as om -> 0."""
    filt = SecondOrderFilter(natural_frequency_radps=20.0, damping_ratio=0.7)
    assert filt.steady_ramp_error(2.0) == pytest.approx(2 * 0.7 * 2.0 / 20.0)
    om = 1e-5
    assert (filt.error_response(om) / (1j * om)).real * 2.0 == pytest.approx(
        filt.steady_ramp_error(2.0), rel=1e-8
    )


def test_double_zero_filter_error_has_double_zero_at_origin():
    """1 - Gf(j om) ~ -(tau om)^2 as om -> 0 (double zero): ramp error 0, parabola error c tau^2."""
    tau = 0.05
    filt = DoubleZeroErrorFilter(time_constant_s=tau)
    for om in (1e-3, 1e-2):
        ratio = complex(filt.error_response(om) / (1j * om) ** 2)
        assert ratio.real == pytest.approx(tau**2, rel=1e-5)
    # Exact: 1 - Gf = tau^2 s^2 / (1 + tau s)^2 at any frequency.
    oms = np.logspace(-1, 3, 9)
    s = 1j * oms
    np.testing.assert_allclose(filt.error_response(oms), (tau * s) ** 2 / (1 + tau * s) ** 2, rtol=1e-12)
    assert filt.steady_ramp_error(5.0) == 0.0
    assert filt.steady_parabola_error(3.0) == pytest.approx(3.0 * tau**2)


def test_double_zero_filter_gain_peak_claim():
    """Docstring claim: max |Gf(j om)| = 2/sqrt(3) at tau om = 1/sqrt(2)."""
    tau = 0.05
    filt = DoubleZeroErrorFilter(time_constant_s=tau)
    oms = np.linspace(0.01, 100.0, 200001) / tau
    gains = np.abs(filt.frequency_response(oms))
    i = int(np.argmax(gains))
    assert gains[i] == pytest.approx(2 / math.sqrt(3), rel=1e-6)
    assert oms[i] * tau == pytest.approx(1 / math.sqrt(2), rel=1e-3)


BAD_VALUES = [0.0, -1.0, float("nan"), float("inf"), float("-inf"), "0.1", None, True]


@pytest.mark.parametrize("bad", BAD_VALUES, ids=repr)
@pytest.mark.parametrize(
    "cls, kwargs, field",
    [
        (FirstOrderFilter, {"time_constant_s": 0.1}, "time_constant_s"),
        (SecondOrderFilter, {"natural_frequency_radps": 10.0, "damping_ratio": 0.7}, "natural_frequency_radps"),
        (SecondOrderFilter, {"natural_frequency_radps": 10.0, "damping_ratio": 0.7}, "damping_ratio"),
        (DoubleZeroErrorFilter, {"time_constant_s": 0.1}, "time_constant_s"),
    ],
)
def test_invalid_parameters_are_refused_naming_the_field(cls, kwargs, field, bad):
    """Zero, negative, NaN, inf, non-numbers and bools raise InvalidParameterError naming the field."""
    with pytest.raises(InvalidParameterError) as info:
        cls(**{**kwargs, field: bad})
    assert info.value.name == field
    assert field in str(info.value) and "positive" in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("bad", [0.0, -1e-3, float("nan"), float("inf")], ids=repr)
def test_discrete_state_space_refuses_bad_sample_time(bad):
    """discrete_state_space refuses a non-positive or non-finite sample time, naming sample_time_s."""
    with pytest.raises(InvalidParameterError) as info:
        FirstOrderFilter(0.1).discrete_state_space(bad)
    assert info.value.name == "sample_time_s"


def test_ramp_error_refuses_non_finite_slope():
    """steady_ramp_error(NaN) raises InvalidParameterError naming slope."""
    for filt in (FirstOrderFilter(0.1), SecondOrderFilter(10.0, 0.7), DoubleZeroErrorFilter(0.1)):
        with pytest.raises(InvalidParameterError) as info:
            filt.steady_ramp_error(float("nan"))
        assert info.value.name == "slope"


def test_filters_are_frozen_and_normalised():
    """Filters are immutable and store their parameters as floats (int 1 -> 1.0)."""
    filt = FirstOrderFilter(time_constant_s=1)
    assert isinstance(filt.time_constant_s, float)
    with pytest.raises(AttributeError):
        filt.time_constant_s = 2.0  # type: ignore[misc]
    assert FirstOrderFilter(0.1) == FirstOrderFilter(0.1)


def test_registry_builds_each_filter_by_name():
    """make_filter(name, **params) returns the registered class with those parameters."""
    assert set(FILTERS) == {"first_order", "second_order", "double_zero_error"}
    assert make_filter("first_order", time_constant_s=0.05) == FirstOrderFilter(0.05)
    assert make_filter(
        "second_order", natural_frequency_radps=20.0, damping_ratio=0.7
    ) == SecondOrderFilter(20.0, 0.7)
    assert make_filter("double_zero_error", time_constant_s=0.05) == DoubleZeroErrorFilter(0.05)
    with pytest.raises(TypeError):
        FILTERS["mine"] = FirstOrderFilter  # type: ignore[index]


def test_registry_unknown_name_lists_known_names():
    """An unknown filter name raises InvalidParameterError whose message lists every known name."""
    with pytest.raises(InvalidParameterError) as info:
        make_filter("third_order", time_constant_s=0.05)
    assert info.value.name == "name"
    for known in FILTERS:
        assert repr(known) in str(info.value)


def test_registry_wrong_parameters_list_the_fields():
    """Missing or unexpected parameters raise InvalidParameterError listing the class's fields."""
    with pytest.raises(InvalidParameterError) as info:
        make_filter("second_order", natural_frequency_radps=20.0)
    assert "damping_ratio" in str(info.value)
    with pytest.raises(InvalidParameterError):
        make_filter("first_order", time_constant_s=0.05, extra=1.0)
    with pytest.raises(InvalidParameterError) as info:
        make_filter("first_order", time_constant_s=-1.0)
    assert info.value.name == "time_constant_s"
