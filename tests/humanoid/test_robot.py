"""The G1 built from example-robot-data's URDF: structure, masses, motors and contacts."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from fri_mpc.config.settings import HumanoidSettings
from fri_mpc.errors import ConfigError
from fri_mpc.humanoid.posture import contact_points_world, standing_posture
from fri_mpc.humanoid.robot import locate_packaged_urdf
from fri_mpc.plants.humanoid import robot_from_settings


def _urdf_masses_and_efforts():
    root = ET.parse(locate_packaged_urdf("g1")).getroot()
    mass = sum(float(link.find("inertial/mass").get("value")) for link in root.findall("link")
               if link.find("inertial") is not None)
    efforts = {j.get("name"): float(j.find("limit").get("effort")) for j in root.findall("joint")
               if j.get("type") == "revolute"}
    return mass, efforts


def test_structure_floating_base_and_hinges(g1):
    """A free joint (7 qpos, 6 dofs) plus 29 hinges: nq 36, nv 35."""
    m = g1.model
    assert (m.nq, m.nv) == (36, 35)
    assert int(np.sum(m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)) == 29
    assert m.jnt_type[m.dof_jntid[0]] == mujoco.mjtJoint.mjJNT_FREE


def test_mass_is_the_urdf_sum(g1):
    """The model's mass is the sum of the URDF's link masses (33.34 kg), within 1e-3 kg."""
    urdf_mass, _ = _urdf_masses_and_efforts()
    assert g1.mass_kg == pytest.approx(33.341, abs=1e-3)  # 33.34 kg as the notes round it
    assert float(np.sum(g1.model.body_mass)) == pytest.approx(urdf_mass, abs=1e-9)


def test_a_motor_per_hinge_with_the_urdf_effort(g1):
    """Actuator i drives hinge dof 6 + i, and its force range is that joint's URDF effort."""
    m = g1.model
    _, efforts = _urdf_masses_and_efforts()
    assert m.nu == 29
    for i in range(m.nu):
        joint = m.actuator_trnid[i, 0]
        assert m.jnt_dofadr[joint] == 6 + i
        name = m.joint(joint).name
        assert tuple(m.actuator_ctrlrange[i]) == (-efforts[name], efforts[name])
        assert g1.effort_limit_Nm[i] == efforts[name]


def test_only_foot_spheres_and_floor_collide(g1):
    """Collision is floor vs the feet's 8 spheres only (a leg never touches another)."""
    m = g1.model
    colliding = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
    bodies = {int(m.geom_bodyid[g]) for g in colliding}
    assert bodies == {0, *g1.foot_bodies}
    assert sum(m.geom_contype[g] > 0 for g in colliding) == 8
    assert g1.contact_points_m.shape == (2, 4, 3)


def test_posture_stands_flat_with_com_over_the_feet(g1):
    """Soles flat at z = 0, the CoM's ground point at the middle of the feet, knees bent."""
    post = standing_posture(g1, 0.6)
    assert np.abs(post.contact_points_m[..., 2]).max() < 1e-9
    assert np.abs(post.com_m[:2]).max() < 1e-3
    assert 0.6 < post.com_m[2] < 0.75
    d = mujoco.MjData(g1.model)
    d.qpos[:] = post.qpos
    mujoco.mj_kinematics(g1.model, d)
    np.testing.assert_allclose(contact_points_world(g1, d), post.contact_points_m, atol=1e-12)
    # the hull of the contact points: x +-0.085 m (heel -0.05, toe 0.12 about the ankle), |y| up to 0.1485 m
    v = post.support.vertices_m
    assert v[:, 0].max() == pytest.approx(0.085, abs=1e-6) and v[:, 0].min() == pytest.approx(-0.085, abs=1e-6)


@pytest.mark.parametrize("key, value, name", [
    ("urdf", "/nonexistent/robot.urdf", "humanoid.urdf"),
    ("left_foot_link", "no_such_link", "humanoid.foot_links"),
    ("torso_link", "no_such_link", "humanoid.torso_link"),
])
def test_bad_robot_input_names_the_key(key, value, name):
    """A missing URDF or a link that does not exist is refused with the key named."""
    with pytest.raises(ConfigError) as err:
        robot_from_settings(HumanoidSettings(**{key: value}))
    assert err.value.name == name


def test_unparseable_urdf_is_refused(tmp_path):
    """A file that is not XML is refused as humanoid.urdf."""
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link")
    with pytest.raises(ConfigError) as err:
        robot_from_settings(HumanoidSettings(urdf=str(bad)))
    assert err.value.name == "humanoid.urdf"


def test_negative_payload_is_refused():
    with pytest.raises(ConfigError, match="humanoid.payload_kg"):
        HumanoidSettings(payload_kg=-1.0)


def test_missing_package_names_the_extra(monkeypatch):
    """Without example-robot-data the error names the extra to install."""
    import importlib.metadata

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(ConfigError, match=r"\.\[humanoid\]"):
        locate_packaged_urdf("g1")


def test_unknown_model_is_refused():
    with pytest.raises(ConfigError, match="humanoid.model"):
        HumanoidSettings(model="h1")


def test_posture_that_cannot_stand_is_refused(g1):
    """A 2 rad knee bend leaves no hip pitch that puts the CoM above the feet."""
    with pytest.raises(ConfigError) as err:
        standing_posture(g1, 2.0)
    assert err.value.name == "humanoid.knee_angle_rad"


def test_posture_outside_the_joint_limits_is_refused(g1):
    """Angles given by name are checked against the URDF's limits (the elbow at most 2.0944 rad)."""
    with pytest.raises(ConfigError, match="joint limits"):
        standing_posture(g1, 0.6, {"left_elbow_joint": 3.0})
