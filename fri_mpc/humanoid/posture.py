"""The standing posture: knees slightly bent, soles flat and just touching, CoM above the middle of the feet.

For each leg the knee is bent by ``knee_rad`` and the ankle pitch set to
``-(hip pitch + knee)`` so that the sole stays parallel to the pelvis; the
hip pitch (the same on both legs) is then solved (``scipy.optimize.brentq``)
so that the whole-body CoM lies above the middle of the feet's contact
points in x (by the robot's left-right symmetry it is there in y). Joint
angles given by name override the solved ones. Finally the floating base is
placed so that the lowest contact point touches the floor (z = 0: no
initial penetration, which would give an impact) and the middle of the
contact points is the world origin, the frame of the support polygon the
controllers see.

:func:`check_stands` refuses a posture that cannot stand (feet not flat, the
CoM's ground point outside the hull of the contact points).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.optimize import brentq

from ..errors import ConfigError
from ..support import SupportPolygon
from .robot import RobotDescription

#: a foot is flat when its sole normal is within this angle of vertical, in [rad]
FLAT_TOLERANCE_RAD = 0.02
#: the CoM's ground point must lie this far inside the hull of the contact points, in [m]
STAND_MARGIN_M = 0.01


@dataclass(frozen=True)
class Posture:
    """A standing configuration: ``qpos`` and the facts the plant and the controllers read from it."""

    qpos: np.ndarray
    #: whole-body CoM, world frame, in [m]
    com_m: np.ndarray
    #: contact points of both feet in the world frame, shape (2, k, 3), in [m]
    contact_points_m: np.ndarray
    #: the hull of the contact points (the support polygon), in the world frame
    support: SupportPolygon


def _hinge_qpos(robot: RobotDescription, name: str) -> int:
    m = robot.model
    return int(m.jnt_qposadr[m.joint(name).id])


def contact_points_world(robot: RobotDescription, data: mujoco.MjData) -> np.ndarray:
    """World positions of the feet's contact points after ``mj_kinematics``, shape (2, k, 3), in [m]."""
    out = np.empty_like(robot.contact_points_m)
    for i, b in enumerate(robot.foot_bodies):
        out[i] = data.xpos[b] + robot.contact_points_m[i] @ data.xmat[b].reshape(3, 3).T
    return out


def _legs(robot: RobotDescription):
    """qpos addresses of (hip pitch, knee, ankle pitch) per leg, found by the joints' names."""
    legs = []
    for side in ("left", "right"):
        idx = []
        for part in ("hip_pitch", "knee", "ankle_pitch"):
            hits = [n for n in robot.hinge_names if side in n and part in n]
            if len(hits) != 1:
                raise ConfigError("humanoid.joint_angles_rad", {}, f"the standing angles of every joint (no single "
                                  f"'{side}' '{part}' joint to solve the posture with)")
            idx.append(_hinge_qpos(robot, hits[0]))
        legs.append(idx)
    return legs


def standing_posture(robot: RobotDescription, knee_rad: float, joint_angles_rad=None) -> Posture:
    """The standing posture of ``robot`` (see the module docstring); ConfigError if it does not stand."""
    m = robot.model
    d = mujoco.MjData(m)
    q = m.qpos0.copy()
    given = dict(joint_angles_rad or {})
    for name in given:
        if name not in robot.hinge_names:
            raise ConfigError("humanoid.joint_angles_rad", name, f"a hinge joint of the robot (e.g. {robot.hinge_names[:3]})")
    legs = None if given and all(n in given for n in robot.hinge_names) else _legs(robot)

    def com_offset(hip: float) -> float:
        if legs is not None:
            for h, k, a in legs:
                q[h], q[k], q[a] = hip, knee_rad, -(hip + knee_rad)
        for name, v in given.items():
            q[_hinge_qpos(robot, name)] = float(v)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        pts = contact_points_world(robot, d)
        return float(d.subtree_com[robot.root_body][0] - 0.5 * (pts[..., 0].min() + pts[..., 0].max()))

    if legs is not None:
        lo, hi = -1.0, 0.5
        if com_offset(lo) * com_offset(hi) > 0:
            raise ConfigError("humanoid.knee_angle_rad", knee_rad, "a knee bend for which a hip pitch puts the CoM over the feet")
        brentq(com_offset, lo, hi, xtol=1e-10)
    com_offset(q[legs[0][0]] if legs is not None else 0.0)
    pts = contact_points_world(robot, d)
    # floating base: lowest contact point on the floor, the middle of the contact points at the origin
    shift = np.array([-0.5 * (pts[..., 0].min() + pts[..., 0].max()), -0.5 * (pts[..., 1].min() + pts[..., 1].max()),
                      -pts[..., 2].min()])
    q[:3] += shift
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    pts = contact_points_world(robot, d)
    posture = Posture(q.copy(), d.subtree_com[robot.root_body].copy(), pts,
                      SupportPolygon.from_vertices(_hull(pts[..., :2].reshape(-1, 2)), name="humanoid.contact_points"))
    check_stands(robot, d, posture)
    return posture


def _hull(points: np.ndarray) -> np.ndarray:
    from scipy.spatial import ConvexHull

    return points[ConvexHull(points).vertices]


