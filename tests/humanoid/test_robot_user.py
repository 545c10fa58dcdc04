"""A user's own humanoid through [humanoid]: sole points given in the foot frames, joint angles given by name."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.config.settings import HumanoidSettings
from fri_mpc.errors import ConfigError
from fri_mpc.humanoid.posture import contact_points_world, standing_posture
from fri_mpc.humanoid.robot import SOLE_SPHERE_RADIUS_M
from fri_mpc.plants.humanoid import HumanoidPlant, robot_from_settings


def _as_setting(points) -> list:
    return [[[float(c) for c in p] for p in foot] for foot in points]


def test_sole_points_equal_to_the_derived_ones_give_the_same_posture(g1):
    """Identity: the sole points given equal to the ones derived from the G1's collision spheres give the same
    contact points, the same standing qpos, CoM and support hull (the posture depends on the points alone)."""
    given = robot_from_settings(HumanoidSettings(sole_points_m=_as_setting(g1.contact_points_m)))
    np.testing.assert_allclose(given.contact_points_m, g1.contact_points_m, atol=1e-15)
    a, b = standing_posture(g1, 0.6), standing_posture(given, 0.6)
    np.testing.assert_allclose(b.qpos, a.qpos, atol=1e-12)
    np.testing.assert_allclose(b.com_m, a.com_m, atol=1e-12)
    np.testing.assert_allclose(b.support.vertices_m, a.support.vertices_m, atol=1e-12)
    # the spheres added for the given points are the colliding ones: their bottoms are the points, in the world
    m = given.model
    spheres = [g for g in range(m.ngeom) if m.geom_contype[g] and m.geom_bodyid[g] in given.foot_bodies]
    assert len(spheres) == g1.contact_points_m.shape[0] * g1.contact_points_m.shape[1]
    assert all(m.geom_size[g][0] == SOLE_SPHERE_RADIUS_M for g in spheres)
    d = mujoco.MjData(m)
    d.qpos[:] = b.qpos
    mujoco.mj_kinematics(m, d)
    bottoms = np.array([d.geom_xpos[g] - [0.0, 0.0, SOLE_SPHERE_RADIUS_M] for g in spheres])
    np.testing.assert_allclose(np.sort(bottoms.reshape(-1), axis=0),
                               np.sort(contact_points_world(given, d).reshape(-1), axis=0), atol=1e-9)


def test_smaller_soles_give_their_own_hull(g1):
    """Sole points moved 2 cm inwards from the heel and toe shrink the hull the controllers see by 2 cm at each end
    in x (the posture centres the points at the origin: +-(0.085 - 0.02) m)."""
    pts = g1.contact_points_m.copy()
    x = pts[..., 0]
    mid = 0.5 * (x.max() + x.min())
    pts[..., 0] = np.where(x > mid, x - 0.02, x + 0.02)
    robot = robot_from_settings(HumanoidSettings(sole_points_m=_as_setting(pts)))
    v = standing_posture(robot, 0.6).support.vertices_m
    assert v[:, 0].max() == pytest.approx(0.065, abs=1e-6) and v[:, 0].min() == pytest.approx(-0.065, abs=1e-6)


def test_an_unknown_joint_name_is_refused_naming_the_key_the_name_and_the_valid_names():
    """A joint angle for a joint the robot does not have: refused before any run, one line, the valid names listed."""
    with pytest.raises(ConfigError) as err:
        build_run(load_config("g1_stand", ["humanoid.joint_angles_rad={left_knee=0.5}"]))
    e = err.value
    assert e.name == "humanoid.joint_angles_rad" and e.value == "left_knee"
    assert "left_knee_joint" in str(e) and "right_elbow_joint" in str(e) and "\n" not in str(e)


def test_joint_angles_by_name_set_the_posture(g1):
    """A named joint's angle is the one the standing posture holds (the elbows do not take part in the CoM solve)."""
    from fri_mpc.config.settings import HumanoidSettings as HS
    from fri_mpc.disturbance import Disturbance

    plant = HumanoidPlant(HS(joint_angles_rad={"left_elbow_joint": 0.9}), Disturbance(), 0.001)
    m = plant.nominal.model
    assert plant.posture.qpos[m.jnt_qposadr[m.joint("left_elbow_joint").id]] == 0.9


@pytest.mark.parametrize("value, words", [
    ("[[[0,0,0],[0.1,0,0]],[[0,0,0],[0.1,0,0]]]", "at least 3 points"),
    ("[[[0,0,0],[0.1,0,0],[0,0.05,0]],[[0,0,0],[0.1,0,0],[0,0.05,0],[0.1,0.05,0]]]", "the same count"),
    ("[[[0,0,0],[0.1,0,0],[0.2,0,0]],[[0,0,0],[0.1,0,0],[0,0.05,0]]]", "one line"),
    ("[[[0,0,0],[0.1,0,0],[0,0.05,0]]]", "two feet"),
    ("[[[0,0,0],[0.1,0,0],[0,5,0]],[[0,0,0],[0.1,0,0],[0,0.05,0]]]", "[-2, 2]"),
])
def test_bad_sole_points_are_refused_in_one_line(value, words):
    """Sole points that cannot be a pair of soles are refused by the settings, naming the key."""
    with pytest.raises(ConfigError) as err:
        load_config("g1_stand", [f"humanoid.sole_points_m={value}"])
    assert err.value.name == "humanoid.sole_points_m" and words in str(err.value) and "\n" not in str(err.value)
