"""fri_mpc.sensing: what the controller measures, the true state delay_steps late plus seeded white noise."""

from __future__ import annotations

import numpy as np
import pytest

from fri_mpc.config.settings import SensorSettings
from fri_mpc.plants.base import PlantState
from fri_mpc.sensing import Sensor


def _states(n):
    """State k: CoM (k, -k) mm, velocity (2k, 3k) mm/s, so every sample is told apart."""
    return [PlantState(1e-3 * np.array([k, -k], dtype=float), 1e-3 * np.array([2 * k, 3 * k], dtype=float))
            for k in range(n)]


def _measure_all(settings, states):
    sensor = Sensor(settings, len(states))
    sensor.reset(states[0])
    return [sensor.measure(k, 1e-3 * k, s) for k, s in enumerate(states)]


def test_without_noise_or_delay_the_measurement_is_the_state():
    """The exact sensor returns the state's own arrays and the sample's time."""
    states = _states(5)
    for k, (m, s) in enumerate(zip(_measure_all(SensorSettings(), states), states)):
        assert m.time_s == 1e-3 * k
        assert m.com_m is s.com_m and m.com_velocity_mps is s.com_velocity_mps


@pytest.mark.parametrize("delay", [1, 4])
def test_a_delay_of_k_periods_shows_the_state_of_k_samples_ago(delay):
    """Sample n sees state n - k; before that the initial state (the history reset() fills)."""
    states = _states(12)
    seen = [m.com_m[0] for m in _measure_all(SensorSettings(delay_steps=delay), states)]
    expected = [states[max(n - delay, 0)].com_m[0] for n in range(len(states))]
    assert seen == expected


def test_noise_has_the_configured_standard_deviations_and_no_bias():
    """20 000 samples of sigma_x = 2 mm and sigma_v = 5 mm/s: sample std within 3 % (its own std is
    sigma / sqrt(2 n) = 0.5 %), mean within 4 sigma / sqrt(n) of 0; position and velocity noise uncorrelated."""
    n = 20000
    sigma_x, sigma_v = 2e-3, 5e-3
    zero = PlantState(np.zeros(2), np.zeros(2))
    meas = _measure_all(SensorSettings(noise_com_m=sigma_x, noise_com_velocity_mps=sigma_v, seed=5), [zero] * n)
    x = np.array([m.com_m for m in meas])
    v = np.array([m.com_velocity_mps for m in meas])
    np.testing.assert_allclose(x.std(axis=0), sigma_x, rtol=0.03)
    np.testing.assert_allclose(v.std(axis=0), sigma_v, rtol=0.03)
    assert np.all(np.abs(x.mean(axis=0)) < 4 * sigma_x / np.sqrt(n))
    assert abs(np.corrcoef(x[:, 0], v[:, 0])[0, 1]) < 4 / np.sqrt(n)


def test_the_same_seed_gives_the_same_noise_and_another_seed_other_noise():
    """The noise is drawn from the seed up front: two sensors of one seed agree bit for bit."""
    states = _states(50)
    a = _measure_all(SensorSettings(noise_com_m=1e-3, seed=3), states)
    b = _measure_all(SensorSettings(noise_com_m=1e-3, seed=3), states)
    c = _measure_all(SensorSettings(noise_com_m=1e-3, seed=4), states)
    assert all(np.array_equal(p.com_m, q.com_m) for p, q in zip(a, b))
    assert not all(np.array_equal(p.com_m, q.com_m) for p, q in zip(a, c))
    # velocity noise 0: the velocity is measured exactly although the position is noisy
    assert all(np.array_equal(m.com_velocity_mps, s.com_velocity_mps) for m, s in zip(a, states))


def test_delay_and_noise_compose():
    """Delay 2 with noise: measurement n minus the noise of sample n is the state of sample n - 2."""
    states = _states(20)
    settings = SensorSettings(noise_com_m=1e-3, delay_steps=2, seed=9)
    noisy = _measure_all(settings, states)
    noise = _measure_all(settings, [PlantState(np.zeros(2), np.zeros(2))] * 20)  # same seed: the noise alone
    for n, (m, e) in enumerate(zip(noisy, noise)):
        np.testing.assert_allclose(m.com_m - e.com_m, states[max(n - 2, 0)].com_m, atol=1e-15)
