"""The closed-loop simulator: plant integration, contact, falls, faults."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from sim_helpers import ConstantTorque, simulate

from fri_mpc.config import PlantSettings, SimulationSettings
from fri_mpc.controllers import ControllerContext
from fri_mpc.disturbance import Disturbance
from fri_mpc.errors import ParameterError
from fri_mpc.model import LIPMParameters, continuous_matrices
from fri_mpc.plants.lipm import period_map
from fri_mpc.reference import PaperReference
from fri_mpc.support import SupportSchedule, nao_sole

NAO = LIPMParameters.from_settings(PlantSettings())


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


# --------------------------------------------------------------------------
# Ankle above the sole (plant.ankle_height_m), LIPM engine
# --------------------------------------------------------------------------


def _ankle_run(com_height_m, ankle_height_m, controller="sfc_ude", contact="ideal", push_N=0.0):
    import fri_mpc

    return fri_mpc.simulate({
        "plant": {"com_height_m": com_height_m, "ankle_height_m": ankle_height_m, "contact": contact,
                  "initial_com_m": [0.01, -0.005]},
        "simulation": {"duration_s": 1.0, "transient_s": 0.0},
        "reference": {"c1_m": [0.0, 0.0], "c2_m": [0.0, 0.0]},
        "disturbance": {"sine_amplitude_mps2": [0.5, 0.5], "push_force_N": push_N, "push_start_s": 0.3,
                        "push_duration_s": 0.3},
        "support": {"kind": "nao_double"},
        "controller": {"name": controller},
    })


def test_torque_form_uses_the_ankle_to_com_pendulum():
    """With h_a > 0 the torque loop (plant, SFC, UDE) is the paper's model of a pendulum Zc - h_a long.

    The plant integrates, the SFC cancels and the estimator predicts with ``g / (Zc - h_a)`` and
    ``1 / (m (Zc - h_a))`` (the torque form, model.py): a run at (Zc, h_a) = (0.32, 0.045) must
    give the same CoM, torque and estimate as one at (0.275, 0) whose reference is 0 too (the
    matrices agree to rounding). Had any of the three used g / Zc, the loops would differ by
    (g / 0.275 - g / 0.32) x = 5 1/s^2 times x, micrometres after 1 s. What differs is the
    ground CoP: it obeys the CoP form ``xdd = (g / Zc) (x - p) + d`` at the true Zc.
    """
    a = _ankle_run(0.32, 0.045)
    b = _ankle_run(0.275, 0.0)
    for name in ("com_m", "torque_demanded_Nm", "disturbance_estimate_mps2"):
        np.testing.assert_allclose(a.raw_log[name], b.raw_log[name], rtol=1e-9, atol=1e-12)
    s = a.raw_log.signals
    w2 = 9.81 / 0.32
    p_from_motion = s["com_m"] - (s["com_acceleration_mps2"] - s["disturbance_mps2"]) / w2
    np.testing.assert_allclose(s["cop_demanded_m"], p_from_motion, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s["cop_applied_m"], p_from_motion, rtol=0, atol=1e-12)
    # eq.-(7) FRI is still -d / w2 with the ground CoP in it
    np.testing.assert_allclose(s["fri_eq7_m"], -s["disturbance_mps2"] / w2, rtol=0, atol=1e-12)
    # and the ground CoP is not -u / (m g): the difference is h_a (xdd - d) / g, here up to ~0.1 mm
    gap = np.max(np.abs(s["cop_demanded_m"] + s["torque_demanded_Nm"] / (5.18 * 9.81)))
    assert gap > 1e-5


def test_rigid_foot_with_the_ankle_up_keeps_the_ground_cop_on_the_sole():
    """rigid_foot projects the ground CoP (not -u / (m g)): what acts stays on the sole, and obeys the CoP form.

    A 25 N push (beyond the sole's reach for the plain SFC, whose demand leaves the polygon)
    on the double-support hull; at every sample the applied ground CoP is inside the polygon
    (to rounding) and ``xdd = (g / Zc)(x - p_applied) + d``.
    """
    from fri_mpc.support import nao_double_support

    r = _ankle_run(0.32, 0.045, controller="sfc", contact="rigid_foot", push_N=25.0)
    s = r.raw_log.signals
    poly = nao_double_support(0.10)
    assert np.max(s["cop_outside_m"]) > 1e-3  # the demand left the sole: the projection acted
    assert np.max(poly.distance_outside(s["cop_applied_m"])) < 1e-12
    w2 = 9.81 / 0.32
    np.testing.assert_allclose(s["com_acceleration_mps2"], w2 * (s["com_m"] - s["cop_applied_m"]) + s["disturbance_mps2"],
                               rtol=0, atol=1e-9)
