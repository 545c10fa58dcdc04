"""How the MuJoCo plant steps MuJoCo: its shortcuts leave the physics what plain ``mj_step`` makes of the model.

The plant splits each physics step at the control input (``mj_step1`` ends a
period, ``mj_step2`` starts the next once the torque is set), reads the CoM
velocity from a sensor of that pass, switches off the pipeline stages its
model has nothing for (:data:`fri_mpc.plants.mujoco_model.MODEL_LACKS`) and settles
the foot before time 0. Each check here takes an independent route through
MuJoCo's own API on the same generated model.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fri_mpc.config import PlantSettings
from fri_mpc.config.settings import MujocoSettings
from fri_mpc.disturbance import Disturbance
from fri_mpc.model import LIPMParameters
from fri_mpc.plants.mujoco import MujocoPlant
from fri_mpc.support import nao_double_support, nao_sole

PARAMS = LIPMParameters.from_settings(PlantSettings())
SETTINGS = MujocoSettings()
PERIOD_S = 0.001
KP, KD = 1600.0, 80.0  # the PD of tests/plants/test_mujoco_plant.py (double pole at -40 rad/s)


def _law(com_m, velocity_mps, ref_m):
    return (-PARAMS.omega2 * com_m + KP * (ref_m - com_m) - KD * velocity_mps) / PARAMS.torque_gain


def _copy_state(plant):
    """A fresh MjData of the plant's model holding the plant's state (warm start included)."""
    d = mujoco.MjData(plant.model)
    src = plant.data
    d.qpos[:], d.qvel[:], d.qacc_warmstart[:], d.time = src.qpos, src.qvel, src.qacc_warmstart, src.time
    return d


def test_split_stepping_is_plain_mj_step():
    """advance() = set ctrl and the force m d(t) at each physics step's middle, then mj_step, n times.

    Run side by side for 0.5 s under the paper disturbance; the only difference allowed is the
    rounding of the disturbance's sample times (the plant evaluates them in blocks), hence the
    1e-12 tolerance. The plant's CoM velocity (a framelinvel sensor of the mj_step1 pass) must
    equal mj_objectVelocity on the plain route's fresh kinematics.
    """
    dist = Disturbance.paper(1.0)
    plant = MujocoPlant(PARAMS, nao_double_support(), dist, PERIOD_S, SETTINGS)
    x0 = np.array([0.01, -0.005])
    plant.reset(x0, np.array([0.02, 0.01]))
    m, d = plant.model, _copy_state(plant)
    n_sub = round(PERIOD_S / SETTINGS.timestep_s)
    com = m.body("com").id
    vel6 = np.zeros(6)
    for k in range(500):
        st = plant.state()
        u = _law(st.com_m, st.com_velocity_mps, x0)
        plant.advance(k * PERIOD_S, u)
        d.ctrl[:2] = u
        for j in range(n_sub):
            d.xfrc_applied[com, :2] = PARAMS.mass_kg * dist.value(k * PERIOD_S + (j + 0.5) * SETTINGS.timestep_s)
            mujoco.mj_step(m, d)
    np.testing.assert_allclose(plant.data.qpos, d.qpos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plant.data.qvel, d.qvel, rtol=0, atol=1e-12)
    mujoco.mj_forward(m, d)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, com, vel6, 0)
    st = plant.state()
    np.testing.assert_allclose(st.com_m, d.xpos[com][:2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(st.com_velocity_mps, vel6[3:5], rtol=0, atol=1e-12)


def test_switched_off_stages_leave_the_trajectory_bit_identical():
    """The model with MuJoCo's full pipeline (every disable flag cleared) steps to the same bits.

    1 s from the same state under the same inputs, including a push that tips the foot onto an
    edge (contacts coming and going), so the switched-off stages would show if they mattered.
    """
    plant = MujocoPlant(PARAMS, nao_sole(), Disturbance(), PERIOD_S, SETTINGS)
    assert plant.model.opt.disableflags != 0
    full = mujoco.MjModel.from_xml_string(plant.xml)
    full.opt.disableflags = 0
    a, b = _copy_state(plant), mujoco.MjData(full)
    b.qpos[:], b.qvel[:], b.qacc_warmstart[:] = a.qpos, a.qvel, a.qacc_warmstart
    rng = np.random.default_rng(1)
    for k in range(4000):
        u = 0.2 * rng.standard_normal(2) + (np.array([-0.6, 0.0]) if k > 2000 else 0.0)  # toe-ward CoP
        for dd in (a, b):
            dd.ctrl[:2] = u
        mujoco.mj_step(plant.model, a)
        mujoco.mj_step(full, b)
    assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.qvel, b.qvel)
    assert a.ncon == b.ncon


def test_reset_leaves_the_foot_settled():
    """After reset the foot is at its rest tilt: holding the static load longer does not change it.

    CoM 20 mm ahead of the ankle, torque -m g x (the load straight below the CoM, as in the
    settling phase). The tilt after reset and 0.3 s later must agree to 1 % of the rest tilt
    (an unsettled foot was measured 60 % off at 25 contact time constants of settling).
    """
    plant = MujocoPlant(PARAMS, nao_sole(), Disturbance(), PERIOD_S, SETTINGS)
    com = np.array([0.02, 0.0])
    plant.reset(com, np.zeros(2))
    tilt0 = plant.foot_tilt_rad()
    for k in range(300):
        plant.advance(k * PERIOD_S, -PARAMS.weight_N * plant.state().com_m)
    tilt1 = plant.foot_tilt_rad()
    assert 0.0 < tilt1 < math.radians(0.05)  # the soft contact tilts the foot, well under 0.5 deg
    assert abs(tilt0 - tilt1) < 0.01 * tilt1, (tilt0, tilt1)


@pytest.mark.parametrize("noslip_iterations", [2, 0])  # with two no-slip passes, and without (the default)
def test_the_sole_does_not_creep_under_a_sustained_push(noslip_iterations):
    """A held push d = (1, 0.5) m/s^2: 5.6 N tangential on the sole against mu (m + m_f) g = 50 N.

    Coulomb friction sticks (|F_t| < mu F_n), so the foot must not slide. MuJoCo's soft friction
    creeps at a rate proportional to the tangential force over ``impratio`` (without its no-slip
    pass: 141 um/s at impratio 1, measured); the requirement is that over a 10 s run the creep stays
    below the ~5 um the settled contact already moves the ankle (sink and tilt, the flat-foot test),
    i.e. under 0.5 um/s: under 1 um between t = 1 s and 3 s, with and without the no-slip pass.
    """
    settings = MujocoSettings(noslip_iterations=noslip_iterations)
    push = Disturbance(constant_mps2=(1.0, 0.5))
    plant = MujocoPlant(PARAMS, nao_sole(), push, PERIOD_S, settings)
    plant.reset(np.zeros(2), np.zeros(2))
    foot = plant.model.body("foot").id
    at = {}
    for k in range(3000):
        st = plant.state()
        plant.advance(k * PERIOD_S, _law(st.com_m, st.com_velocity_mps, np.zeros(2)))
        if k + 1 in (1000, 3000):
            at[k + 1] = plant.data.xpos[foot][:2].copy()
    assert plant.fall_reason() is None
    creep = float(np.linalg.norm(at[3000] - at[1000]))
    assert creep < 1e-6, creep
