"""Sample i is a function of (seed, i) alone; each distribution draws what it says."""

from __future__ import annotations

import math
import random

import numpy as np

from fri_mpc.campaign import draw_sample, load_spec, plan_tasks
from fri_mpc.campaign.sampling import draw_value
from fri_mpc.campaign.spec import Distribution

EXTRA = """
"model.mass_error_fraction" = { normal = [0.0, 0.1], bounds = [-0.15, 0.05] }
"sensor.noise_com_m" = { loguniform = [1e-5, 1e-3] }
"sensor.delay_steps" = { uniform = [0, 3] }
"estimator.filter" = { choice = ["first_order", "second_order"] }
"controller.settling_time_s" = { x = { uniform = [0.08, 0.12] } }
"""


def test_same_seed_and_index_give_the_same_params_in_any_order(tmp_path, write_campaign):
    spec = load_spec(write_campaign(tmp_path, samples=30, extra=EXTRA))
    forward = [draw_sample(spec, i) for i in range(30)]
    order = list(range(30))
    random.Random(3).shuffle(order)
    shuffled = {i: draw_sample(spec, i) for i in order}
    assert all(shuffled[i] == forward[i] for i in range(30))
    # a larger campaign with the same seed starts with the same samples (sample i ignores the count)
    spec_big = load_spec(write_campaign(tmp_path, samples=60, extra=EXTRA, name="big"))
    assert [draw_sample(spec_big, i) for i in range(30)] == forward
    assert forward[0] != forward[1]


def test_task_ids_are_stable_and_distinct(tmp_path, write_campaign):
    """Two plans of the same campaign give the same ids; every (controller, sample) has its own."""
    path = write_campaign(tmp_path, samples=5, controllers=("sfc", "sfc_ude"))
    a, b = plan_tasks(load_spec(path)), plan_tasks(load_spec(path))
    assert [t["task_id"] for t in a] == [t["task_id"] for t in b]
    assert len({t["task_id"] for t in a}) == 10


def test_draws_respect_each_distribution(tmp_path, write_campaign):
    spec = load_spec(write_campaign(tmp_path, samples=200, extra=EXTRA))
    draws = [draw_sample(spec, i) for i in range(200)]
    mass = np.array([d["model.mass_error_fraction"] for d in draws])
    noise = np.array([d["sensor.noise_com_m"] for d in draws])
    delay = [d["sensor.delay_steps"] for d in draws]
    ts = [d["controller.settling_time_s"] for d in draws]
    assert mass.min() >= -0.15 and mass.max() <= 0.05  # truncated normal stays in its bounds
    assert noise.min() >= 1e-5 and noise.max() <= 1e-3
    # log-uniform: log10 of the draws uniform on [-5, -3], mean -4 (sd of the mean 0.577 / sqrt(200) = 0.041)
    assert abs(np.mean(np.log10(noise)) + 4.0) < 4 * 0.041
    assert set(delay) == {0, 1, 2, 3} and all(isinstance(v, int) for v in delay)
    assert {d["estimator.filter"] for d in draws} == {"first_order", "second_order"}
    # per-axis: only x is sampled, y keeps the schema default 0.1
    assert all(0.08 <= x <= 0.12 and y == 0.1 for x, y in ts)
    # fresh seeds: every sample has its own sensor-noise seed
    assert len({d["sensor.seed"] for d in draws}) == 200


def test_truncated_normal_mean_matches_closed_form():
    """Normal(0, 1) truncated to [0, inf) has mean sqrt(2 / pi) = 0.798 (half-normal); sd of the mean 0.6 / sqrt(n)."""
    d = Distribution("x.y", "normal", (0.0, 1.0), bounds=(0.0, 50.0))
    rng = np.random.default_rng(5)
    v = np.array([draw_value(d, rng) for _ in range(4000)])
    assert v.min() >= 0.0
    assert abs(v.mean() - math.sqrt(2 / math.pi)) < 4 * 0.6028 / math.sqrt(4000)
