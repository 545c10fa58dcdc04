"""A humanoid on MuJoCo under the whole-body QP, seen by the simulator as one more LIPM plant.

The LIPM controllers are unchanged: :meth:`HumanoidPlant.state` returns the
measured whole-body CoM (``subtree_com`` of the root body, its velocity from
``mj_subtreeVel``; an unmodelled payload is left out, as a real robot's
kinematics would), and :meth:`HumanoidPlant.advance` turns the controller's
ankle torque into the ground CoP it demands (``p = -u / (m g)``: the
robot's LIPM has its ankle at the ground, ``plant.ankle_height_m = 0``, with
the robot's mass and standing CoM height, :attr:`HumanoidPlant.params`),
then runs the whole-body controller (:class:`~fri_mpc.wbc.formulation.WholeBodyQP`)
at the MuJoCo step (1 kHz by default) over the control period: one QP, the
torques to the motors, one ``mj_step``.

The world's disturbance ``d(t)``: a push component acts as the force
``m a`` on ``[humanoid] push_body`` (default the pelvis), at its CoM; the rest
(the paper's sinusoid, constants, steps) as ``m_i d`` on every body, i.e.
the force ``m d`` at the whole-body CoM with no moment about it.

What the LIPM leaves out is measured every period: the residual
``xdd - w2 (x - p_measured) - d_applied`` (``lipm_residual_mps2``, with the
CoM acceleration from the total external force, ``m xdd = F_contact +
F_applied``) and the total disturbance the controllers' estimator should
see, ``d_applied + residual`` (``disturbance_seen_mps2``).

Falls (:meth:`HumanoidPlant.fall_reason`): the pelvis below
``PELVIS_FALL_FRACTION`` of its standing height (the legs do not collide
with the floor, so a fallen robot would sink through it), a foot tilted
beyond ``TILT_FALL_RAD``, a diverged simulation; the simulator adds the DCM
test on the support polygon (the hull of the feet's contact points).
"""

from __future__ import annotations

import math
from dataclasses import replace
from types import MappingProxyType

import mujoco
import numpy as np

from ..config.settings import HumanoidSettings
from ..disturbance import Disturbance
from ..errors import ConfigError, ParameterError
from ..humanoid.posture import standing_posture
from ..humanoid.robot import (
    PACKAGED_MODELS,
    ContactParameters,
    RobotDescription,
    build_robot,
    check_joint_angles,
    locate_packaged_urdf,
)
from ..model import LIPMParameters
from ..paths import path_kind
from ..render.frames import FrameRecorder, VideoFrames
from ..stepping.support import SteppingSupport
from ..walking.feet import SoleFootstep
from ..walking.plan import FootstepPlan
from ..walking.schedule import WalkingSchedule
from ..wbc.formulation import WholeBodyQP
from ..wbc.gait import CommandedGait, Gait
from .base import PlantState, PlantStep
from .mujoco import install_warning_handler
from .registry import register_plant

#: falls: pelvis height as a fraction of its standing height; foot tilt from vertical [rad]
PELVIS_FALL_FRACTION = 0.7
TILT_FALL_RAD = 0.5
GRAVITY_MPS2 = 9.81
#: a DCM gain of the settling hold before time 0, in [1/s] (xi decays at this rate)
SETTLE_DCM_GAIN = 3.0


def robot_from_settings(settings, payload: bool = True) -> RobotDescription:
    """The robot of ``[humanoid]`` (ConfigError naming the key for a bad model, URDF or link)."""
    if settings.urdf:
        path = settings.urdf
        if path_kind(path, "humanoid.urdf") != "file":
            raise ConfigError("humanoid.urdf", path, "the path of an existing URDF file")
        feet, torso = (settings.left_foot_link, settings.right_foot_link), settings.torso_link
    else:
        path = str(locate_packaged_urdf(settings.model))
        _, feet, torso = PACKAGED_MODELS[settings.model]
        feet = (settings.left_foot_link, settings.right_foot_link) if settings.left_foot_link else feet
        torso = settings.torso_link or torso
    contact = ContactParameters(settings.timestep_s, settings.contact_timeconst_s, settings.contact_dampratio,
                                (0.9, 0.95, 0.001), settings.friction_coefficient)
    kg = settings.payload_kg if payload else 0.0
    return build_robot(path, tuple(feet), torso, contact, float(kg), tuple(float(v) for v in settings.payload_offset_m),
                       sole_points_m=settings.sole_points_m)


