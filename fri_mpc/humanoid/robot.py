"""A humanoid's URDF turned into a MuJoCo model with a floating base, foot contacts and motors.

:func:`build_robot` reads the URDF through ``mujoco.MjSpec`` (never a
hand-edited MJCF), then, in code:

- adds a free joint to the root link (the pelvis): a floating base;
- turns every collision geometry off except the feet's contact spheres,
  which touch only the floor plane it adds (a fallen robot's legs therefore
  pass through the floor: the plant ends the run on the pelvis height first).
  The sole's contact points are the bottoms of the URDF's collision spheres
  of each foot, or, for a robot whose feet have none (``[humanoid]
  sole_points_m``), the points given: a small sphere
  (:data:`SOLE_SPHERE_RADIUS_M`) is added with its bottom at each;
- adds a motor per hinge whose force range is the URDF's ``effort`` limit;
- sets the contact parameters (``solref``, ``solimp``, friction, pyramidal
  cone, ``implicitfast``) on the floor and the spheres;
- optionally fixes an unmodelled payload (a point mass) to a named body.

The shipped robot is the Unitree G1 (29 DoF) of the ``example-robot-data``
package, found through its installed file list
(:func:`locate_packaged_urdf`), never a hard-coded path.
"""

from __future__ import annotations

import importlib.metadata
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

from ..errors import ConfigError

#: the URDF of each shipped model inside example-robot-data, and its feet
PACKAGED_MODELS = {
    "g1": ("robots/g1_description/urdf/g1_29dof_rev_1_0.urdf", ("left_ankle_roll_link", "right_ankle_roll_link"),
           "torso_link"),
}
INSTALL_HINT = "pip install -e '.[humanoid]'"
#: radius of the contact spheres added at given sole points (``humanoid.sole_points_m``), in [m]
SOLE_SPHERE_RADIUS_M = 0.005


def locate_packaged_urdf(model: str) -> Path:
    """The installed URDF of a shipped model; ConfigError for an unknown name or a missing package."""
    if model not in PACKAGED_MODELS:
        raise ConfigError("humanoid.model", model, f"one of {sorted(PACKAGED_MODELS)} (or humanoid.urdf = PATH)")
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise ConfigError("humanoid.model", model,
                          f"the package example-robot-data installed ({INSTALL_HINT})") from None
    tail = PACKAGED_MODELS[model][0]
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith(tail):
            path = Path(dist.locate_file(f))
            if path.is_file():
                return path
    raise ConfigError("humanoid.model", model, f"example-robot-data with {tail} ({INSTALL_HINT})")


@dataclass(frozen=True)
class ContactParameters:
    """MuJoCo soft contact of the foot spheres on the floor (see docs/humanoid.md)."""

    timestep_s: float = 1e-3
    timeconst_s: float = 4e-3
    dampratio: float = 1.0
    impedance: tuple[float, float, float] = (0.9, 0.95, 0.001)
    friction: float = 1.0


@dataclass(frozen=True)
class RobotDescription:
    """The compiled robot and the index maps the controller and the plant use (built once).

    ``model`` is shared: every plant makes its own ``MjData``.
    """

    model: mujoco.MjModel
    urdf_path: Path
    root_body: int
    torso_body: int
    foot_bodies: tuple[int, int]
    #: contact points of each foot in the foot frame (sphere bottoms), shape (2, k, 3), in [m]
    contact_points_m: np.ndarray
    #: the hinge joints' names, in dof order (dof 6 + i)
    hinge_names: tuple[str, ...]
    #: the motor force limits of the hinges (URDF ``effort``), in [N m]
    effort_limit_Nm: np.ndarray
    #: the robot's mass without the payload (what the controllers know), in [kg]
    mass_kg: float
    #: the payload body (-1: none) and its mass, in [kg]
    payload_body: int
    payload_kg: float

    @property
    def nv(self) -> int:
        return int(self.model.nv)


def check_joint_angles(robot: RobotDescription, joint_angles_rad) -> None:
    """ConfigError naming ``humanoid.joint_angles_rad`` and the first name that is not a hinge of ``robot``."""
    for name in joint_angles_rad or {}:
        if name not in robot.hinge_names:
            raise ConfigError("humanoid.joint_angles_rad", name,
                              "a hinge joint of the robot: one of " + ", ".join(robot.hinge_names))


