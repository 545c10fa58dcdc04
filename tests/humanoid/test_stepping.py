"""Stepping on the humanoid: the MPC's footstep commands drive the G1's gait (docs/humanoid.md, "Stepping")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.config.settings import SteppingSettings
from fri_mpc.errors import ConfigError
from fri_mpc.mpc.stepping_workspace import SteppingQP
from fri_mpc.stepping.policy import ESTIMATE_EVERYWHERE, StepPolicy
from fri_mpc.stepping.region import ReachableRegion, mirrored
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


def test_a_fixed_landing_is_kept_by_the_stepping_qp_and_released_after():
    """The stepping QP with its landing bounded to a point (stepping.landing_freeze_fraction < 1).

    Fixing a variable of a strictly convex QP at its optimum leaves the optimum where it was; fixed elsewhere, the
    QP returns that landing exactly and CoPs in the stance sole; freed again, the first optimum (the bounds reset).
    """
    w = math.sqrt(9.81 / 0.68159)
    sole = inset(SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03)), (0.015, 0.015))
    region = ReachableRegion(0.25, 0.15, 0.35).polygon("right")
    ankle, q0, cop_prev = np.array([0.0, 0.12]), np.array([0.25, -0.05]), np.array([0.07, 0.12])
    qp = SteppingQP(w, 0.005)
    free = qp.solve(0.2, q0, cop_prev, ankle, sole, mirrored(sole), region)
    assert free.status == "optimal"
    same = qp.solve(0.2, q0, cop_prev, ankle, sole, mirrored(sole), region, landing_fixed_m=free.landing_m)
    np.testing.assert_allclose(same.landing_m, free.landing_m, atol=1e-9, rtol=0)
    np.testing.assert_allclose(same.cops_m, free.cops_m, atol=2e-5, rtol=0)  # DAQP's tolerance, as TOL_M
    other_landing = ankle + np.array([0.1, -0.3])  # inside the region, not the optimum
    moved = qp.solve(0.2, q0, cop_prev, ankle, sole, mirrored(sole), region, landing_fixed_m=other_landing)
    assert moved.status == "optimal"
    np.testing.assert_allclose(moved.landing_m, other_landing, atol=1e-12, rtol=0)
    assert sole.transformed(ankle).contains(moved.cop_m, tol_m=1e-9)
    again = qp.solve(0.2, q0, cop_prev, ankle, sole, mirrored(sole), region)
    np.testing.assert_allclose(again.landing_m, free.landing_m, atol=1e-9, rtol=0)


@pytest.mark.parametrize("key, value, match", [
    ("stepping.max_step_length_m", 0.4, "stepping.max_step_length_m"),  # beyond the legs' reach, 0.368 m
    ("stepping.min_swing_time_s", 0.06, "stepping.min_swing_time_s"),  # faster than the joints move the foot
    ("stepping.min_step_width_m", 0.05, "stepping.min_step_width_m"),  # the soles would overlap
    ("reference.feet", "nao", "plant.engine"),  # the humanoid steps only on its own feet
])
def test_a_step_the_g1_cannot_take_is_refused_before_anything_runs(key, value, match):
    with pytest.raises(ConfigError, match=match):
        build_run(load_config(CONFIG, {key: value}))


def test_the_step_policy_of_a_schedule_without_settings_is_the_sections_defaults():
    # a schedule built without [stepping] (the LIPM engine's tests) reads the estimate everywhere: the same rule as
    # the section's defaults, so that default settings give the LIPM engine's results of before the keys existed
    assert ESTIMATE_EVERYWHERE == StepPolicy.from_settings(SteppingSettings())
    sole = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03))
    assert SteppingSupport(sole, (0.0, 0.0), ReachableRegion(0.25, 0.15, 0.35), "right", 0.3, 1).policy \
        == ESTIMATE_EVERYWHERE
    cfg = load_config(CONFIG)
    assert build_run(cfg).support.policy == StepPolicy(0.5, False, 0.6)  # what g1_push_step.toml sets


@pytest.mark.parametrize("key, value", [("trigger_estimate_weight", -0.1), ("trigger_estimate_weight", 1.5),
                                        ("landing_freeze_fraction", 0.0), ("landing_freeze_fraction", 1.2)])
def test_a_share_outside_its_range_is_refused(key, value):
    with pytest.raises(ConfigError, match=f"stepping.{key}"):
        load_config(CONFIG, {f"stepping.{key}": value})
    args = {"trigger_estimate_weight": 1.0, "estimate_in_landing": True, "landing_freeze_fraction": 1.0, key: value}
    with pytest.raises(ConfigError, match=f"stepping.{key}"):
        StepPolicy(**args)


def test_a_policy_built_from_python_is_checked_by_the_sections_rule():
    # StepPolicy validates through SteppingSettings: a flag that is not one is refused as in a config file
    with pytest.raises(ConfigError, match="stepping.estimate_in_landing"):
        StepPolicy(1.0, "maybe", 1.0)
    with pytest.raises(ConfigError, match="stepping.estimate_in_landing"):
        load_config(CONFIG, {"stepping.estimate_in_landing": "maybe"})


#: the push of the fixture: 1.5x the 125 N ankle-only mpc_ude survives on the G1 (docs/humanoid.md, "Stepping")
PUSH_N = 190.0


@pytest.fixture(scope="module")
def step_run():
    """The G1 pushed 190 N under the stepping mpc_ude of g1_push_step.toml, until 0.7 s after its touchdown.

    Before the step policy (the estimate read by the landing, the landing free until 8 ms before touchdown) the robot
    fell before landing or 0.3-0.7 s after: the run goes as long.
    """
    cfg = load_config(CONFIG, [f"disturbance.push_force_N={PUSH_N}", "simulation.duration_s=2.0"])
    run = build_run(cfg)
    log, metrics = run.simulate()
    return run, log, metrics


def test_the_g1_survives_a_push_beyond_the_ankle_only_limit_with_one_step(step_run):
    run, log, metrics = step_run
    assert PUSH_N >= 1.5 * 125.0  # the target: 1.5x the ankle-only limit
    assert not metrics["fell"] and metrics["simulated_time_s"] >= 2.0 - 1e-9
    assert len(metrics["steps"]["taken"]) == 1
    # after touchdown the ankle-only MPC keeps the measured DCM inside the feet's hull (the polygon in force) at every
    # sample: the set the ankle can hold it in (docs/formulation.md, section 16); before the step policy it left it
    step = metrics["steps"]["taken"][0]
    t = log["time_s"]
    after = t >= step["touchdown_s"] + 1e-9
    hull = run.support.polygon_at(step["touchdown_s"] + 1e-3)
    outside = hull.signed_margin(log["dcm_m"][after])  # negative inside: minus the distance to the nearest edge
    print("DCM's least depth inside the hull after touchdown [m]:", -float(np.max(outside)))
    assert np.all(outside < 0.0)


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