def walking_feet(settings):
    """The :class:`~fri_mpc.walking.feet.RobotFeet` of the ``[humanoid]`` robot standing (what ``reference.feet =
    'humanoid'`` lays a plan on, on every engine)."""
    from ..humanoid.posture import walking_feet as feet_of

    robot = robot_from_settings(settings, payload=False)
    return feet_of(robot, standing_posture(robot, settings.knee_angle_rad))


class HumanoidPlant:
    """The humanoid behind the :class:`~fri_mpc.plants.base.Plant` protocol.

    Parameters
    ----------
    settings:
        The ``[humanoid]`` settings (robot, contact, WBC weights and gains).
    disturbance:
        ``d(t)``: pushes on ``settings.push_body``, the rest at the CoM.
    control_period_s:
        Period of :meth:`advance`, in [s]: a whole number of MuJoCo steps.
    """

    engine = "humanoid"
    contact_name = "humanoid_wbc"
    can_walk = True
    # per foot, one column each: a 2-column signal is per axis (its columns are named _x and _y in log.csv)
    extra_signals = MappingProxyType({"cop_measured_m": 2, "foot_tilt_rad": 1,
                                      "foot_force_left_N": 1, "foot_force_right_N": 1,
                                      "foot_held_left": 1, "foot_held_right": 1,
                                      "lipm_residual_mps2": 2,
                                      "disturbance_seen_mps2": 2, "disturbance_applied_mps2": 2})

    @classmethod
    def from_context(cls, ctx) -> HumanoidPlant:
        """The registry's factory: refuses a ``[plant]`` or ``[support]`` that is not this robot's LIPM."""
        plant = cls(ctx.settings, ctx.disturbance, ctx.control_period_s)
        if isinstance(ctx.support, WalkingSchedule):
            plant.walk(ctx.support.plan)
        elif isinstance(ctx.support, SteppingSupport):
            plant.step_on(ctx.support)
        plant.check_lipm(ctx.params, ctx.support.polygon_at(0.0))
        start = np.asarray(ctx.plant.initial_com_m, dtype=float)
        if np.linalg.norm(start - plant.posture.com_m[:2]) > 0.01:
            raise ConfigError("plant.initial_com_m", start.tolist(),
                              f"the humanoid's standing CoM {plant.posture.com_m[:2].round(4).tolist()} (within 1 cm)")
        if np.any(np.asarray(ctx.plant.initial_com_velocity_mps, dtype=float) != 0.0):
            raise ConfigError("plant.initial_com_velocity_mps", list(ctx.plant.initial_com_velocity_mps),
                              "[0, 0] on the humanoid (it starts standing)")
        return plant

    def check_lipm(self, params: LIPMParameters, polygon) -> None:
        """ConfigError unless ``params`` and ``polygon`` are the robot's (mass and CoM height within 1 %,
        the ankle at the ground, the polygon the hull of the feet's contact points within 1 mm)."""
        mine = self.params
        for key, theirs, ours in (("plant.mass_kg", params.mass_kg, mine.mass_kg),
                                  ("plant.com_height_m", params.com_height_m, mine.com_height_m),
                                  ("plant.gravity_mps2", params.gravity_mps2, mine.gravity_mps2)):
            if abs(theirs - ours) > 0.01 * ours:
                raise ConfigError(key, theirs, f"the humanoid's own value {ours:.4f} within 1 % (its LIPM)")
        if params.ankle_height_m != 0.0:
            raise ConfigError("plant.ankle_height_m", params.ankle_height_m, "0 on the humanoid (p = -u / (m g))")
        theirs = np.asarray(getattr(polygon, "vertices_m", np.zeros((0, 2))))
        ours = self.support.vertices_m
        far = theirs.shape != ours.shape or max(
            float(np.min(np.linalg.norm(theirs - v, axis=1))) for v in ours) > 1e-3
        if far:
            raise ConfigError("support.vertices_m", np.round(theirs, 4).tolist(),
                              f"the hull of the humanoid's contact points {np.round(ours, 4).tolist()} (kind = 'polygon')")

    def __init__(self, settings, disturbance: Disturbance, control_period_s: float) -> None:
        self.settings = settings
        self.robot = robot_from_settings(settings)
        self.nominal = robot_from_settings(settings, payload=False) if settings.payload_kg > 0 else self.robot
        m = self.robot.model
        # the compiled model is shared (build_robot caches it): every plant sets the option it runs with
        m.opt.noslip_iterations = settings.noslip_iterations
        try:
            self.push_body = m.body(settings.push_body).id
        except KeyError:
            names = [m.body(i).name for i in range(1, min(m.nbody, 6))]
            raise ConfigError("humanoid.push_body", settings.push_body, f"a body of the robot (e.g. {names})") from None
        check_joint_angles(self.nominal, settings.joint_angles_rad)
        self.posture = standing_posture(self.nominal, settings.knee_angle_rad, settings.joint_angles_rad)
        n = round(control_period_s / settings.timestep_s)
        if n < 1 or abs(n * settings.timestep_s - control_period_s) > 1e-9 * control_period_s:
            raise ConfigError("humanoid.timestep_s", settings.timestep_s,
                              f"a divisor of simulation.control_period_s = {control_period_s:g} s")
        self._n_sub = n
        self.control_period_s = float(control_period_s)
        #: the robot's LIPM: its mass (without a payload), its standing CoM height, the ankle at the ground
        self.params = LIPMParameters(self.nominal.mass_kg, float(self.posture.com_m[2]), GRAVITY_MPS2, 0.0)
        self.support = self.posture.support
        self.disturbance_at_com = replace(disturbance, pushes=())
        self.pushes = Disturbance(pushes=disturbance.pushes)
        install_warning_handler()
        self.data = mujoco.MjData(m)
        self.data_nominal = mujoco.MjData(self.nominal.model) if self.nominal is not self.robot else self.data
        g = self.params.gravity_mps2
        self.qp = WholeBodyQP(self.nominal, settings, self.posture.qpos, self.params.com_height_m,
                              self.params.omega2, self.params.mass_kg, g)
        self._body_mass = m.body_mass.copy()
        self._edge_offsets = np.arange(4)  # condim 3, pyramidal: 4 edges per contact
        self._dist_t0, self._dist_chunk = -1e30, None
        self._xfrc_sum = np.zeros(2)
        #: the chunk's sample whose forces xfrc_applied holds (None: to be written)
        self._xfrc_sample: int | None = None
        self._clock = self._cpu_clock = None
        #: with :meth:`time_phases` on: (QP build, QP solve, MuJoCo step) per WBC step, in [ns], wall time
        #: (``perf_counter_ns``) then the thread's CPU time (``thread_time_ns``)
        self.timings_ns: list[tuple[int, int, int]] = []
        #: with :meth:`time_phases` on: the time between the starts of successive :meth:`advance` calls, the
        #: whole loop's period (controller, sensors, log included), in [ns], (wall, thread CPU)
        self.periods_ns: list[tuple[int, int]] = []
        self._entered = None
        self._mass_total = float(np.sum(self._body_mass))
        self._pelvis_height = float(self.posture.qpos[2])
        self._residuals: list[np.ndarray] = []
        self._video: FrameRecorder | None = None
        #: the walk's gait (None: standing); the feet's measured normal forces of the last MuJoCo step [N]
        self.gait: Gait | None = None
        self._foot_force = np.zeros(2)
        #: bumped whenever the controller model's kinematics change (``mj_step1`` on it, or a sync): the measured
        #: CoM (``mj_subtreeVel``) is computed once per state, not by each of its three readers
        self._kin = 0
        self._com_kin = -1
        self._com = (np.zeros(3), np.zeros(3))
        self._tilt_index = tuple(int(b) for b in self.robot.foot_bodies)
        self._feet_index = np.array(self.nominal.foot_bodies, dtype=np.intp)
        self._sole_local = self.nominal.contact_points_m.mean(axis=1)  # (2, 3): each foot's mean contact point
        self._geom_foot = np.full(m.ngeom, -1, dtype=np.intp)
        for i, b in enumerate(self.robot.foot_bodies):
            self._geom_foot[(m.geom_bodyid == b) & (m.geom_contype > 0)] = i
        self._place()

    def walk(self, plan: FootstepPlan) -> None:
        """Walk ``plan`` from the next reset on: its soles must be this robot's (``reference.feet = 'humanoid'``),
        its standing feet where the robot's stand (checked by :meth:`check_lipm` through the polygon at time 0)."""
        if not all(isinstance(f, SoleFootstep) for f in plan.footsteps):
            raise ConfigError("reference.feet", "nao", "'humanoid' on plant.engine = 'humanoid' (the plan's soles "
                              "and foot spacing must be the robot's)")
        self._check_step_height()
        self.gait = Gait(plan, 0.0, self.settings.step_height_m)

    def step_on(self, schedule: SteppingSupport) -> None:
        """Step where the controller says from the next reset on (``[stepping] enabled = true``): the swings are
        ``schedule``'s footstep commands (:class:`~fri_mpc.wbc.gait.CommandedGait`), the same schedule the
        controller plans on and the simulator's fall test reads."""
        self._check_step_height()
        self.gait = CommandedGait(schedule, 0.0, self.settings.step_height_m)

    def _check_step_height(self) -> None:
        from ..humanoid.posture import leg_geometry

        top = 0.25 * leg_geometry(self.nominal, self.posture)["standing_m"]
        if self.settings.step_height_m > top:
            raise ConfigError("humanoid.step_height_m", self.settings.step_height_m,
                              f"at most {top:.3f} m (a quarter of the standing hip-to-ankle distance)")

    def _place(self) -> None:
        """The standing posture at rest, not settled, MjData after ``mj_step1`` (what :meth:`reset` starts from)."""
        m, d = self.robot.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self.posture.qpos
        self._xfrc_sample = None  # mj_resetData zeroed xfrc_applied
        self._step1()
        self._sync_nominal()
        self._steps = 0
        self._diverged = False

    # -- helpers -----------------------------------------------------------------

    def _step1(self) -> None:
        """``mj_step1`` on the plant's data (a new state for the controller model too when it is the same data)."""
        mujoco.mj_step1(self.robot.model, self.data)
        if self.data_nominal is self.data:
            self._kin += 1

    def _sync_nominal(self) -> None:
        """The controller's model (no payload) at the true joint state: positions and velocities stages."""
        if self.data_nominal is self.data:
            return
        dn, d = self.data_nominal, self.data
        dn.qpos[:] = d.qpos
        dn.qvel[:] = d.qvel
        mujoco.mj_fwdPosition(self.nominal.model, dn)
        mujoco.mj_fwdVelocity(self.nominal.model, dn)
        self._kin += 1

    def _wbc_step(self, cop_demand_m: np.ndarray, clock=None, cpu=None) -> None:
        """One QP on the state of ``mj_step1``, the torques to the motors; with ``clock`` and ``cpu`` (timed
        phases) the times between the build and the solve are left in ``_t_built``."""
        self._sync_nominal()
        self.qp.update(self.data_nominal, cop_demand_m, *self._measured_com())
        if clock is not None:
            self._t_built = (clock(), cpu())
        self.data.ctrl[:] = self.qp.solve()

    def _measured_com(self) -> tuple[np.ndarray, np.ndarray]:
        """The controllers' CoM position and velocity (world, x y z), without the payload (computed once per state:
        the caller must not write into them)."""
        if self._com_kin != self._kin:
            dn = self.data_nominal
            mujoco.mj_subtreeVel(self.nominal.model, dn)
            root = self.nominal.root_body
            self._com = (dn.subtree_com[root].copy(), dn.subtree_linvel[root].copy())
            self._com_kin = self._kin
        return self._com

    def _normal_forces(self, con=None) -> np.ndarray | None:
        """Each contact's normal force of the last ``mj_step2`` (its pyramid edges summed), in [N]; None without
        contact. ``con``: ``data.contact`` if already read (each read builds its arrays anew)."""
        d = self.data
        n = d.ncon
        if n == 0:
            return None
        adr = (d.contact if con is None else con).efc_address
        a0 = int(adr[0])
        if int(adr[-1]) - a0 == 4 * (n - 1):  # MuJoCo lays the contacts' rows last, in order: one slice
            return d.efc_force[a0 : a0 + 4 * n].reshape(n, 4).sum(axis=1)
        return d.efc_force[adr[:, None] + self._edge_offsets].sum(axis=1)

    def _foot_forces(self, fn: np.ndarray | None = None, con=None) -> None:
        """Each foot's normal contact force of the last ``mj_step2`` (the pyramid edges summed), in [N];
        ``fn``: :meth:`_normal_forces` if already read, ``con``: ``data.contact`` if already read."""
        out = self._foot_force
        out[:] = 0.0
        if fn is None:
            fn = self._normal_forces()
        if fn is None:
            return
        # a contact's foot (-1: none) shifted by one: bin 0 collects the contacts of no foot
        foot = self._geom_foot[(self.data.contact if con is None else con).geom].max(axis=1)
        out[:] = np.bincount(foot + 1, fn, 3)[1:]

    def _gait_update(self, time_s: float) -> None:
        """The gait's modes at ``time_s``, from the feet's forces and the controller model's foot frames."""
        dn = self.data_nominal
        feet = self._feet_index
        pos = dn.xpos[feet]
        xm = dn.xmat[feet]
        # the soles: the mean contact point of each foot (in its frame, then the world), xy
        soles = pos[:, :2] + np.einsum("fij,fj->fi", xm.reshape(2, 3, 3)[:, :2, :], self._sole_local)
        self.gait.update(time_s, self._foot_force, pos, np.arctan2(xm[:, 3], xm[:, 0]), self.qp.contacts.held, soles)
        self.qp.gait = self.gait

    def measured_cop(self, fn: np.ndarray | None = None, con=None) -> np.ndarray:
        """Ground CoP of MuJoCo's contact forces of the last step, in [m] (NaN without contact).

        With the pyramidal cone a contact's normal force is the sum of its
        ``2 (condim - 1)`` pyramid-edge forces (MuJoCo's ``mj_contactForce``
        does the same sum); every contact is a sphere on the floor, its
        normal vertical, its point on the floor plane, so the CoP is the
        normal-force-weighted mean of the contact points. ``fn``: :meth:`_normal_forces` if already read,
        ``con``: ``data.contact`` if already read.
        """
        if fn is None:
            fn = self._normal_forces()
        if fn is None:
            return np.full(2, np.nan)
        if con is None:
            con = self.data.contact
        total = float(fn.sum())
        if not total > 0.0:
            return np.full(2, np.nan)
        return fn @ con.pos[:, :2] / total

    def foot_tilt_rad(self) -> float:
        """The larger angle of the feet's soles from horizontal now, in [rad]."""
        # a sole's tilt is acos of its normal's z (R[2, 2]); acos falls: the larger tilt
        xmat = self.data.xmat
        zz = float(min(xmat[self._tilt_index[0], 8], xmat[self._tilt_index[1], 8]))
        return math.acos(min(1.0, max(-1.0, zz)))

    def _disturbance_index(self, time_s: float) -> int:
        """The sample of ``time_s`` in the disturbance's chunk, evaluated 1024 MuJoCo steps at a time: ``d`` at the
        CoM, the push acceleration, the CoM's disturbance acceleration ``d + a_push m / M`` and whether a sample
        equals the one before it (``xfrc_applied`` is then left as it is)."""
        h = self.settings.timestep_s
        k = round((time_s - self._dist_t0) / h)
        if not 0 <= k < 1024 or abs(self._dist_t0 + k * h - time_s) > 1e-6 * h:
            self._dist_t0, k = float(time_s), 0
            times = time_s + h * np.arange(1024)
            d_com, a_push = self.disturbance_at_com.value(times), self.pushes.value(times)
            same = np.zeros(1024, dtype=bool)
            same[1:] = np.all((d_com[1:] == d_com[:-1]) & (a_push[1:] == a_push[:-1]), axis=1)
            total = d_com + a_push * (self.params.mass_kg / self._mass_total)
            self._dist_chunk = (d_com, a_push, total, same)
            self._xfrc_sample = None  # a new chunk: its first sample is written
        return k

    def _disturbance_at(self, time_s: float) -> tuple[np.ndarray, np.ndarray]:
        """``(d at the CoM, push acceleration)`` at ``time_s``."""
        k = self._disturbance_index(time_s)
        return self._dist_chunk[0][k], self._dist_chunk[1][k]

    def _apply_disturbance(self, time_s: float) -> np.ndarray:
        """Set ``xfrc_applied`` for a step at ``time_s``; the disturbance acceleration of the CoM [m/s^2].

        A sample equal to the last one written (the common case: no push, or
        a constant one) leaves ``xfrc_applied`` as it is."""
        k = self._disturbance_index(time_s)
        d_com, a_push, total, same = self._dist_chunk
        last = self._xfrc_sample
        if not (last is not None and (k == last or (k == last + 1 and same[k]))):
            xfrc = self.data.xfrc_applied
            np.multiply(self._body_mass[:, None], d_com[k], out=xfrc[:, :2])
            xfrc[self.push_body, :2] += a_push[k] * self.params.mass_kg
            self._xfrc_sum = xfrc[:, :2].sum(axis=0)  # the applied force, for the CoM acceleration
        self._xfrc_sample = k
        return total[k]

    # -- the Plant protocol -------------------------------------------------------

    def reset(self, com_m, com_velocity_mps) -> None:
        """Standing posture, settled under the WBC for ``settle_s`` (the CoM held above the feet), then time 0.

        The CoM starts where the posture puts it (above the middle of the
        feet): ``com_m`` must be within 1 cm of it, and the velocity zero.
        """
        com = np.asarray(com_m, dtype=float)
        if np.linalg.norm(com - self.posture.com_m[:2]) > 0.01:
            raise ParameterError("plant.initial_com_m", com.round(4).tolist(),
                                 f"the humanoid's standing CoM {self.posture.com_m[:2].round(4).tolist()} (within 1 cm)")
        if np.any(np.asarray(com_velocity_mps, dtype=float) != 0.0):
            raise ParameterError("plant.initial_com_velocity_mps", list(com_velocity_mps), "[0, 0] on the humanoid")
        m, d = self.robot.model, self.data
        self.qp.gait = None  # settling stands on both feet; the walk's gait takes over at time 0
        self._place()
        w = self.params.omega
        target = self.posture.com_m[:2]
        for _ in range(round(self.settings.settle_s / self.settings.timestep_s)):
            c, v = self._measured_com()
            xi = c[:2] + v[:2] / w
            self._wbc_step(xi + SETTLE_DCM_GAIN / w * (xi - target))
            mujoco.mj_step2(m, d)
            self._step1()
            self._sync_nominal()
        d.time = 0.0
        self._step1()
        self._sync_nominal()
        if self.gait is not None:
            # the swing lands the foot frame at the height it settled at (the contact's own compression)
            self.gait.foot_height_m = float(np.mean(self.data_nominal.xpos[list(self.nominal.foot_bodies), 2]))
            self.gait.reset()
            self._foot_forces()
        self._steps = 0
        self._diverged = False
        self._residuals = []
        self.qp.failures = 0
        if self._video is not None:
            self._video.clear()

    def state(self) -> PlantState:
        c, v = self._measured_com()
        return PlantState(c[:2], v[:2])

    def advance(self, time_s: float, torque_Nm) -> PlantStep:
        m, d = self.robot.model, self.data
        u = np.array(torque_Nm, dtype=float)
        cop_demand = -u / self.params.weight_N  # ground_cop_from_torque with h_a = 0
        h = self.settings.timestep_s
        clock, cpu = self._clock, self._cpu_clock
        x = self._measured_com()[0]
        if clock is not None:
            entered = (clock(), cpu())
            if self._entered is not None:
                self.periods_ns.append((entered[0] - self._entered[0], entered[1] - self._entered[1]))
            self._entered = entered
        gait = self.gait
        for k in range(self._n_sub):
            t = time_s + k * h
            dist = self._apply_disturbance(t)
            if gait is not None:
                self._gait_update(t)
            if k == 0 and self._video is not None and self._video.due(time_s):
                self._record_frame(time_s)
            if clock is not None:
                t0, c0 = clock(), cpu()
                self._wbc_step(cop_demand, clock, cpu)
                t1, c1 = self._t_built
                t2, c2 = clock(), cpu()
                mujoco.mj_step2(m, d)
                t3, c3 = clock(), cpu()
            else:
                self._wbc_step(cop_demand)
                mujoco.mj_step2(m, d)
            # this step's contact forces: the feet's (the gait's contact test), and at the start of the period the CoP
            con = d.contact if (gait is not None or k == 0) and d.ncon else None
            fn = self._normal_forces(con) if con is not None else None
            if gait is not None:
                self._foot_forces(fn, con)
            if k == 0:
                cop = self.measured_cop(fn, con)
                acc = (d.qfrc_constraint[:2] + self._xfrc_sum) / self._mass_total
                d_applied = dist
                tilt = self.foot_tilt_rad()
                if gait is None:
                    self._foot_forces(fn, con)
                feet = (self._foot_force.copy(), self.qp.contacts.held.astype(float))
            if clock is not None:
                t4, c4 = clock(), cpu()
                self._step1()
                t5, c5 = clock(), cpu()
                self.timings_ns.append((t1 - t0, t2 - t1, (t3 - t2) + (t5 - t4),
                                        c1 - c0, c2 - c1, (c3 - c2) + (c5 - c4)))
            else:
                self._step1()
        self._steps += self._n_sub
        if abs(d.time - self._steps * h) > 0.5 * h:
            self._diverged = True  # MuJoCo resets the state after a non-finite acceleration
        residual = acc - self.params.omega2 * (x[:2] - cop) - d_applied
        self._residuals.append(residual)
        u_applied = -self.params.weight_N * cop
        extra = {"cop_measured_m": cop, "foot_tilt_rad": tilt,
                 "foot_force_left_N": feet[0][0], "foot_force_right_N": feet[0][1],
                 "foot_held_left": feet[1][0], "foot_held_right": feet[1][1],
                 "lipm_residual_mps2": residual,
                 "disturbance_seen_mps2": d_applied + residual, "disturbance_applied_mps2": d_applied}
        return PlantStep(u_applied, cop, acc, extra)

    def time_phases(self, on: bool = True) -> None:
        """Record the cost of each WBC step's phases in :attr:`timings_ns` (``benchmarks/humanoid_speed.py``)."""
        import time

        self._clock = time.perf_counter_ns if on else None
        self._cpu_clock = time.thread_time_ns
        self.timings_ns = []
        self.periods_ns = []
        self._entered = None

    def report(self) -> dict:
        """Plant figures for ``metrics.json``: QP counts and failures, contact changes, MuJoCo warnings."""
        qp = self.qp
        n = int(sum(int(w.number) for w in self.data.warning))
        out = {"faults": {"mujoco_warnings": n, "wbc_qp_failures": int(qp.failures)},
               "wbc": {"solves": int(qp.solves), "kkt_solves": int(qp.kkt_solves), "daqp_solves": int(qp.daqp_solves),
                       "kkt_active_set_solves": int(qp.kkt_active_solves),
                       "daqp_iterations_max": int(max(qp.iterations, default=0)),
                       "contact_changes": int(qp.contacts.changes), "unheld_steps": int(qp.contacts.unheld_steps)}}
        if self.gait is not None:
            out["walking"] = self.gait.figures()
        return out

    def residual_figures(self) -> dict[str, float]:
        """RMS and max of the LIPM residual's norm over every period so far, in [m/s^2] (metrics.json has the
        error window's, from the log)."""
        r = np.linalg.norm(np.array(self._residuals), axis=1) if self._residuals else np.zeros(0)
        r = r[np.isfinite(r)]
        return {"rms_mps2": float(np.sqrt(np.mean(r * r))) if r.size else float("nan"),
                "max_mps2": float(r.max()) if r.size else float("nan")}

    def fall_reason(self) -> str | None:
        if self._diverged:
            return "physics diverged (MuJoCo: non-finite acceleration)"
        z = float(self.data.qpos[2])
        if not math.isfinite(z) or z < PELVIS_FALL_FRACTION * self._pelvis_height:
            return f"pelvis height {z:.3g} m < {PELVIS_FALL_FRACTION} of standing"
        tilt = self.foot_tilt_rad()
        if tilt > TILT_FALL_RAD:
            return f"foot tilt {tilt:.3g} rad > {TILT_FALL_RAD} rad"
        return None

    # -- the VideoSource protocol (fri_mpc.render) ---------------------------

    #: the body the video's camera follows
    video_body = "pelvis"

    def record_video(self, fps: float) -> None:
        """Keep ``qpos`` and the push on ``push_body`` ``fps`` times per simulated second, from the next reset on."""
        self._video = FrameRecorder(fps)
        self.video_body = self.robot.model.body(self.robot.root_body).name

    def _record_frame(self, time_s: float) -> None:
        """The frame of the period starting at ``time_s``: the pose, and the push force at the pushed body's CoM."""
        force = np.zeros(3)
        force[:2] = self._disturbance_at(time_s)[1] * self.params.mass_kg
        self._video.add(time_s, self.data.qpos, force, self.data.xipos[self.push_body])

    def video_frames(self) -> VideoFrames:
        return (self._video or FrameRecorder(1.0)).frames()

    def video_model(self) -> mujoco.MjModel:
        """A copy of the plant's model, its floor given a visible size and a dark grey (the overlays are light).

        The compiled model keeps no spec to add a sky or a chequer to, so
        only what a compiled model can change is changed: the floor's drawn
        size and colour, and a headlight a little brighter. ``qpos`` is laid
        out as in the plant's model.
        """
        import copy

        model = copy.deepcopy(self.robot.model)
        floor = model.geom("floor").id
        model.geom_size[floor] = [5.0, 5.0, 0.1]  # a plane collides everywhere; its size is only what is drawn
        model.geom_rgba[floor] = [0.30, 0.32, 0.36, 1.0]
        model.vis.headlight.diffuse[:] = [0.7, 0.7, 0.7]
        model.vis.headlight.ambient[:] = [0.25, 0.25, 0.25]
        return model


register_plant("humanoid", HumanoidSettings, HumanoidPlant.from_context, can_walk=HumanoidPlant.can_walk,
               summary="a humanoid (the Unitree G1) on MuJoCo under a whole-body QP ([humanoid])")