def _urdf_facts(path: Path, key: str):
    """``{joint name: effort}`` of the revolute joints, the link names and the root link, from the URDF text."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ConfigError(key, str(path), f"a readable URDF file ({type(exc).__name__}: {exc})") from None
    if root.tag != "robot":
        raise ConfigError(key, str(path), "a URDF file (root element <robot>)")
    links = [link.get("name") for link in root.findall("link")]
    efforts, children = {}, set()
    for j in root.findall("joint"):
        children.add(j.find("child").get("link") if j.find("child") is not None else None)
        if j.get("type") in ("revolute", "continuous"):
            lim = j.find("limit")
            efforts[j.get("name")] = float(lim.get("effort")) if lim is not None and lim.get("effort") else float("inf")
    roots = [name for name in links if name not in children and name != "world"]
    if len(roots) != 1:
        raise ConfigError(key, str(path), f"a URDF with one root link (found {roots})")
    return efforts, links, roots[0]


def _foot_contact_geoms(spec: mujoco.MjSpec, foot: str) -> list:
    """The sphere geoms of a foot link (the URDF's collision spheres)."""
    return [g for g in spec.geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE and g.parent.name == foot]


@lru_cache(maxsize=8)
def build_robot(urdf_path: str, foot_links: tuple[str, str], torso_link: str,
                contact: ContactParameters = ContactParameters(),
                payload_kg: float = 0.0, payload_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                key: str = "humanoid.urdf", sole_points_m: tuple = ()) -> RobotDescription:
    """The MuJoCo model of the URDF at ``urdf_path`` (cached per argument set: the mesh loading takes ~0.7 s).

    ``foot_links``: the (left, right) links whose collision spheres touch the
    floor; ``torso_link``: the body that carries the payload (a point mass
    ``payload_kg`` at ``payload_offset_m`` in its frame). ``sole_points_m``:
    ``((left points), (right points))`` in the foot links' frames, or empty
    for the bottoms of the feet's collision spheres. Raises ConfigError naming
    ``key`` (or ``humanoid.foot_links``) for a bad file or missing links.
    """
    path = Path(urdf_path)
    efforts, links, root = _urdf_facts(path, key)
    for name, k in ((foot_links[0], "humanoid.foot_links"), (foot_links[1], "humanoid.foot_links"),
                    (torso_link, "humanoid.torso_link")):
        if name not in links:
            raise ConfigError(k, name, f"a link of {path.name} (e.g. one of {links[-3:]})")
    text = path.read_text()
    meshdir = (path.parent.parent / "meshes").resolve()
    compiler = (f'<mujoco><compiler meshdir="{meshdir}" balanceinertia="true" discardvisual="false" '
                f'fusestatic="false" strippath="true"/></mujoco>')
    head_end = text.find(">", text.find("<robot")) + 1
    try:
        spec = mujoco.MjSpec.from_string(text[:head_end] + compiler + text[head_end:])
    except ValueError as exc:  # MuJoCo's parser raises ValueError with its own message
        raise ConfigError(key, str(path), f"a URDF MuJoCo can load ({str(exc).splitlines()[0]})") from None
    spec.option.timestep = contact.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.body(root).add_freejoint()
    for g in spec.geoms:
        g.contype, g.conaffinity = 0, 0
    solref = [contact.timeconst_s, contact.dampratio]
    solimp = [*contact.impedance, 0.5, 2.0]  # MjSpec's solimp has five numbers
    for i, foot in enumerate(foot_links):
        if sole_points_m:
            r = SOLE_SPHERE_RADIUS_M
            spheres = [spec.body(foot).add_geom(name=f"sole_point_{i}_{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                                                size=[r, 0.0, 0.0], pos=[p[0], p[1], p[2] + r], mass=0.0)
                       for k, p in enumerate(sole_points_m[i])]
        else:
            spheres = _foot_contact_geoms(spec, foot)
        if len(spheres) < 3:
            raise ConfigError("humanoid.foot_links", foot, f"a link with at least 3 collision spheres (has {len(spheres)}; "
                              "or give humanoid.sole_points_m)")
        for g in spheres:
            g.contype, g.conaffinity, g.condim = 1, 0, 3
            g.solref, g.solimp, g.friction = solref, solimp, [contact.friction, 0.005, 0.0001]
    floor = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1])
    floor.contype, floor.conaffinity, floor.condim = 0, 1, 3
    floor.solref, floor.solimp, floor.friction = solref, solimp, [contact.friction, 0.005, 0.0001]
    if payload_kg > 0.0:
        b = spec.body(torso_link).add_body(name="payload", pos=list(payload_offset_m), mass=payload_kg,
                                           inertia=[1e-6 * payload_kg] * 3)
        b.explicitinertial = True
    hinges = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
    for j in hinges:
        eff = efforts.get(j.name, float("inf"))
        a = spec.add_actuator(name=j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        if np.isfinite(eff):
            a.ctrllimited, a.ctrlrange = True, [-eff, eff]
    model = spec.compile()
    feet = tuple(model.body(f).id for f in foot_links)
    points = []
    for foot in feet:
        pts = [model.geom_pos[g] - np.array([0.0, 0.0, model.geom_size[g][0]])
               for g in range(model.ngeom) if model.geom_bodyid[g] == foot and model.geom_contype[g]]
        points.append(np.array(pts))
    if points[0].shape != points[1].shape:
        raise ConfigError("humanoid.foot_links", list(foot_links), "two feet with the same number of contact spheres")
    if sole_points_m:  # the sphere centres, each a radius above its point: the points themselves, to rounding
        points = [np.asarray(sole_points_m[i], dtype=float) for i in range(2)]
    names = tuple(model.joint(model.dof_jntid[i]).name for i in range(6, model.nv))
    payload = model.body("payload").id if payload_kg > 0.0 else -1
    total = float(np.sum(model.body_mass))
    return RobotDescription(model, path, model.body(root).id, model.body(torso_link).id, feet, np.array(points),
                            names, np.array([efforts.get(n, np.inf) for n in names]), total - payload_kg, payload,
                            float(payload_kg))


def urdf_velocity_limits(path: Path) -> dict[str, float]:
    """``{joint name: velocity limit}`` of the URDF's revolute joints, in [rad/s] (MuJoCo keeps no such limit)."""
    out = {}
    for j in ET.parse(path).getroot().findall("joint"):
        lim = j.find("limit")
        if j.get("type") in ("revolute", "continuous") and lim is not None and lim.get("velocity"):
            out[j.get("name")] = float(lim.get("velocity"))
    return out
