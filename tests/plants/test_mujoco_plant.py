"""The MuJoCo plant against the exact LIPM: flat foot, measured CoP, tip onset, bad input.

Each test drives the plant with a law written here (the SFC of paper eq. (11)
with a CoM-error PD, ``u = (u_a + v) / b``), so the checks need the plant
alone. Error poles of the law: double at -40 rad/s (Kp = 1600 1/s^2,
Kd = 80 1/s, paper Table I).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fri_mpc.config import PlantSettings
from fri_mpc.config.settings import MujocoSettings
from fri_mpc.disturbance import Disturbance
from fri_mpc.errors import ParameterError
from fri_mpc.model import LIPMParameters, discretise, ground_cop_from_torque
from fri_mpc.plants.base import Plant
from fri_mpc.plants.mujoco import MujocoPlant
from fri_mpc.plants.mujoco_model import build_model_xml
from fri_mpc.support import SupportPolygon, nao_sole

PARAMS = LIPMParameters.from_settings(PlantSettings())
SETTINGS = MujocoSettings()  # the [mujoco] defaults


def with_ankle(h_m):
    """The NAO of Table I with its ankle h_m above the sole."""
    return dataclasses.replace(PARAMS, ankle_height_m=h_m)
PERIOD_S = 0.001
KP, KD = 1600.0, 80.0
TIP_THRESHOLD_RAD = math.radians(0.5)


def sfc_torque(params, com_m, velocity_mps, ref_m, ref_velocity_mps=0.0):
    """Paper eq. (11) with u_a = -w2 x and a CoM-error PD, in [N m]."""
    v = KP * (ref_m - com_m) + KD * (ref_velocity_mps - velocity_mps)
    return (-params.omega2 * com_m + v) / params.torque_gain


def centroid(vertices_m):
    """Area centroid of a polygon by the shoelace formula (independent of MuJoCo's inertia)."""
    x, y = vertices_m[:, 0], vertices_m[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    return np.array([np.sum((x + xn) * cross), np.sum((y + yn) * cross)]) / (3.0 * np.sum(cross))


def test_is_a_plant_and_rests_flat():
    plant = MujocoPlant(PARAMS, nao_sole(), Disturbance(), PERIOD_S, SETTINGS)
    assert isinstance(plant, Plant) and plant.engine == "mujoco"
    # CoM above the ankle, 31.5 mm behind the sole's centroid: the load is off-centre and the
    # soft contact tilts the foot; the design requirement is "well under" the 0.5 deg threshold
    plant.reset(np.zeros(2), np.zeros(2))
    for k in range(200):
        plant.advance(k * PERIOD_S, np.zeros(2))
    assert plant.foot_tilt_rad() < 0.05 * TIP_THRESHOLD_RAD
    assert plant.fall_reason() is None


@pytest.mark.parametrize("ankle_height_m", [0.0, 0.045])
def test_flat_foot_com_matches_exact_lipm(ankle_height_m):
    """(1) 10 s under the paper's disturbance (amplitude 0.5 m/s^2), CoP well inside the sole.

    With the ankle h_a above the sole the torque form of the LIPM has the
    shorter pendulum ``L = Zc - h_a`` (:mod:`fri_mpc.model`):
    ``xdd = g x / L + u / (m L) + d``; the exact map is built with it.

    Horizontally the plant is the LIPM exactly while the ankle frame stays
    put; the foot's compliance enters only through the ankle moving by s
    (the pendulum term becomes w2 (x - s)) and tilting by theta (second
    order). Both loops share the law, so the difference obeys
    ``e'' + Kd e' + Kp e = w2 s``: |e| <= w2 max|s| / Kp for slow s. The
    bound is computed from the ankle's measured excursion from the origin
    (set by the contact compliance: the settled sink and tilt, h_a times the
    tilt with the ankle up, any slip) plus the midpoint sampling of d in
    the exact map (``|d'| T / Kp``, ``|d'| <= 0.5 m/s^3``).
    """
    dist = Disturbance.paper(0.5)
    plant = MujocoPlant(with_ankle(ankle_height_m), nao_sole(), dist, PERIOD_S, SETTINGS)
    lipm = discretise(with_ankle(ankle_height_m), PERIOD_S, form="torque")  # pendulum of length Zc - h_a
    x0 = np.array([0.02, 0.0])
    plant.reset(x0, np.zeros(2))
    s = np.array([x0, np.zeros(2)])
    err, drift, tilt = [], 0.0, 0.0
    for k in range(10000):
        t = k * PERIOD_S
        st = plant.state()
        plant.advance(t, sfc_torque(PARAMS, st.com_m, st.com_velocity_mps, x0))
        u_l = sfc_torque(PARAMS, s[0], s[1], x0)
        s = lipm.Ad @ s + np.outer(lipm.Bd, u_l) + np.outer(lipm.Ed, dist.value(t + PERIOD_S / 2))
        err.append(plant.state().com_m - s[0])
        drift = max(drift, float(np.max(np.abs(plant.ankle_position_m()[:2]))))  # the LIPM pivots at 0
        tilt = max(tilt, plant.foot_tilt_rad())
    rms = float(np.sqrt(np.mean(np.sum(np.square(err), axis=1))))
    bound = (PARAMS.omega2 * drift + 0.5 * PERIOD_S) / KP  # |d'| <= 0.5 m/s^3
    assert rms < bound, (rms, bound, drift, tilt)
    assert rms < 1e-4  # "well under 1 mm"
    assert tilt < TIP_THRESHOLD_RAD / 10


@pytest.mark.parametrize("ankle_height_m", [0.0, 0.045])
def test_measured_cop_equals_demanded(ankle_height_m):
    """(2) MuJoCo's contact CoP = (m p_d + m_f x_f) / (m + m_f), p_d the ground CoP of the torque.

    p_d from :func:`ground_cop_from_torque` (moment balance of the massless
    foot, ankle h_a above the sole); the foot's own weight m_f g acts at its
    centre x_f (the sole's centroid, uniform density), which gives the
    weighted mean. Tolerance: the issue's 0.5 mm.
    """
    settings = SETTINGS
    dist = Disturbance.paper(0.5)  # the CoP moves by d / w2 = 16 mm: inside the sole
    plant = MujocoPlant(with_ankle(ankle_height_m), nao_sole(), dist, PERIOD_S, settings)
    x_f = centroid(nao_sole().vertices_m)
    m, m_f = PARAMS.mass_kg, settings.foot_mass_kg
    ref = np.array([0.03, 0.005])
    plant.reset(ref, np.zeros(2))
    worst = 0.0
    shift = []
    for k in range(2000):
        st = plant.state()
        u = sfc_torque(PARAMS, st.com_m, st.com_velocity_mps, ref)
        step = plant.advance(k * PERIOD_S, u)
        p_d = ground_cop_from_torque(with_ankle(ankle_height_m), u, st.com_m)
        expected = (m * p_d + m_f * x_f) / (m + m_f)
        worst = max(worst, float(np.max(np.abs(step.extra["cop_measured_m"] - expected))))
        shift.append(np.abs(expected - p_d))
    assert worst < 0.5e-3, worst
    # the corrections are not negligible against the tolerance: the foot-weight shift alone
    # is about m_f |x_f - p_d| / (m + m_f), 0.6 mm on the NAO sole at p_d = 0 (issue 13)
    assert float(np.max(shift)) > 0.3e-3


@pytest.mark.parametrize("ankle_height_m", [0.0, 0.045])
def test_tipping_starts_at_the_edge(ankle_height_m):
    """(3) CoM (hence CoP) ramped slowly through the sole's front edge x = 0.110 m.

    A flat foot can hold the ground CoP up to the edge; with its own weight
    at x_f the demanded CoP may go ``m_f (edge - x_f) / m`` (1.5 mm) beyond
    before the ground CoP reaches the edge. Required: the tilt exceeds
    0.5 deg within 3 mm beyond the edge, never more than 1 mm inside.
    """
    plant = MujocoPlant(with_ankle(ankle_height_m), nao_sole(), Disturbance(), PERIOD_S, SETTINGS)
    edge = 0.110
    rate_mps = 0.005  # slow: 1 mm of ramp per 0.2 s, against the 0.1 s settling of the law
    start = np.array([0.104, 0.0])
    plant.reset(start, np.zeros(2))
    onset_margin = None
    tilt_inside = 0.0
    for k in range(int(0.010 / rate_mps / PERIOD_S)):
        t = k * PERIOD_S
        ref = start + np.array([rate_mps * t, 0.0])
        st = plant.state()
        u = sfc_torque(PARAMS, st.com_m, st.com_velocity_mps, ref, np.array([rate_mps, 0.0]))
        step = plant.advance(t, u)
        margin = float(ground_cop_from_torque(with_ankle(ankle_height_m), u, st.com_m)[0]) - edge
        if margin < -1e-3:
            tilt_inside = max(tilt_inside, step.extra["foot_tilt_rad"])
        if step.extra["foot_tilt_rad"] > TIP_THRESHOLD_RAD:
            onset_margin = margin
            break
    assert onset_margin is not None, "the foot never tipped"
    assert -1e-3 < onset_margin <= 3e-3, onset_margin
    assert tilt_inside < TIP_THRESHOLD_RAD / 5, tilt_inside


def test_joint_torques_are_the_ankle_moment_and_the_leg_force():
    """The actuators realise the LIPM force F on the mass; on the joints that is J^T F.

    Closed forms (module docstring), with c = (x, y, L) the CoM from the
    ankle, r = |c|, pitch angle atan2(x, L): pitch torque u_x; roll torque
    -u_y cos(pitch) - sin(pitch) (x u_y - y u_x) / L; leg force
    m g r / L + (x u_x + y u_y) / (L r). Checked at a pose far off the
    ankle with a torque well inside the sole, to 0.1 % (the leg height
    error of the settled contact is micrometres).
    """
    plant = MujocoPlant(PARAMS, nao_sole(), Disturbance(), PERIOD_S, SETTINGS)
    com = np.array([0.04, -0.02])
    plant.reset(com, np.zeros(2))
    ankle = plant.ankle_position_m()[:2]  # the settled foot sits micrometres off the origin
    u = -PARAMS.weight_N * com + np.array([0.8, -0.5])  # CoP 16 mm and 10 mm from the CoM
    step = plant.advance(0.0, u)
    x, y = com
    L = PARAMS.com_height_m
    r = math.sqrt(x * x + y * y + L * L)
    pitch = math.atan2(x, L)
    expected_roll = -u[1] * math.cos(pitch) - math.sin(pitch) * (x * u[1] - y * u[0]) / L
    expected_leg = PARAMS.weight_N * r / L + (x * u[0] + y * u[1]) / (L * r)
    pitch_t, roll_t = step.extra["ankle_joint_torque_Nm"]
    assert pitch_t == pytest.approx(u[0], rel=1e-3)
    assert roll_t == pytest.approx(expected_roll, rel=1e-3)
    assert step.extra["leg_force_N"] == pytest.approx(expected_leg, rel=1e-3)
    # and the CoM acceleration is the LIPM's w2 x + b u (d = 0) about the ankle's actual place, to 0.1 %
    expected_acc = PARAMS.omega2 * (com - ankle) + PARAMS.torque_gain * u
    assert step.com_acceleration_mps2 == pytest.approx(expected_acc, rel=1e-3)


def test_bad_input_is_refused_naming_the_key():
    def key(exc_info):
        msg = str(exc_info.value)
        assert "\n" not in msg
        return exc_info.value.name

    with pytest.raises(ParameterError) as e:
        MujocoSettings(friction_coefficient=0.0)
    assert key(e) == "mujoco.friction_coefficient"
    with pytest.raises(ParameterError) as e:  # rule: timestep_s <= contact_timeconst_s / 8
        MujocoSettings(timestep_s=0.0005)
    assert key(e) == "mujoco.timestep_s"
    with pytest.raises(ParameterError) as e:
        build_model_xml(PARAMS, nao_sole(), SETTINGS, ankle_height_m=PARAMS.com_height_m)
    assert key(e) == "plant.ankle_height_m"
    with pytest.raises(ParameterError) as e:  # the CoM at or below the ankle
        dataclasses.replace(PARAMS, ankle_height_m=PARAMS.com_height_m)
    assert key(e) == "ankle_height_m"
    non_convex = [[0.0, 0.0], [0.1, 0.0], [0.02, 0.02], [0.1, 0.1], [0.0, 0.1]]
    with pytest.raises(ParameterError) as e:
        build_model_xml(PARAMS, non_convex, SETTINGS)
    assert key(e) == "support.vertices_m"
    with pytest.raises(ParameterError) as e:
        build_model_xml(PARAMS, [[0.0, 0.0], [0.05, 0.0], [0.1, 0.0]], SETTINGS)
    assert key(e) == "support.vertices_m"
    with pytest.raises(ParameterError) as e:
        MujocoPlant(PARAMS, SupportPolygon.unbounded(), Disturbance(), PERIOD_S, SETTINGS)
    assert key(e) == "support.kind"
    with pytest.raises(ParameterError) as e:  # 1.1 ms is not a whole number of 0.25 ms steps
        MujocoPlant(PARAMS, nao_sole(), Disturbance(), 0.0011, SETTINGS)
    assert key(e) == "mujoco.timestep_s"


def test_mujoco_warnings_are_counted_not_written_to_the_working_directory(tmp_path, monkeypatch):
    """A non-finite torque makes MuJoCo warn (it zeroes that control): counted, and no MUJOCO_LOG.TXT.

    MuJoCo's default warning handler appends to MUJOCO_LOG.TXT in the working directory; the
    plant installs its own (counted from MjData.warning, reported under faults). One warning
    per physics step of the period: 4 (1 ms / 0.25 ms).
    """
    monkeypatch.chdir(tmp_path)
    plant = MujocoPlant(PARAMS, nao_sole(), Disturbance(), PERIOD_S, SETTINGS)
    assert plant.report()["faults"]["mujoco_warnings"] == 0
    plant.advance(0.0, np.array([np.nan, 0.0]))
    assert plant.report()["faults"]["mujoco_warnings"] == round(PERIOD_S / SETTINGS.timestep_s)
    assert plant.fall_reason() is None  # the zeroed control leaves the robot standing
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
