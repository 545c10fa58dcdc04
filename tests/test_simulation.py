"""The closed-loop simulator: plant integration, contact, falls, faults."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fri_mpc.config import PlantSettings, SimulationSettings
from fri_mpc.controllers import Controller, ControllerContext, Measurement
from fri_mpc.disturbance import Disturbance
from fri_mpc.errors import ParameterError
from fri_mpc.model import LIPMParameters, continuous_matrices
from fri_mpc.plants.lipm import period_map
from fri_mpc.reference import PaperReference
from fri_mpc.support import SupportSchedule, nao_sole
from sim_helpers import simulate

NAO = LIPMParameters()


class ConstantTorque(Controller):
    """Test controller: a fixed torque, optionally NaN every k-th step."""

    def __init__(self, ctx, torque, nan_every=0):
        super().__init__(ctx)
        self.torque = np.asarray(torque, float)
        self.nan_every = nan_every
        self.k = 0

    def _reset(self, m):
        self.k = 0

    def _control(self, m, dhat):
        self.k += 1
        if self.nan_every and self.k % self.nan_every == 0:
            return np.full(2, np.nan)
        return self.torque


def _ctx():
    return ControllerContext(NAO, PaperReference(NAO), SupportSchedule(nao_sole("left")), 1e-3, None, None)


def test_plant_matches_an_independent_integrator(run_config):
    """Logged states equal solve_ivp (rtol 1e-11) driven by the logged held torque and the true d(t)."""
    _, log, _ = run_config("paper.toml", "simulation.duration_s=1.0")
    A, B, E = continuous_matrices(NAO)
    dist = Disturbance.paper()
    t, u = log["time_s"], log["torque_applied_Nm"]
    for axis in range(2):
        s = np.array([log["com_m"][0, axis], log["com_velocity_mps"][0, axis]])
        errs = []
        for k in range(len(t) - 1):
            f = lambda tt, ss: A @ ss + B * u[k, axis] + E * dist.value(tt)[axis]  # noqa: E731
            s = solve_ivp(f, (t[k], t[k + 1]), s, rtol=1e-11, atol=1e-14, method="DOP853").y[:, -1]
            errs.append(abs(s[0] - log["com_m"][k + 1, axis]))
            s = np.array([log["com_m"][k + 1, axis], log["com_velocity_mps"][k + 1, axis]])
        assert max(errs) < 1e-12  # Simpson's error per period: h^4 |d''''| ~ 1e-16


def test_period_map_equals_stepping_at_the_plant_step():
    """Composing the M = T/h plant steps once equals M exact-ZOH + Simpson steps done one by one."""
    from scipy.linalg import expm

    A, B, E = continuous_matrices(NAO)
    h, M = 1e-4, 10
    aug = np.zeros((3, 3))
    aug[:2, :2], aug[:2, 2] = A, B
    F = expm(aug * h)
    Ph, Gh, Ph2 = F[:2, :2], F[:2, 2], expm(A * h / 2)
    dist = Disturbance.paper()
    t0 = 0.3
    s = np.array([0.01, 0.02])
    for n in range(M):
        tn = t0 + n * h
        dv = [dist.value(tn + j * h / 2)[0] for j in range(3)]
        s = Ph @ s + Gh * 1.0 + h / 6 * (Ph @ E * dv[0] + 4 * Ph2 @ E * dv[1] + E * dv[2])
    Phi, Gamma, W = period_map(NAO, h, M)
    d_half = dist.value(t0 + np.arange(2 * M + 1) * h / 2)[:, 0]  # d_x at every half plant step
    composed = Phi @ [0.01, 0.02] + Gamma * 1.0 + d_half @ W
    np.testing.assert_allclose(composed, s, rtol=1e-13, atol=1e-17)


def test_rigid_foot_applies_the_projected_cop():
    """rigid_foot: the applied CoP is the demanded one projected on the sole; inside, identical to ideal."""
    outside_torque = [-5.18 * 9.81 * 0.2, 0.0]  # demands p_x = 0.2 m, beyond the toe at 0.110 m
    log = simulate(ConstantTorque(_ctx(), outside_torque), duration_s=0.05, contact="rigid_foot")
    np.testing.assert_allclose(log["cop_demanded_m"][:, 0], 0.2)
    np.testing.assert_allclose(log["cop_applied_m"][:, 0], 0.110, atol=1e-15)
    np.testing.assert_allclose(log["cop_outside_m"], 0.09, atol=1e-12)
    inside = [-5.18 * 9.81 * 0.05, 0.0]
    logs = [simulate(ConstantTorque(_ctx(), inside), duration_s=0.05, contact=c) for c in ("ideal", "rigid_foot")]
    np.testing.assert_array_equal(logs[0]["com_m"], logs[1]["com_m"])


def test_rigid_foot_projects_onto_a_rotated_sole():
    """A sole yawed by 30 deg: a demand 5 cm beyond its toe along the foot axis lands on the toe edge."""
    import math

    yaw = math.radians(30)
    sole = nao_sole("left").transformed((0.0, 0.0), yaw)
    axis = np.array([math.cos(yaw), math.sin(yaw)])
    demand = 0.160 * axis  # toe at 0.110 m along the axis
    torque = -5.18 * 9.81 * demand
    log = simulate(ConstantTorque(_ctx(), torque), duration_s=0.01, contact="rigid_foot", support=SupportSchedule(sole))
    np.testing.assert_allclose(log["cop_applied_m"], np.tile(0.110 * axis, (log.n, 1)), atol=1e-12)
    np.testing.assert_allclose(log["cop_outside_m"], 0.05, atol=1e-12)


def test_fall_is_detected_when_the_dcm_leaves_the_polygon():
    """Zero torque from rest at x0 = 0.05 m: xi = x0 e^{w t} is 0.10 m beyond the toe (0.110 m) at t = ln(4.2) / w."""
    log = simulate(ConstantTorque(_ctx(), [0.0, 0.0]), duration_s=3.0, initial_com_m=(0.05, 0.0), transient_s=0.5)
    assert log.fell
    t_fall = np.log((0.110 + 0.10) / 0.05) / NAO.omega  # DCM = x0 e^{w t} when starting at rest
    assert log.fall_time_s == pytest.approx(t_fall, abs=1.5e-3)
    assert log["time_s"][-1] == pytest.approx(log.fall_time_s)


def test_nonfinite_commands_are_replaced_and_counted():
    """A NaN torque never reaches the plant: zero torque is applied and the event counted."""
    log = simulate(ConstantTorque(_ctx(), [0.1, 0.1], nan_every=10), duration_s=0.1)
    assert log.controller_report["faults"]["nonfinite_commands"] == 10  # steps 10, 20, ..., 100 of 101
    assert np.all(np.isfinite(log["com_m"]))


def test_nan_measurement_holds_the_last_command():
    """A sensor drop-out (NaN) makes the controller hold its last command and count it."""
    ctrl = ConstantTorque(_ctx(), [1.0, 2.0])
    ctrl.reset(Measurement(0.0, np.zeros(2), np.zeros(2)))
    first = ctrl.step(Measurement(0.0, np.zeros(2), np.zeros(2)))
    held = ctrl.step(Measurement(0.001, np.array([np.nan, 0.0]), np.zeros(2)))
    assert held is first and ctrl.bad_measurement_steps == 1 and ctrl.k == 1


@pytest.mark.parametrize(
    "cls,kw,key",
    [
        (SimulationSettings, {"control_period_s": 1.5e-4}, "simulation.control_period_s"),
        (SimulationSettings, {"transient_s": 20.0}, "simulation.transient_s"),
        (PlantSettings, {"contact": "sticky"}, "plant.contact"),
        (SimulationSettings, {"duration_s": -1.0}, "simulation.duration_s"),
    ],
)
def test_settings_are_validated(cls, kw, key):
    """Impossible timing or an unknown contact model is refused from Python too, naming section.key."""
    with pytest.raises(ParameterError) as info:
        cls(**kw)
    assert str(info.value).startswith(f"{key} = ")
