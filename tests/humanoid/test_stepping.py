"""Stepping on the humanoid: the MPC's footstep commands drive the G1's gait (docs/humanoid.md, "Stepping")."""

from __future__ import annotations

import numpy as np
import pytest

from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.errors import ConfigError
from fri_mpc.stepping.region import ReachableRegion
from fri_mpc.stepping.setup import inset
from fri_mpc.stepping.support import Footstep, SteppingSupport
from fri_mpc.support import SupportPolygon
from fri_mpc.wbc.gait import SWING, CommandedGait, RetargetedSwing, SwingProfile

CONFIG = "configs/g1_push_step.toml"


def test_inset_moves_each_edge_by_its_margin():
    # a 0.17 x 0.06 box inset by (0.015, 0.01): the box (-0.035, 0.105) x (-0.02, 0.02), by construction
    box = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03))
    out = inset(box, (0.015, 0.01))
    assert np.allclose(np.sort(out.vertices_m[:, 0]), [-0.035, -0.035, 0.105, 0.105])
    assert np.allclose(np.sort(out.vertices_m[:, 1]), [-0.02, -0.02, 0.02, 0.02])


def test_a_retargeted_swing_is_continuous_and_ends_on_the_last_landing():
    # every move of the landing is a minimum-jerk blend over the swing's rest: zero at the move with its first two
    # derivatives (so the reference does not jump), the whole move at touchdown
    base = SwingProfile(0.0, 0.3, (0.0, 0.0, 0.035, 0.0), (0.2, -0.2, 0.035, 0.0), 0.04)
    sw = RetargetedSwing(base)
    before = sw.at(0.1)
    sw.retarget(0.1, (0.25, -0.15))
    after = sw.at(0.1)
    for a, b in zip(before[:3], after[:3]):
        assert np.allclose(a, b, atol=1e-12)
    sw.retarget(0.2, (0.22, -0.18))
    assert np.allclose(sw.at(0.3)[0][:2], [0.22, -0.18])
    assert np.allclose(sw.at(0.3)[1], 0.0, atol=1e-12)  # at rest at touchdown


def test_the_commanded_gait_follows_the_schedule():
    # the schedule's lift-off starts the swing; a moved landing moves the swing's end; touchdown lands it
    sole = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03)).transformed((0.0, 0.12))
    sched = SteppingSupport(sole, (0.0, 0.12), ReachableRegion(0.25, 0.15, 0.35), "right", 0.3, 1)
    gait = CommandedGait(sched, 0.035, 0.04)
    feet = np.array([[0.0, 0.12, 0.035], [0.0, -0.12, 0.035]])
    loaded, held = np.array([300.0, 300.0]), np.array([True, True])
    gait.update(0.0, loaded, feet, np.zeros(2), held, feet[:, :2])
    assert gait.reference is None
    sched.command_step(0.01, Footstep((0.2, -0.1), 0.31))
    gait.update(0.01, np.array([300.0, 0.0]), feet, np.zeros(2), held, feet[:, :2])
    assert gait.mode[1] == SWING and not gait.enabled[1]
    sched.command_step(0.1, Footstep((0.22, -0.12), 0.31))
    gait.update(0.1, np.array([300.0, 0.0]), feet, np.zeros(2), held, feet[:, :2])
    _, prof = gait._active[1]
    assert np.allclose(prof.at(0.31)[0][:2], [0.22, -0.12])


@pytest.mark.parametrize("key, value, match", [
    ("stepping.max_step_length_m", 0.4, "stepping.max_step_length_m"),  # beyond the legs' reach, 0.368 m
    ("stepping.min_swing_time_s", 0.06, "stepping.min_swing_time_s"),  # faster than the joints move the foot
    ("stepping.min_step_width_m", 0.05, "stepping.min_step_width_m"),  # the soles would overlap
    ("reference.feet", "nao", "plant.engine"),  # the humanoid steps only on its own feet
])
def test_a_step_the_g1_cannot_take_is_refused_before_anything_runs(key, value, match):
    with pytest.raises(ConfigError, match=match):
        build_run(load_config(CONFIG, {key: value}))


@pytest.fixture(scope="module")
def step_run():
    """The G1 pushed 140 N (beyond the 125 N ankle-only limit) under the stepping mpc, to just after its touchdown.

    ``mpc`` (no UDE): with ``mpc_ude`` the estimate of the LIPM residual in single support (several m/s^2) moves
    the landing by up to 0.2 m in the swing's last tens of ms (docs/humanoid.md, "Stepping").
    """
    cfg = load_config(CONFIG, ["controller.name=\"mpc\"", "disturbance.push_force_N=140.0",
                               "simulation.duration_s=1.45"])
    run = build_run(cfg)
    log, metrics = run.simulate()
    return run, log, metrics


def test_the_g1_lands_one_step_where_the_mpc_last_commanded_within_the_region(step_run):
    run, log, metrics = step_run
    taken = metrics["steps"]["taken"]
    assert len(taken) == 1 and not metrics["fell"]
    step = taken[0]
    landing = np.array(step["landing_m"])
    # the schedule's landing is the MPC's last command clipped to the region: inside it, relative to the left ankle
    region = run.support.region.polygon("right").transformed((-0.035, 0.1185065))
    assert region.contains(landing, tol_m=1e-9)
    walking = metrics["walking"]
    assert walking["steps_landed"] == 1
    # where the foot frame is once the foot is held, against the last command: a few mm
    assert walking["landing_error_per_step_m"][0] < 0.005
    # from lift-off to touchdown the swing foot carries no force (its forces fixed at zero, as walking does)
    t = log["time_s"]
    swing = (t > step["lift_off_s"] + 0.02) & (t < step["touchdown_s"] - 0.03)
    assert np.all(log["foot_force_right_N"][swing] < 1.0)
