"""fri_mpc.disturbance: the components of d(t) and their sum, against their closed forms."""

from __future__ import annotations

import math

import numpy as np

from fri_mpc.disturbance import Disturbance, Push, random_pushes

T = np.linspace(0.0, 10.0, 1001)


def test_the_papers_disturbance_is_two_sin_t_and_two_cos_t():
    """Section IV: d_x = 2 sin t, d_y = 2 cos t (phase pi/2 on y)."""
    d = Disturbance.paper().value(T)
    np.testing.assert_allclose(d, np.column_stack([2 * np.sin(T), 2 * np.cos(T)]), atol=1e-14)


def test_a_sinusoid_has_its_amplitude_frequency_and_phase_per_axis():
    """A sin(om t + phi) per axis, each axis its own (A, om, phi)."""
    d = Disturbance(sine_amplitude_mps2=(1.5, 0.5), sine_frequency_radps=(2.0, 7.0), sine_phase_rad=(0.3, -1.0))
    expected = np.column_stack([1.5 * np.sin(2.0 * T + 0.3), 0.5 * np.sin(7.0 * T - 1.0)])
    np.testing.assert_allclose(d.value(T), expected, atol=1e-14)


def test_a_step_is_zero_before_its_time_and_its_height_from_it_on():
    """Step h at t_s: d(t) = h for t >= t_s (the step time included), 0 before."""
    d = Disturbance(step_mps2=(0.7, -0.2), step_time_s=1.0).value(np.array([0.999, 1.0, 5.0]))
    np.testing.assert_array_equal(d, [[0.0, 0.0], [0.7, -0.2], [0.7, -0.2]])


def test_components_add_up():
    """Superposition: the value of the sum is the sum of the values of each component alone."""
    push = Push(2.0, 0.5, (1.0, -1.0))
    parts = [Disturbance.paper(1.0), Disturbance(constant_mps2=(0.1, 0.2)),
             Disturbance(step_mps2=(0.3, 0.0), step_time_s=4.0), Disturbance(pushes=(push, push))]
    total = Disturbance(sine_amplitude_mps2=(1.0, 1.0), sine_phase_rad=(0.0, np.pi / 2), constant_mps2=(0.1, 0.2),
                        step_mps2=(0.3, 0.0), step_time_s=4.0, pushes=(push, push))
    np.testing.assert_allclose(total.value(T), sum(p.value(T) for p in parts), atol=1e-14)


def test_a_push_acts_over_its_half_open_interval():
    """[start, start + duration): on at its start, off at its end (two back-to-back pushes do not overlap)."""
    a, b = Push(1.0, 0.5, (2.0, 0.0)), Push(1.5, 0.5, (0.0, 3.0))
    d = Disturbance(pushes=(a, b)).value(np.array([0.99, 1.0, 1.49, 1.5, 1.99, 2.0]))
    np.testing.assert_array_equal(d, [[0, 0], [2, 0], [2, 0], [0, 3], [0, 3], [0, 0]])


def test_value_is_vectorised_over_any_shape_of_time():
    """t of shape (n,) gives (n, 2); a scalar gives (2,); (a, b) gives (a, b, 2), each equal to the scalar value."""
    d = Disturbance.paper()
    assert d.value(1.0).shape == (2,)
    grid = T[:1000].reshape(8, 125)
    assert d.value(grid).shape == grid.shape + (2,)
    np.testing.assert_allclose(d.value(grid)[3, 5], d.value(float(grid[3, 5])), atol=0)


def test_push_from_force_divides_by_the_plant_mass():
    """A 10.36 N push along 90 deg on 5.18 kg is 2 m/s^2 along +y for its duration only."""
    push = Push.from_force(10.36, np.pi / 2, 1.0, 0.1, 5.18)
    d = Disturbance(pushes=(push,)).value(np.array([0.99, 1.0, 1.05, 1.1]))
    np.testing.assert_allclose(d, [[0, 0], [0, 2.0], [0, 2.0], [0, 0]], atol=1e-12)


def test_random_pushes_are_reproducible_from_their_seed():
    """The same seed gives the same pushes; another seed gives others; all lie in the window and force range."""
    a = random_pushes(5, (5.0, 10.0), 0.1, (1.0, 9.0), 5.18, seed=3)
    b = random_pushes(5, (5.0, 10.0), 0.1, (1.0, 9.0), 5.18, seed=3)
    c = random_pushes(5, (5.0, 10.0), 0.1, (1.0, 9.0), 5.18, seed=4)
    assert a == b and a != c
    for p in a:
        assert 1.0 <= p.start_s <= 8.9
        assert 5.0 / 5.18 - 1e-12 <= np.hypot(*p.acceleration_mps2) <= 10.0 / 5.18 + 1e-12




def test_a_push_of_force_f_is_f_over_m_along_its_direction():
    """|a| = F / m in the direction (cos a, sin a), whatever the direction."""
    for direction in np.linspace(-math.pi, math.pi, 9):
        p = Push.from_force(20.0, direction, 0.0, 0.1, 4.0)
        np.testing.assert_allclose(p.acceleration_mps2, 5.0 * np.array([math.cos(direction), math.sin(direction)]),
                                   atol=1e-15)


def test_random_pushes_come_sorted_and_cover_their_ranges():
    """Starts sorted in time; 2000 draws of a uniform force and direction reach within 2 % of each end.

    (The chance a uniform draw misses a 2 % end band in 2000 tries is 0.98^2000 = 3e-18.)
    """
    pushes = random_pushes(2000, (5.0, 10.0), 0.1, (1.0, 9.0), 1.0, seed=11)
    starts = [p.start_s for p in pushes]
    assert starts == sorted(starts)
    force = np.array([math.hypot(*p.acceleration_mps2) for p in pushes])
    angle = np.array([math.atan2(p.acceleration_mps2[1], p.acceleration_mps2[0]) for p in pushes])
    assert force.min() < 5.1 and force.max() > 9.9
    assert angle.min() < -math.pi * 0.98 and angle.max() > math.pi * 0.98
    assert min(starts) < 1.0 + 0.16 and max(starts) > 8.9 - 0.16
    assert random_pushes(3, (5.0, 10.0), 0.1, (1.0, 9.0), 1.0, seed=12) != pushes[:3]  # another seed, other draws
