"""The LIPM realised as a MuJoCo multibody: a real foot that can tip.

The model (Kajita's telescopic-leg construction of the 3D-LIPM) is generated
from the configuration by :func:`build_model_xml`, never read from a file:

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

**Stepping.** The plant's ``MjData`` is left after ``mj_step1`` at the end
of every period, so :meth:`MujocoPlant.state` reads the pose and a velocity
sensor of that pass and :meth:`MujocoPlant.advance` finishes the step with
``mj_step2`` once the torque is set (no stage computed twice); the inner
physics steps of a period run with the sensors off (only the first step's
are read), and the stages the model has nothing for are switched off in the
model (:data:`MODEL_LACKS`). All of this leaves the trajectory that of
plain ``mj_step`` stepping, bit for bit (``tests/plants/test_mujoco_stepping.py``).

Time-step rules: ``timestep_s <= contact_timeconst_s / 8`` and
``leg_natural_frequency_radps * timestep_s <= 0.01``. MuJoCo itself stiffens
nothing below two steps per time constant (it silently clamps the time
constant to ``2 timestep``); at the default contact, coarser steps or a
stiffer leg let the 0.1 kg foot under the 5 kg body rock on its contacts
when the CoP nears an edge (measured: tilts of 0.1-0.5 degree, the foot
creeping 0.5 mm). Halving the step from the default changes the reported
figures by less than the tolerances of the convergence check
(``benchmarks/mujoco_speed.py``).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..disturbance import Disturbance
from ..errors import ParameterError, check_positive
from ..model import LIPMParameters, check_ankle_height
from ..support import SupportPolygon
from .base import PlantState, PlantStep

#: fall thresholds: foot tilt from vertical [rad], CoM height as a fraction of Zc
TILT_FALL_RAD = 0.3
HEIGHT_FALL_FRACTION = 0.8
#: a foot normal's vertical component at or above this is surely tilted less than TILT_FALL_RAD (the margin
#: covers acos's rounding), so fall_reason skips the acos on the common path
_COS_SURELY_UPRIGHT = math.cos(TILT_FALL_RAD) + 1e-9
#: settling before time 0, in contact time constants: the foot sinks to its rest penetration and its tilt
#: relaxes with a time constant of about 10 contact time constants (measured), so 100 leave ~5e-5 of it
SETTLE_TIMECONSTS = 100


def steps_per_period(settings, control_period_s: float) -> int:
    """Physics steps per control period; ParameterError unless the period is a multiple of ``settings.timestep_s``."""
    period = check_positive("simulation.control_period_s", control_period_s, "s")
    step = check_positive("mujoco.timestep_s", settings.timestep_s, "s")
    n = round(period / step)
    if n < 1 or abs(n * step - period) > 1e-9 * period:
        raise ParameterError("mujoco.timestep_s", settings.timestep_s,
                             f"a divisor of the control period {period:g} s (period = n * timestep_s)")
    return n


# -- MuJoCo's warnings: counted, never written to MUJOCO_LOG.TXT in the user's directory ------------

#: the last warning texts MuJoCo reported in this process (at most 20 kept)
WARNINGS: list[str] = []


def _on_mujoco_warning(message: str) -> None:
    WARNINGS.append(str(message))
    del WARNINGS[:-20]


def install_warning_handler() -> None:
    """Route MuJoCo's warnings to :data:`WARNINGS` (its default handler writes MUJOCO_LOG.TXT in the cwd).

    Process-wide; a handler someone else installed is left in place. Each
    plant counts its own warnings from ``MjData.warning`` (see
    :meth:`MujocoPlant.report`).
    """
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_on_mujoco_warning)


def _sole_vertices(polygon_vertices_m) -> np.ndarray:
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
    verts = _sole_vertices(polygon_vertices_m)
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


def _polygon_centroid(verts: np.ndarray) -> np.ndarray:
    """Area centroid of a counter-clockwise polygon (shoelace), in [m]."""
    x, y = verts[:, 0], verts[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * np.sum(cross)
    return np.array([np.sum((x + xn) * cross), np.sum((y + yn) * cross)]) / (6.0 * area)


class MujocoPlant:
    """The MuJoCo multibody behind the :class:`~fri_mpc.plants.base.Plant` protocol.

    Parameters
    ----------
    params:
        The true robot (mass, CoM height, gravity).
    polygon:
        The support polygon, in the frame of the ankle's ground point: the sole.
    disturbance:
        ``d(t)``, applied as the force ``m d`` on the CoM.
    control_period_s:
        Period of :meth:`advance`, in [s]; a whole number of physics steps.
    settings:
        Physics parameters: the ``[mujoco]`` settings object
        (:class:`fri_mpc.config.MujocoSettings`, read by attribute).
    ankle_height_m:
        Ankle axis above the sole, in [m] (``plant.ankle_height_m``); default
        ``params.ankle_height_m``.

    Extra signals of each :class:`PlantStep`: ``cop_measured_m`` (ground CoP
    from MuJoCo's contact forces, also the ``cop_applied_m``),
``foot_tilt_rad`` (angle
    of the foot's normal from vertical), ``leg_force_N`` (force of the leg
    actuators along the leg, ``J^T F`` on the prismatic joint),
    ``ankle_joint_torque_Nm`` (the torques on the pitch and roll hinges).
    All are read at the start of the period, from the first physics step's
    forward pass.
    """

    engine = "mujoco"
    #: the ``support.contact`` of metrics.json: the foot's own contact, whatever ``plant.contact`` says
    contact_name = "mujoco_multibody"

    def __init__(
        self,
        params: LIPMParameters,
        polygon: SupportPolygon,
        disturbance: Disturbance,
        control_period_s: float,
        settings,
        ankle_height_m: float | None = None,
    ) -> None:
        self.settings = settings
        self.params = params
        self.disturbance = disturbance
        self.ankle_height_m = check_ankle_height(params, params.ankle_height_m if ankle_height_m is None else ankle_height_m)
        self._n_sub = steps_per_period(settings, control_period_s)
        self.control_period_s = float(control_period_s)
        self.sole_vertices_m = _sole_vertices(polygon)
        self.xml = build_model_xml(params, self.sole_vertices_m, settings, self.ankle_height_m)
        install_warning_handler()
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._foot = m.body("foot").id
        self._com = m.body("com").id
        self._leg_dofs = np.array([m.jnt_dofadr[m.joint(n).id] for n in ("ankle_pitch", "ankle_roll", "leg")])
        self._leg_qpos = np.array([m.jnt_qposadr[m.joint(n).id] for n in ("ankle_pitch", "ankle_roll", "leg")])
        self._foot_dof = m.jnt_dofadr[m.joint("foot").id]
        self._slide_dof = self._leg_dofs[2]
        self._h = self.settings.timestep_s
        self._leg_length_m = params.com_height_m - self.ankle_height_m
        # views into MjData (fixed-size arrays: they stay valid for the life of self.data)
        d = self.data
        self._ctrl = d.ctrl
        acc, vel = m.sensor("com_acc").adr[0], m.sensor("com_vel").adr[0]
        self._com_acc, self._com_vel = d.sensordata[acc : acc + 2], d.sensordata[vel : vel + 2]
        self._xfrc = d.xfrc_applied[self._com, :2]  # the horizontal force on the CoM body
        self._qfrc_act = d.qfrc_actuator
        self._foot_wrench = d.qfrc_constraint[self._foot_dof : self._foot_dof + 6]
        self._foot_xmat, self._foot_xpos = d.xmat[self._foot], d.xpos[self._foot]
        self._com_xpos = d.xpos[self._com]
        pitch_dof, roll_dof = int(self._leg_dofs[0]), int(self._leg_dofs[1])
        # the two hinges of one body have consecutive dofs: a slice reads them faster than an index array
        self._hinge_dofs = slice(pitch_dof, pitch_dof + 2) if roll_dof == pitch_dof + 1 else self._leg_dofs[:2]
        self._opt = m.opt
        self._flags = int(m.opt.disableflags)
        self._flags_quiet = self._flags | int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
        #: horizontal position of the foot's centre of mass in the foot frame, in [m]
        self.foot_com_m = np.array(m.body_ipos[self._foot][:2])
        self._chunk = None
        self._chunk_t0 = 0.0
        self._chunk_len = 0
        self._chunk_k = -1  # the row of the last period served
        #: two period start times closer than this are the same period, in [s]
        self._time_tol_s = 1e-6 * self.control_period_s
        self.reset(np.zeros(2), np.zeros(2))

    # -- placing the pendulum on the foot --------------------------------

    def _place_com(self, com_m, com_velocity_mps) -> None:
        """Leg joints that put the CoM at ``com_m`` (height held: z = L in the ankle frame) with that velocity."""
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        ankle = d.site("ankle")
        R = ankle.xmat.reshape(3, 3)
        # the ankle-frame point rel whose world x, y are com_m and whose ankle-frame z is L:
        # world = ankle + R rel, so R[:2, :2] rel[:2] = com_m - ankle[:2] - R[:2, 2] L
        rel = np.empty(3)
        rhs = np.asarray(com_m, dtype=float) - ankle.xpos[:2] - R[:2, 2] * self._leg_length_m
        rel[:2] = np.linalg.solve(R[:2, :2], rhs)
        rel[2] = self._leg_length_m
        r = float(np.linalg.norm(rel))
        roll = -math.asin(rel[1] / r)
        pitch = math.atan2(rel[0], rel[2])
        d.qpos[self._leg_qpos] = (pitch, roll, r - self._leg_length_m)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        jacp = np.zeros((3, m.nv))
        mujoco.mj_jacBody(m, d, jacp, None, self._com)
        J = jacp[:, self._leg_dofs]
        foot_part = jacp[:, self._foot_dof : self._foot_dof + 6] @ d.qvel[self._foot_dof : self._foot_dof + 6]
        v_target = np.array([com_velocity_mps[0], com_velocity_mps[1], 0.0]) - foot_part
        d.qvel[self._leg_dofs] = np.linalg.solve(J, v_target)

    def reset(self, com_m, com_velocity_mps) -> None:
        """Foot flat on the ground at its rest penetration, CoM at ``com_m`` moving at ``com_velocity_mps``.

        Before time 0 the foot settles under the static load (CoM held still,
        torque ``-m g x`` so the load acts below the CoM) for
        ``SETTLE_TIMECONSTS`` contact time constants; then the CoM is placed
        exactly and given its velocity, the foot at rest.

        The plant's MjData is always left after ``mj_step1`` (the position
        and velocity stages of the next physics step): :meth:`state` reads
        what that pass computed, and :meth:`advance` completes the step with
        ``mj_step2`` once the torque is set, so no stage is computed twice.
        """
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        com = np.asarray(com_m, dtype=float)
        self._place_com(com, np.zeros(2))
        d.ctrl[:2] = -self.params.weight_N * com  # F_x = F_y = 0: the mass hangs on the leg
        d.xfrc_applied[:] = 0.0
        n_settle = int(math.ceil(SETTLE_TIMECONSTS * self.settings.contact_timeconst_s / self._h))
        for _ in range(n_settle):
            mujoco.mj_step(m, d)
        d.qvel[:] = 0.0
        self._place_com(com, np.asarray(com_velocity_mps, dtype=float))
        d.time = 0.0
        mujoco.mj_step1(m, d)
        self._diverged = False
        self._physics_steps = 0

    # -- the Plant protocol ------------------------------------------------

    def state(self) -> PlantState:
        # the CoM's pose and its velocity sensor, from the mj_step1 pass that ended advance (or reset)
        return PlantState(self._com_xpos[:2].copy(), self._com_vel.copy())

    def foot_tilt_rad(self) -> float:
        """Angle of the foot's normal from vertical now, in [rad]."""
        zz = float(self._foot_xmat[8])
        return math.acos(min(1.0, max(-1.0, zz)))

    def ankle_position_m(self) -> np.ndarray:
        """World position of the ankle point now, ``[x, y, z]`` in [m]."""
        return self.data.site_xpos[self.model.site("ankle").id].copy()

    def com_height_m(self) -> float:
        """Height of the CoM above the ground now, in [m]."""
        return float(self._com_xpos[2])

    def measured_cop(self) -> np.ndarray:
        """Ground CoP of the contact forces at the last physics step's start, in [m] (NaN without contact).

        Only the sole touches anything, and the foot is the root of its
        tree, so the constraint force on the foot's free joint is the
        resultant wrench of all its contacts: force ``F`` (world frame) and
        moment ``tau`` about the foot's origin ``o`` (foot frame, rotated to
        world here). The CoP is the ground point ``q`` about which the
        horizontal moment vanishes, ``tau + (o - q) x F = 0`` in x and y:
        ``q_x = o_x - (tau_y + o_z F_x) / F_z``,
        ``q_y = o_y + (tau_x - o_z F_y) / F_z``.
        """
        fx, fy, fz, a, b, c = self._foot_wrench.tolist()  # Python floats: cheaper than NumPy scalars here
        if not fz > 0.0:
            return np.full(2, np.nan)
        R = self._foot_xmat.tolist()
        tau_x = R[0] * a + R[1] * b + R[2] * c
        tau_y = R[3] * a + R[4] * b + R[5] * c
        ox, oy, oz = self._foot_xpos.tolist()
        return np.array([ox - (tau_y + oz * fx) / fz, oy + (tau_x - oz * fy) / fz])

    def _disturbance_forces(self, time_s: float) -> np.ndarray:
        """``m d`` at the middle of each physics step of the period starting at ``time_s``, shape (n_sub, 2).

        Evaluated for 256 periods at once while the calls follow one another
        period by period (the simulator's order); recomputed otherwise.
        """
        T = self.control_period_s
        k = self._chunk_k + 1  # the period after the last one, the common case
        if k < self._chunk_len and abs(self._chunk_t0 + k * T - time_s) <= self._time_tol_s:
            self._chunk_k = k
            return self._chunk[k]
        k = round((time_s - self._chunk_t0) / T) if self._chunk is not None else -1
        if not (0 <= k < self._chunk_len) or abs(self._chunk_t0 + k * T - time_s) > self._time_tol_s:
            self._chunk_t0 = float(time_s)
            offsets = self._h * (np.arange(self._n_sub) + 0.5)
            times = time_s + T * np.arange(256)[:, None] + offsets[None, :]
            self._chunk = self.disturbance.value(times) * self.params.mass_kg
            self._chunk_len = len(self._chunk)
            k = 0
        self._chunk_k = k
        return self._chunk[k]

    def advance(self, time_s: float, torque_Nm) -> PlantStep:
        m, d = self.model, self.data
        u = np.array(torque_Nm, dtype=float)
        self._ctrl[:2] = u
        dist = self._disturbance_forces(time_s)
        xfrc = self._xfrc
        xfrc[...] = dist[0]
        # the first physics step: its position and velocity stages ran at the end of the last call
        mujoco.mj_step2(m, d)
        # read at the start of the period: the first step's forward pass
        acc = self._com_acc.copy()
        cop = self.measured_cop()
        tilt = self.foot_tilt_rad()
        act = self._qfrc_act
        leg_force = float(act[self._slide_dof])
        hinge_torque = act[self._hinge_dofs].copy()
        if self._n_sub > 1:
            # the inner steps: nothing reads their sensors, and the CoM acceleration sensor costs a
            # post-constraint RNE pass per step; sensors feed nothing back, so the physics is unchanged
            opt = self._opt
            opt.disableflags = self._flags_quiet
            try:
                for k in range(1, self._n_sub):
                    xfrc[...] = dist[k]
                    mujoco.mj_step(m, d)
            finally:
                opt.disableflags = self._flags
        mujoco.mj_step1(m, d)  # the next step's position and velocity stages: the pose state() reads
        self._physics_steps += self._n_sub
        if abs(d.time - self._physics_steps * self._h) > 0.5 * self._h:
            # MuJoCo resets the state (and its clock) after a non-finite acceleration: report a fall
            self._diverged = True
        extra = {"cop_measured_m": cop, "foot_tilt_rad": tilt, "leg_force_N": leg_force, "ankle_joint_torque_Nm": hinge_torque}
        return PlantStep(u, cop, acc, extra)

    def report(self) -> dict:
        """Plant figures for ``metrics.json``: MuJoCo's warnings of this run under ``faults``."""
        n = int(sum(int(w.number) for w in self.data.warning))
        out = {"faults": {"mujoco_warnings": n}}
        if n and WARNINGS:
            out["mujoco_last_warning"] = WARNINGS[-1]
        return out

    def fall_reason(self) -> str | None:
        if self._diverged:
            return "physics diverged (MuJoCo: non-finite acceleration)"
        if not float(self._foot_xmat[8]) >= _COS_SURELY_UPRIGHT:
            tilt = self.foot_tilt_rad()
            if not math.isfinite(tilt) or tilt > TILT_FALL_RAD:
                return f"foot tilt {tilt:.3g} rad > {TILT_FALL_RAD} rad"
        z = float(self._com_xpos[2])
        if not math.isfinite(z) or z < HEIGHT_FALL_FRACTION * self.params.com_height_m:
            return f"CoM height {z:.3g} m < {HEIGHT_FALL_FRACTION} Zc"
        return None
