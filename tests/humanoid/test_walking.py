"""The G1 walking footstep plans: the swing profile, contact switching, landings, slip, refusals, both engines."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fri_mpc.bench.walking import fri_rms_m
from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.errors import ConfigError
from fri_mpc.humanoid.posture import MIN_KNEE_BEND_RAD, reach_limit_m
from fri_mpc.walking.schedule import WalkingSchedule
from fri_mpc.wbc import gait as G

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
#: two steps: initial DSP 1 s, SSP 1.0-1.7 (right foot swings), DSP 1.7-1.9, SSP 1.9-2.6 (left), final DSP 2.6-3.6
SHORT = ("reference.n_steps=2", "simulation.duration_s=3.2", "humanoid.settle_s=0.2")


def _build(name: str, *overrides: str):
    return build_run(load_config(CONFIGS / name, list(overrides)))


# -- the swing profile: closed forms -------------------------------------------------------------------------


def test_swing_profile_leaves_and_lands_at_rest_and_peaks_at_the_step_height():
    """q(s) = 10 s^3 - 15 s^4 + 6 s^5 and 64 s^3 (1 - s)^3: poses at the ends, zero velocity and acceleration
    there, the bump's height h at s = 1/2 (and the blend's 1/2: halfway)."""
    prof = G.SwingProfile(1.0, 0.7, (0.0, -0.12, 0.035, 0.0), (0.2, -0.12, 0.035, 0.3), 0.04)
    for t, pose in ((1.0, prof.start), (1.7, prof.end)):
        pos, vel, acc, yaw, wz, az = prof.at(t)
        np.testing.assert_allclose(pos, pose[:3], atol=1e-12)
        assert yaw == pytest.approx(pose[3], abs=1e-12)
        np.testing.assert_allclose(np.r_[vel, acc, wz, az], 0.0, atol=1e-9)
    pos, vel, _, yaw, _, _ = prof.at(1.35)
    np.testing.assert_allclose(pos, [0.1, -0.12, 0.035 + 0.04], atol=1e-12)
    assert yaw == pytest.approx(0.15)
    # peak horizontal speed of the blend: 1.875 D / T (q'(1/2) = 30/16), the bound the swing-time refusal uses
    assert vel[0] == pytest.approx(1.875 * 0.2 / 0.7)


def test_swing_profile_derivatives_match_finite_differences():
    """An independent route: central differences of the position and yaw give the velocity and acceleration."""
    prof = G.SwingProfile(0.0, 0.6, (0.1, 0.1, 0.03, 0.2), (0.25, 0.13, 0.034, -0.1), 0.05)
    h = 1e-5
    for t in (0.07, 0.21, 0.33, 0.52):
        (p0, _, _, y0, _, _), (p1, v1, a1, y1, w1, al1), (p2, _, _, y2, _, _) = (prof.at(t - h), prof.at(t),
                                                                                 prof.at(t + h))
        np.testing.assert_allclose(v1, (p2 - p0) / (2 * h), rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(a1, (p2 - 2 * p1 + p0) / h**2, rtol=1e-4, atol=1e-4)
        assert w1 == pytest.approx((y2 - y0) / (2 * h), rel=1e-6)
        assert al1 == pytest.approx((y2 - 2 * y1 + y0) / h**2, rel=1e-4, abs=1e-4)


def test_the_body_heading_is_the_circular_mean_of_the_feet_yaws():
    """The pelvis and torso hold atan2(sum sin, sum cos) of the feet's yaws: across +-pi it is pi, not 0; the swing
    foot counts with its reference yaw."""
    gait, _ = _gait()
    assert abs(abs(gait.heading_rad(np.array([math.pi - 0.1, -math.pi + 0.1]))) - math.pi) < 1e-12
    assert gait.heading_rad(np.array([0.2, 0.4])) == pytest.approx(0.3)
    gait.reference = (1, None, None, None, 0.6, 0.0, 0.0)
    assert gait.heading_rad(np.array([0.2, 0.4])) == pytest.approx(0.4)


def test_reach_limit_is_the_law_of_cosines():
    """Thigh a, shank b, standing hip-ankle distance d: s = 2 sqrt(a^2 + b^2 + 2 a b cos(bend) - d^2); a leg that
    stands with exactly the least bend reaches nothing."""
    a, b = 0.3, 0.3
    L = math.sqrt(a * a + b * b + 2 * a * b * math.cos(MIN_KNEE_BEND_RAD))
    assert reach_limit_m({"thigh_m": a, "shank_m": b, "standing_m": L}) == pytest.approx(0.0, abs=1e-7)
    d = 0.55
    assert reach_limit_m({"thigh_m": a, "shank_m": b, "standing_m": d}) == pytest.approx(2 * math.sqrt(L * L - d * d))


# -- the gait's landing logic on synthetic measurements ---------------------------------------------------------


def _gait(n_steps: int = 1):
    plan = _build("g1_walk.toml", "plant.engine=\"lipm\"", f"reference.n_steps={n_steps}").reference.plan
    return G.Gait(plan, 0.035, 0.04), plan


def _drive(gait, times, force_of_t):
    pos = np.array([[-0.035, 0.1185, 0.035], [-0.035, -0.1185, 0.035]])
    soles = pos[:, :2] + [0.035, 0.0]
    refs = []
    for t in times:
        f = np.array(force_of_t(t))
        gait.update(t, f, pos, np.zeros(2), f > 100.0, soles)  # "held" once it carries weight
        refs.append(gait.reference)
    return refs


def test_a_late_foot_is_lowered_and_counted():
    """No contact force at the planned touchdown: the reference keeps going down at LOWER_SPEED_MPS, the landing
    counts as late once LATE_TOLERANCE_S has passed, and the foot is in stance once it carries weight."""
    gait, plan = _gait()
    sw = gait.swings[0]
    touch = sw.end_s + 0.05
    times = np.arange(0.0, touch + 0.01, 0.001)
    refs = _drive(gait, times, lambda t: (300.0, 0.0 if sw.start_s <= t < touch else 300.0))
    k = int(np.searchsorted(times, sw.end_s + 0.03))
    assert refs[k][0] == 1  # the right foot (first_swing = 'right') still has its reference
    assert refs[k][1][2] == pytest.approx(0.035 - G.LOWER_SPEED_MPS * (times[k] - sw.end_s), abs=1e-9)
    assert gait.late_landings == 1 and gait.early_landings == 0
    assert gait.mode == [G.STANCE, G.STANCE] and len(gait.landings) == 1


def test_an_early_contact_ends_the_swing_and_is_counted():
    """A contact force in the descending half, 0.1 s before the planned touchdown: the foot lands (contact forces
    allowed again) and the landing counts as early."""
    gait, plan = _gait()
    sw = gait.swings[0]
    touch = sw.end_s - 0.1
    times = np.arange(0.0, touch + 0.005, 0.001)
    _drive(gait, times, lambda t: (300.0, 0.0 if sw.start_s <= t < touch else 300.0))
    assert gait.early_landings == 1 and gait.late_landings == 0
    assert gait.enabled.all() and gait.mode[1] == G.STANCE


def test_the_next_lift_off_waits_for_a_late_landing():
    """The right foot lands 0.3 s late, beyond the 0.2 s double support: the left foot lifts off only once the
    right one stands (never both feet in the air), the delay is counted, and its swing keeps the planned
    touchdown."""
    gait, plan = _gait(2)
    first, second = gait.swings
    touch = first.end_s + 0.3
    times = np.arange(0.0, touch + 0.05, 0.001)

    def forces(t):
        right = 0.0 if first.start_s <= t < touch else 300.0
        left = 0.0 if t >= touch + 0.002 else 300.0  # the left foot unloads once it may lift
        return (left, right)

    _drive(gait, times, forces)
    assert gait.late_landings == 1 and gait.delayed_liftoffs == 1
    assert gait.mode[0] == G.SWING and gait.mode[1] == G.STANCE
    prof = gait._active[0][1]
    assert prof.start_s > touch - 1e-9 and prof.start_s + prof.duration_s == pytest.approx(second.end_s)


# -- the G1 walks two steps -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_steps():
    run = _build("g1_walk.toml", *SHORT)
    log, metrics = run.simulate()
    return run, log, metrics


def test_two_steps_are_walked_without_a_fall(two_steps):
    run, log, m = two_steps
    assert not m["fell"] and m["faults"]["wbc_qp_failures"] == 0
    w = m["walking"]
    assert w["steps_planned"] == w["steps_landed"] == 2


def test_the_swing_foot_carries_no_force_and_the_stance_foot_is_held(two_steps):
    """In each single support (away from its ends, where the soft contact unloads and loads), MuJoCo's normal
    force on the swing foot is zero (it is off the floor: its QP forces are fixed at zero), and the stance foot
    is held by the QP and carries the robot's weight."""
    run, log, _ = two_steps
    t = log["time_s"]
    force = np.column_stack([log["foot_force_left_N"], log["foot_force_right_N"]])  # columns: left, right
    held = np.column_stack([log["foot_held_left"], log["foot_held_right"]])
    weight = run.plant.params.weight_N
    for ph in run.reference.plan.phases:
        if ph.kind != "single":
            continue
        inside = (t > ph.start_s + 0.03) & (t < ph.end_s - 0.03)
        stance = 0 if ph.stance.side == "left" else 1
        assert inside.sum() > 500
        assert np.all(force[inside, 1 - stance] == 0.0)
        assert np.all(held[inside, stance] == 1.0) and np.all(held[inside, 1 - stance] == 0.0)
        # the stance foot carries the weight, within what the CoM's vertical acceleration changes (10 %)
        assert np.all(np.abs(force[inside, stance] - weight) < 0.1 * weight)


