"""The MJCF of the telescopic-leg 3D-LIPM on a foot, generated from the configuration.

The model (Kajita's telescopic-leg construction of the 3D-LIPM) is generated
by :func:`build_model_xml`, never read from a file; the plant that steps it
is :class:`fri_mpc.plants.mujoco.MujocoPlant`. This module only writes text:
it does not import MuJoCo. The model has

- a **foot** body with a free joint on a ground plane. Its sole is the
  support polygon (double support: one rigid body whose sole is the hull of
  both). MuJoCo's plane-mesh collision returns at most four contacts (a
  hexagonal prism keeps only four of its six corners), so the sole touches
  the ground through one small sphere at each polygon vertex, whose contact
  points span exactly the polygon; a prism mesh of the polygon carries the
  foot's mass and inertia (uniform density) and is drawn, but does not
  collide;
- a two-axis **ankle** at ``(0, 0, h_a)`` in the foot frame: a pitch hinge
  (about y) then a roll hinge (about the rotated x);
- a prismatic **leg** from the ankle towards the CoM, ending in the point
  mass ``m`` at the CoM.

**Actuation.** The ankle motors and the leg actuator are driven so that,
with the foot flat, the horizontal dynamics are exactly the LIPM's
``xdd = w2 x + b u + d``. Writing ``c = (x, y, z)`` for the CoM relative to
the ankle in the ankle frame (``z = L = Zc - h_a`` when held), the force the
leg must exert on the mass is::

    F = ((u_x + m g x) / L,  (u_y + m g y) / L,  m g + k (L - z) - c_l zdot)

Its moment about the ankle is ``c x F = (-u_y, u_x, (x u_y - y u_x) / L)`` at
``z = L``: the controller's torque ``u`` is the moment the ankle applies to
the leg (``u_x`` about +y drives +x; ``u_y`` about -x drives +y, the
project's one-formula convention). On the joints it becomes ``J^T F``: the
pitch torque is exactly ``u_x``, the roll torque ``-u_y`` up to terms of
order ``x^2 / L^2`` (exactly ``-u_y cos(q) - sin(q) (x u_y - y u_x) / L``,
``q = atan2(x, L)`` the pitch angle), and the leg force along the leg is
``f = m g r / z + (x u_x + y u_y) / (z r)`` (``r = |c|``): Kajita's
``m g r / z`` plus the part of the torque's force that lies along the leg,
and the height correction ``k (L - z) - c_l zdot`` (natural frequency
``leg_natural_frequency_radps``, damping ratio ``leg_damping_ratio``). Every
term is affine in the CoM position and velocity in the ankle frame, so it is
expressed as three MuJoCo actuators with a site transmission (CoM site,
ankle reference site, affine bias): MuJoCo applies ``J^T F`` itself at every
physics step, with no Python in the inner loop. Horizontally ``m xdd = F_x +
m d``, which is the LIPM exactly, whatever z does. Setting the hinge motors
to ``(u_x, -u_y)`` and the leg to ``m g r / z`` instead would give the LIPM
only to first order in ``x / L``: the roll axis turns with the pitch angle,
and part of the torque's force lies along the leg. The links between the
joints carry a negligible mass (``1e-9 m``: MuJoCo wants every moving body
to have some). The disturbance is the
force ``m d(t)`` on the CoM body (``xfrc_applied``), evaluated at the middle
of each physics step.

**Ankle height.** With the ankle ``h_a`` above the sole, the ground CoP is
``p = -u / (m g) - h_a (xdd - d) / g`` (derivation and the state-only form in
:mod:`fri_mpc.model`, :func:`~fri_mpc.model.ground_cop_from_acceleration`):
the plant applies the torque; what the ground sees follows from the physics.

**Contact.** MuJoCo's soft contact, ``solref = (contact_timeconst_s,
contact_dampratio)`` and ``solimp`` starting at ``contact_impedance``. Its
steady penetration scales as ``(1 - d) / d * (tau zeta)^2`` times the
acceleration the contact resists, and that acceleration is large: the
contact sees the 0.1 kg foot, not the 5 kg body, because the body hangs on
the leg actuator, which the constraint solver does not see. Measured, NAO
sole, CoM above the ankle (31.5 mm behind the sole's centroid): MuJoCo's
default contact (0.02 s, 1, 0.9) sinks the foot 6.1 mm and tilts it
1.74 degree; the defaults here (2 ms, 2, 0.99) sink it 24 um and tilt it
0.007 degree, 1/70 of the 0.5 degree rotation threshold. The impedance
0.99 (MuJoCo: 0.9) also cuts tenfold the creep of a soft friction
constraint under a sustained tangential force; ``impratio``
(``mujoco.friction_impratio``, default 1000) makes the friction constraints that many
times harder than the normal one, which cuts the creep as much again, and
MuJoCo's no-slip post-solver (``noslip_iterations``, default 0: off), when on, removes what
is left. Measured under a held 5.6 N push on the NAO sole: the foot creeps
141 um/s with neither, 0.14 um/s with the impedance ratio alone, 0.0005 um/s
with two no-slip passes as well (each pass costs about a tenth of an
``mj_step``).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..model import LIPMParameters, check_ankle_height
from ..support import SupportPolygon


def sole_vertices(polygon_vertices_m) -> np.ndarray:
    """Counter-clockwise vertices of a convex, non-degenerate sole (ParameterError otherwise)."""
    if isinstance(polygon_vertices_m, SupportPolygon):
        if not polygon_vertices_m.is_bounded:
            raise ParameterError("support.kind", "unbounded", "a bounded support polygon (a foot has a sole)")
        polygon_vertices_m = polygon_vertices_m.vertices_m
    return SupportPolygon.from_vertices(polygon_vertices_m, name="support.vertices_m").vertices_m


#: MuJoCo pipeline stages this model has nothing for, switched off (``<option><flag/>``): it has no
#: equality, joint limit, friction loss, spring, damper or control range; one kinematic tree touches the
#: ground (island discovery finds one island); only spheres on a plane collide (no mesh BVH midphase, no
#: convex-convex CCD, no parent-child pairs but the world's, which MuJoCo never filters); the integrator
#: is not Euler (its implicit damping). Each leaves the trajectory bit-identical and trims ~12 % of an
#: ``mj_step`` (``benchmarks/mujoco_speed.py`` prints its cost).
MODEL_LACKS = " ".join(f'{name}="disable"' for name in (
    "island", "equality", "limit", "frictionloss", "spring", "damper", "clampctrl", "midphase", "nativeccd",
    "multiccd", "filterparent", "eulerdamp"))


def _fmt(values) -> str:
    return " ".join(f"{float(v):.12g}" for v in np.ravel(values))


def build_model_xml(params: LIPMParameters, polygon_vertices_m, settings, ankle_height_m: float | None = None) -> str:
    """The MJCF of the telescopic-leg 3D-LIPM on a foot whose sole is the polygon.

    ``polygon_vertices_m`` (an (n, 2) array or a :class:`SupportPolygon`) is
    given in the frame whose origin is the ankle's ground point, as every
    support polygon of the project is. ``settings``: the ``[mujoco]``
    settings (read by attribute: ``timestep_s``, ``foot_mass_kg``, ...;
    ``friction_impratio``).
    ``ankle_height_m`` (default ``params.ankle_height_m``): the ankle above
    the sole, in [m]. Raises :class:`ParameterError` for a non-convex or
    degenerate sole or an ankle height at or above the CoM.
    """
    verts = sole_vertices(polygon_vertices_m)
    h_a = check_ankle_height(params, params.ankle_height_m if ankle_height_m is None else ankle_height_m)
    m, g = params.mass_kg, params.gravity_mps2
    leg = params.com_height_m - h_a  # L, ankle-to-CoM height
    wn, zeta = settings.leg_natural_frequency_radps, settings.leg_damping_ratio
    k_leg, c_leg = m * wn * wn, 2.0 * zeta * m * wn
    t = settings.sole_thickness_m
    rho = settings.contact_sphere_radius_m
    prism = np.vstack([np.column_stack([verts, np.zeros(len(verts))]), np.column_stack([verts, np.full(len(verts), t)])])
    imp = settings.contact_impedance
    impratio = float(settings.friction_impratio)
    contact = (
        f'friction="{settings.friction_coefficient:.12g} 0.005 0.0001" '
        f'solref="{settings.contact_timeconst_s:.12g} {settings.contact_dampratio:.12g}" '
        f'solimp="{imp:.12g} {imp:.12g} 0.001 0.5 2" condim="3"'
    )
    spheres = "\n".join(
        f'      <geom name="contact_{i}" type="sphere" size="{rho:.12g}" pos="{x:.12g} {y:.12g} {rho:.12g}" '
        f'mass="0" group="3" {contact}/>'
        for i, (x, y) in enumerate(verts)
    )
    # MuJoCo requires every moving body to have mass and inertia: the point mass gets a
    # negligible rotational inertia, the leg link between the hinges a negligible mass
    tiny = 1e-9 * m
    return f"""<mujoco model="fri_mpc_lipm_multibody">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{settings.timestep_s:.12g}" gravity="0 0 {-g:.12g}" integrator="implicitfast" cone="elliptic"
          impratio="{impratio:.12g}" noslip_iterations="{int(settings.noslip_iterations):d}">
    <flag {MODEL_LACKS}/>
  </option>
  <asset>
    <mesh name="sole" vertex="{_fmt(prism)}"/>
  </asset>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" {contact}/>
    <body name="foot">
      <freejoint name="foot"/>
      <geom name="sole" type="mesh" mesh="sole" mass="{settings.foot_mass_kg:.12g}" contype="0" conaffinity="0"/>
{spheres}
      <site name="ankle" pos="0 0 {h_a:.12g}"/>
      <body name="leg" pos="0 0 {h_a:.12g}">
        <joint name="ankle_pitch" type="hinge" axis="0 1 0"/>
        <joint name="ankle_roll" type="hinge" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="{tiny:.6g}" diaginertia="{tiny:.6g} {tiny:.6g} {tiny:.6g}"/>
        <body name="com" pos="0 0 {leg:.12g}">
          <joint name="leg" type="slide" axis="0 0 1"/>
          <inertial pos="0 0 0" mass="{m:.12g}" diaginertia="{tiny:.6g} {tiny:.6g} {tiny:.6g}"/>
          <site name="com"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <general name="leg_force_x" site="com" refsite="ankle" gear="1 0 0 0 0 0"
             gainprm="{1.0 / leg:.12g}" biastype="affine" biasprm="0 {m * g / leg:.12g} 0"/>
    <general name="leg_force_y" site="com" refsite="ankle" gear="0 1 0 0 0 0"
             gainprm="{1.0 / leg:.12g}" biastype="affine" biasprm="0 {m * g / leg:.12g} 0"/>
    <general name="leg_force_z" site="com" refsite="ankle" gear="0 0 1 0 0 0"
             gainprm="0" biastype="affine" biasprm="{m * g + k_leg * leg:.12g} {-k_leg:.12g} {-c_leg:.12g}"/>
  </actuator>
  <sensor>
    <framelinacc name="com_acc" objtype="site" objname="com"/>
    <framelinvel name="com_vel" objtype="site" objname="com"/>
  </sensor>
</mujoco>
"""
