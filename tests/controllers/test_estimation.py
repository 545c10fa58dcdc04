"""The LIPM side of the UDE (fri_mpc/controllers/estimation.py): exact mean acceleration, filters, refusals."""

from __future__ import annotations

import dataclasses
import types
from dataclasses import replace

import numpy as np
import pytest

import ude
from fri_mpc.config import EstimatorSettings, PlantSettings
from fri_mpc.controllers.estimation import LIPMDisturbanceEstimator, filter_keys, make_filters
from fri_mpc.errors import ConfigError
from fri_mpc.model import LIPMParameters, discretise

NAO = LIPMParameters.from_settings(PlantSettings())
#: the NAO's ankle is about 45 mm above its sole: the torque form then differs from the CoP form
NAO_ANKLE = replace(NAO, ankle_height_m=0.045)
DT = 1e-3


def _settings(**keys) -> types.SimpleNamespace:
    """[estimator] settings read by attribute, bypassing validation (what a caller from Python could pass)."""
    base = EstimatorSettings()
    return types.SimpleNamespace(**{**{k: getattr(base, k) for k in EstimatorSettings.model_fields}, **keys})


def _run(model, settings, d_mps2, steps, seed=3):
    """Close nothing: drive the exact ZOH plant with random torques and constant d; return the last estimate."""
    plant = discretise(model, DT, form="torque")
    est = LIPMDisturbanceEstimator(model, DT, settings)
    rng = np.random.default_rng(seed)
    x, v = np.array([0.01, -0.02]), np.array([0.05, 0.0])
    est.reset(v)
    dhat = est.update(v)
    for _ in range(steps):
        u = rng.normal(0.0, 0.5, 2)  # any torque: the estimator must subtract exactly what the model predicts
        est.hold(x, v, u)
        for a in range(2):
            s = plant.Ad @ [x[a], v[a]] + plant.Bd * u[a] + plant.Ed * d_mps2[a]
            x[a], v[a] = s
        dhat = est.update(v)
    return dhat, est


def test_a_constant_disturbance_is_recovered_exactly_with_the_ankle_above_the_sole():
    """With the exact torque-form mean acceleration, dhat -> Ed[1] d / T for a constant d, whatever the torques.

    The model's prediction of v[k+1] (d = 0) is exact, so the velocity residual
    of each period is exactly Ed[1] d, the ZOH disturbance gain; the UDE reads
    it as the mean acceleration Ed[1] d / T = d (1 + w2_u T^2 / 6 + ...), 6e-6
    above d at T = 1 ms. The first-order filter's error decays as e^{-t / tau}:
    after 1 s (20 tau, tau = 0.05 s) it is below e^-20 ~ 2e-9. A CoP-form mean
    (g / Zc instead of g / (Zc - h_a)) would leave a bias proportional to x.
    """
    d = np.array([0.8, -1.5])
    dhat, _ = _run(NAO_ANKLE, EstimatorSettings(), d, 1000)
    gain = discretise(NAO_ANKLE, DT, form="torque").Ed[1] / DT
    assert gain == pytest.approx(1.0 + NAO_ANKLE.torque_form_omega2 * DT**2 / 6, rel=1e-9)
    np.testing.assert_allclose(dhat, gain * d, rtol=1e-8, atol=0)


def test_one_two_channel_estimator_serves_equal_filters_and_per_axis_ones_agree():
    """Equal filters share one DiscreteUDE; different ones give, per axis, what that axis's filter alone gives."""
    d = np.array([0.3, 0.6])
    _, shared = _run(NAO, EstimatorSettings(), d, 5)
    assert len(shared._estimators) == 1
    mixed, est = _run(NAO, EstimatorSettings(time_constant_s=(0.05, 0.02)), d, 60)
    assert len(est._estimators) == 2
    alone_x, _ = _run(NAO, EstimatorSettings(time_constant_s=(0.05, 0.05)), d, 60)
    alone_y, _ = _run(NAO, EstimatorSettings(time_constant_s=(0.02, 0.02)), d, 60)
    assert mixed[0] == alone_x[0] and mixed[1] == alone_y[1]
    assert mixed[1] != mixed[0]  # the faster filter has come closer to d in 60 ms


def test_filter_keys_are_the_ude_filter_fields():
    """The [estimator] keys a filter reads are its ude dataclass fields, for every filter ude has."""
    for name, cls in ude.FILTERS.items():
        assert filter_keys(name) == tuple(f.name for f in dataclasses.fields(cls))
    assert filter_keys("first_order") == ("time_constant_s",)
    assert set(filter_keys("second_order")) == {"natural_frequency_radps", "damping_ratio"}


def test_a_filter_ude_does_not_have_is_refused_naming_estimator_filter():
    with pytest.raises(ConfigError, match=r"^estimator\.filter = 'notch': expected one of 'double_zero_error'"):
        make_filters(_settings(filter="notch"))


def test_a_ude_filter_with_a_parameter_that_is_no_estimator_key_is_refused(monkeypatch):
    """A filter ude knows but whose parameter [estimator] does not describe is refused, not given a time constant."""

    @dataclasses.dataclass(frozen=True)
    class NotchFilter:
        notch_frequency_radps: float

    monkeypatch.setattr(ude, "FILTERS", {**ude.FILTERS, "notch": NotchFilter})
    with pytest.raises(ConfigError) as err:
        make_filters(_settings(filter="notch"))
    assert str(err.value).startswith("estimator.filter = 'notch': expected a filter whose parameters are [estimator] keys")
    assert "notch_frequency_radps" in str(err.value) and "\n" not in str(err.value)


def test_a_parameter_ude_refuses_names_its_own_key():
    """A time constant ude refuses names estimator.time_constant_s (not a key that does not exist)."""
    with pytest.raises(ConfigError) as err:
        make_filters(_settings(time_constant_s=(0.05, -1.0)))
    message = str(err.value)
    assert message.startswith("estimator.time_constant_s = (0.05, -1.0): expected ") and "axis y" in message
    assert "estimator.first_order" not in message and "\n" not in message