def check_stands(robot: RobotDescription, data: mujoco.MjData, posture: Posture) -> None:
    """ConfigError unless the joints are within their limits, both soles are flat on the floor and the CoM's
    ground point is inside their hull."""
    m = robot.model
    for j in range(m.njnt):
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and m.jnt_limited[j]:
            q = float(posture.qpos[m.jnt_qposadr[j]])
            lo, hi = m.jnt_range[j]
            if not lo - 1e-9 <= q <= hi + 1e-9:
                raise ConfigError("humanoid.knee_angle_rad", "posture",
                                  f"a standing posture within the joint limits ({m.joint(j).name} = {q:.3g} rad "
                                  f"outside [{lo:.3g}, {hi:.3g}])")
    for b in robot.foot_bodies:
        tilt = float(np.arccos(np.clip(data.xmat[b][8], -1.0, 1.0)))
        if tilt > FLAT_TOLERANCE_RAD:
            raise ConfigError("humanoid.joint_angles_rad", "posture",
                              f"a standing posture with flat soles ({robot.model.body(b).name} tilts {tilt:.3g} rad)")
    z = posture.contact_points_m[..., 2]
    if float(z.max() - z.min()) > 2e-3:
        raise ConfigError("humanoid.joint_angles_rad", "posture",
                          f"a standing posture with every contact point on the floor (heights differ by {z.max() - z.min():.3g} m)")
    if posture.support.excess_xy(*posture.com_m[:2]) > -STAND_MARGIN_M:
        raise ConfigError("humanoid.joint_angles_rad", "posture",
                          f"a standing posture with the CoM at least {STAND_MARGIN_M} m inside the feet's hull "
                          f"(CoM ground point {np.round(posture.com_m[:2], 4).tolist()})")


#: the least knee bend a step may ask of a leg (a straight knee is singular), in [rad]
MIN_KNEE_BEND_RAD = 0.2
#: peak speed of a minimum-jerk (quintic) profile over a distance D in a time T is this times D / T
QUINTIC_PEAK_SPEED = 1.875


def leg_geometry(robot: RobotDescription, posture: Posture) -> dict[str, float]:
    """The left leg's thigh and shank lengths and its standing hip-to-ankle distance, in [m], and the
    slowest leg joint's URDF velocity limit, in [rad/s] (the legs are mirror images)."""
    from .robot import urdf_velocity_limits

    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = posture.qpos
    mujoco.mj_kinematics(m, d)
    names = []
    for part in ("hip_pitch", "knee", "ankle_pitch"):
        hits = [n for n in robot.hinge_names if "left" in n and part in n]
        if len(hits) != 1:
            raise ConfigError("reference.feet", "humanoid", f"a robot with one left '{part}' joint (to size its steps)")
        names.append(hits[0])
    hip, knee, ankle = (d.xanchor[m.joint(n).id].copy() for n in names)
    limits = urdf_velocity_limits(robot.urdf_path)
    leg = [v for n, v in limits.items() if "left" in n and any(p in n for p in ("hip", "knee", "ankle"))]
    return {"thigh_m": float(np.linalg.norm(knee - hip)), "shank_m": float(np.linalg.norm(ankle - knee)),
            "standing_m": float(np.linalg.norm(ankle - hip)), "joint_speed_radps": float(min(leg, default=np.inf))}


def reach_limit_m(geometry: dict[str, float]) -> float:
    """The longest step the legs reach with the hips at their standing height, in [m].

    In the double support after a step of length ``s`` the hips are about
    midway between the feet, ``s / 2`` from each ankle along the walk, at
    the standing hip-to-ankle distance ``d`` below and beside them (the CoM
    height task holds it). The leg then spans ``sqrt(d^2 + (s/2)^2)``, which
    must not exceed its length with the knee still bent by
    :data:`MIN_KNEE_BEND_RAD` (law of cosines on thigh ``a`` and shank
    ``b``: ``L^2 = a^2 + b^2 + 2 a b cos(bend)``), so
    ``s <= 2 sqrt(L^2 - d^2)``.
    """
    a, b, dist = geometry["thigh_m"], geometry["shank_m"], geometry["standing_m"]
    L2 = a * a + b * b + 2.0 * a * b * np.cos(MIN_KNEE_BEND_RAD)
    return float(2.0 * np.sqrt(max(L2 - dist * dist, 0.0)))


def foot_speed_limit_mps(geometry: dict[str, float]) -> float:
    """The swing foot's speed relative to the hip that the slowest leg joint allows, in [m/s].

    The shank is the shorter lever the foot turns on; a joint at its URDF
    velocity limit moves the foot at ``limit * shank`` (a conservative
    bound: hip and knee together move it faster).
    """
    return float(geometry["joint_speed_radps"] * geometry["shank_m"])


def walking_feet(robot: RobotDescription, posture: Posture):
    """The :class:`~fri_mpc.walking.feet.RobotFeet` of ``robot`` standing in ``posture``: the ankles (foot frame
    origins) on the ground, each sole the hull of its contact points in its foot frame, the reach and the swing
    speed bound."""
    from ..walking.feet import RobotFeet

    m = robot.model
    d = mujoco.MjData(m)
    d.qpos[:] = posture.qpos
    mujoco.mj_kinematics(m, d)
    left, right = (tuple(float(v) for v in d.xpos[b][:2]) for b in robot.foot_bodies)
    soles = [SupportPolygon.from_vertices(_hull(robot.contact_points_m[i][:, :2]), name="humanoid.contact_points")
             for i in range(2)]
    geometry = leg_geometry(robot, posture)
    return RobotFeet(left, right, soles[0], soles[1], reach_limit_m(geometry),
                     QUINTIC_PEAK_SPEED / foot_speed_limit_mps(geometry))
