"""The humanoid plant under its whole-body QP: standing, pushed, constraints of every QP."""

from __future__ import annotations

import numpy as np
import pytest

from fri_mpc.config.settings import HumanoidSettings
from fri_mpc.disturbance import Disturbance, Push
from fri_mpc.errors import ConfigError
from fri_mpc.plants.humanoid import HumanoidPlant

from .conftest import dcm_drive

T = 0.001


def test_stands_two_seconds_with_tiny_drift():
    """Under zero disturbance the CoM stays put (< 0.1 mm over 2 s) and the soles stay flat (< 1e-4 rad)."""
    plant = HumanoidPlant(HumanoidSettings(settle_s=0.2), Disturbance(), T)
    x0 = plant.state().com_m.copy()
    outs = dcm_drive(plant, 2000)
    assert len(outs) == 2000 and plant.fall_reason() is None
    assert np.linalg.norm(plant.state().com_m - x0) < 1e-4
    assert max(o.extra["foot_tilt_rad"] for o in outs) < 1e-4
    # standing still, the LIPM is exact: xdd = w2 (x - p) to within 1e-3 m/s^2
    assert plant.residual_figures()["max_mps2"] < 1e-3
    assert plant.report()["faults"]["wbc_qp_failures"] == 0


def test_every_qp_satisfies_its_constraints_under_a_push():
    """Through a 0.1 s 80 N pelvis push: normal forces >= 0, friction, torque limits, dynamics, held feet."""
    push = Push.from_force(80.0, 0.0, 0.05, 0.1, 33.34)
    plant = HumanoidPlant(HumanoidSettings(settle_s=0.2), Disturbance(pushes=(push,)), T)
    worst: dict[str, float] = {}

    def check(k, out):
        for name, v in plant.qp.violations().items():
            worst[name] = max(worst.get(name, 0.0), v)

    outs = dcm_drive(plant, 600, check)
    assert len(outs) == 600 and plant.fall_reason() is None
    assert worst["normal_force_N"] <= 1e-6 and worst["friction_N"] <= 1e-6
    assert worst["torque_limit_Nm"] <= 1e-6
    # the equalities hold to DAQP's / LAPACK's precision relative to forces of ~300 N
    assert worst["dynamics_residual"] < 1e-6 and worst["held_foot_residual"] < 1e-6
    # every solution path was exercised: the push drives the CoP to the soles' edge, where beta >= 0 binds;
    # DAQP finds the active set, the KKT system holding it answers most of the binding steps after
    qp = plant.qp
    assert qp.kkt_solves > 0 and qp.daqp_solves > 0 and qp.failures == 0
    assert qp.kkt_active_solves > qp.daqp_solves
    assert plant.report()["wbc"]["kkt_active_set_solves"] == qp.kkt_active_solves
    # the push pitches the body: the LIPM residual is no longer negligible (the prototype: ~0.25 m/s^2 RMS)
    res = plant.residual_figures()
    assert 0.01 < res["rms_mps2"] < 2.0


def test_push_on_a_missing_body_is_refused():
    with pytest.raises(ConfigError) as err:
        HumanoidPlant(HumanoidSettings(push_body="no_such_body"), Disturbance(), T)
    assert err.value.name == "humanoid.push_body"


def test_payload_is_not_in_the_measured_com():
    """A 3 kg payload 10 cm ahead of the torso moves the true CoM but not the controllers' measurement."""
    s = HumanoidSettings(payload_kg=3.0, payload_offset_m=(0.1, 0.0, 0.0), settle_s=0.0)
    plant = HumanoidPlant(s, Disturbance(), T)
    d = plant.data
    import mujoco

    mujoco.mj_subtreeVel(plant.robot.model, d)
    true_com = d.subtree_com[plant.robot.root_body][:2]
    measured = plant.state().com_m
    # the true CoM sits 3 / (33.34 + 3) of the payload's lever ahead of the measured one
    payload = d.xipos[plant.robot.payload_body][:2]
    expected = (33.34114202 * measured + 3.0 * payload) / (33.34114202 + 3.0)
    np.testing.assert_allclose(true_com, expected, atol=1e-9)
    assert true_com[0] - measured[0] > 0.005


def test_a_failed_qp_keeps_the_last_torques_and_is_counted(monkeypatch):
    """When neither the KKT answer nor DAQP is usable, the motors keep the last torques; the failure is counted."""
    plant = HumanoidPlant(HumanoidSettings(settle_s=0.0), Disturbance(), T)
    qp = plant.qp
    qp.update(plant.data, np.zeros(2))
    tau = qp.solve().copy()
    monkeypatch.setattr(qp, "_solve_kkt", lambda: False)
    monkeypatch.setattr(qp, "_solve_daqp", lambda: False)
    np.testing.assert_array_equal(qp.solve(), tau)
    assert qp.failures == 1
    assert plant.report()["faults"]["wbc_qp_failures"] == 1


def test_a_push_far_beyond_the_bound_is_a_named_fall():
    """A 0.1 s, 600 N forward push (4.6x the hull's LIPM bound of ~130 N) topples the robot: the fall is named."""
    push = Push.from_force(600.0, 0.0, 0.02, 0.1, 33.34)
    plant = HumanoidPlant(HumanoidSettings(settle_s=0.0), Disturbance(pushes=(push,)), T)
    outs = dcm_drive(plant, 1500)
    reason = plant.fall_reason()
    assert len(outs) < 1500 and reason is not None
    assert reason.startswith(("pelvis height", "foot tilt"))