def test_landings_are_on_the_plan_and_the_stance_feet_do_not_slip(two_steps):
    """Targets: every landing within 5 mm of its planned ankle position, every stance's sole within 1 mm."""
    w = two_steps[2]["walking"]
    assert len(w["landing_error_per_step_m"]) == 2 and w["landing_error_max_m"] < 5e-3
    assert len(w["slip_per_stance_m"]) == 4 and w["slip_max_m"] < 1e-3
    assert w["early_landings"] == 0


def test_the_plan_starts_where_the_robot_stands(two_steps):
    """The plan's two standing feet are the robot's (ankles = the foot frames of the standing posture), so the
    support polygon at time 0 is the posture's hull of the contact points."""
    import mujoco

    run = two_steps[0]
    plant = run.plant
    model = plant.nominal.model
    data = mujoco.MjData(model)
    data.qpos[:] = plant.posture.qpos
    mujoco.mj_kinematics(model, data)
    feet = {f.side: np.array(f.position_m) for f in run.reference.plan.footsteps[:2]}
    for side, b in zip(("left", "right"), plant.nominal.foot_bodies):
        np.testing.assert_allclose(feet[side], data.xpos[b][:2], atol=1e-12)
    np.testing.assert_allclose(np.sort(run.support.polygon_at(0.0).vertices_m, axis=0),
                               np.sort(plant.posture.support.vertices_m, axis=0), atol=1e-9)


def test_the_lipm_engine_walks_the_same_plan(two_steps):
    """--set plant.engine=lipm: the same footsteps and support polygons, and the run completes."""
    run_g1 = two_steps[0]
    run = _build("g1_walk.toml", *SHORT, "plant.engine=\"lipm\"")
    assert isinstance(run.support, WalkingSchedule)
    a, b = run.reference.plan.footsteps, run_g1.reference.plan.footsteps
    assert [(f.position_m, f.yaw_rad, f.side) for f in a] == [(f.position_m, f.yaw_rad, f.side) for f in b]
    _, m = run.simulate()
    assert m["engine"] == "lipm" and not m["fell"]
    # the G1's FRI error beside the exact LIPM's on the same plan: the full 12-step walks measure 2.1-2.4x
    # (docs/humanoid.md, "Walking"; target 3x), these two steps 2.95x (measured); both axes' norm, as
    # benchmarks/humanoid_walk.py and the bench report
    assert 1.0 < fri_rms_m(two_steps[2]) / fri_rms_m(m) < 4.0


# -- bad input --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("override, key, words", [
    ("reference.step_length_m=0.45", "reference.step_length_m", "reach"),
    ("reference.single_support_s=0.02", "reference.single_support_s", "speed limits"),
    ("reference.step_width_m=0.2", "reference.step_width_m", "standing foot spacing"),
    ("humanoid.step_height_m=0.18", "humanoid.step_height_m", "at most"),
    ("humanoid.step_height_m=0.0", "humanoid.step_height_m", ""),
    ("reference.feet=\"nao\";reference.step_length_m=0.04;reference.step_width_m=0.1", "reference.feet", "humanoid"),
])
def test_bad_walks_are_refused_before_running(override, key, words):
    with pytest.raises(ConfigError) as err:
        _build("g1_walk.toml", *override.split(";"))
    assert err.value.name == key and words in str(err.value) and "\n" not in str(err.value)


def test_a_step_too_long_exits_2_with_one_line(tmp_path):
    """The CLI: exit code 2 and one line naming the key and the legs' limit."""
    proc = subprocess.run([sys.executable, "-m", "fri_mpc.cli", "run", str(CONFIGS / "g1_walk.toml"), "--set",
                           "reference.step_length_m=0.45", "--out", str(tmp_path), "--quiet"],
                          capture_output=True, text=True, timeout=120)
    err = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(err) == 1 and "reference.step_length_m" in err[0] and "m" in err[0], proc.stderr
