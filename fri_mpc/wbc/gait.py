"""The feet's gait on a footstep plan: which foot is in stance, the swing foot's reference, landings.

A :class:`Gait` follows the single-support phases of a
:class:`~fri_mpc.walking.plan.FootstepPlan` (phase ``SSP_k``: footstep
``f_{k-1}`` swings to ``f_{k+1}``) and keeps, per foot, one of three modes:

- ``STANCE``: its contact forces exist (the QP's pyramid coefficients are
  free, bounded below by zero) and it is held while every contact point
  touches (:class:`~fri_mpc.wbc.contacts.ContactState`);
- ``SWING``: from the planned lift-off (the start of ``SSP_k``; later if the
  other foot has not landed yet, counted in ``delayed_liftoffs``) its
  coefficients are fixed at zero and the swing-foot task
  (:class:`~fri_mpc.wbc.tasks.SwingFootTask`) tracks :meth:`SwingProfile.at`
  from the measured lift-off pose to the planned landing pose;
- ``LANDING``: at the planned touchdown (or earlier, when the foot already
  carries a contact force: an **early** landing) its contact forces exist
  again and the swing task holds it on the landing pose, lowered at
  :data:`LOWER_SPEED_MPS` while it carries no force (a **late** landing when
  that lasts beyond :data:`LATE_TOLERANCE_S`), until every contact point
  touches: then it is in ``STANCE``.

Lift-off and landing are detected from the foot's measured contact force
(MuJoCo's, :meth:`Gait.update`): a swinging foot is *off* once its force is
below :data:`CONTACT_FORCE_N`, *landed* once above it.

Swing profile (:class:`SwingProfile`), with ``s = (t - t_lo) / T`` over
the single support ``T``: the horizontal position and the yaw follow the
minimum-jerk blend ``q(s) = 10 s^3 - 15 s^4 + 6 s^5`` (zero velocity and
acceleration at both ends), the height adds the bump
``h 64 s^3 (1 - s)^3`` (zero at both ends with its first two derivatives,
``h`` at ``s = 1/2``): the foot leaves and touches down with zero velocity
and acceleration.

Also measured here: the slip of every stance (the largest horizontal
displacement of the sole, the mean of its contact points, from where its stance began, while held) and the landing
error of every step (the held foot's position against the plan's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..walking.plan import FootstepPlan

STANCE, SWING, LANDING = 0, 1, 2
#: a foot carrying more normal force than this is in contact, in [N]
CONTACT_FORCE_N = 1.0
#: a contact force this long before the planned touchdown is an early landing, in [s]; the profile's last 20 ms
#: descend ``64 (0.02 / T)^3 h``, 0.06 mm for the G1 walks' 0.7 s and 4 cm: a touch within them is on time
EARLY_TOLERANCE_S = 0.02
#: no contact force this long after the planned touchdown is a late landing, in [s]
LATE_TOLERANCE_S = 0.02
#: a late foot's reference goes down at this speed until it touches, in [m/s]
LOWER_SPEED_MPS = 0.05


def _blend(s: float) -> tuple[float, float, float]:
    """Minimum-jerk blend ``q(s)`` and its first two derivatives in ``s``."""
    s2 = s * s
    return (s2 * s * (10.0 - 15.0 * s + 6.0 * s2), 30.0 * s2 * (1.0 - s) ** 2, 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s))


def _bump(s: float) -> tuple[float, float, float]:
    """``64 s^3 (1 - s)^3`` and its first two derivatives in ``s``."""
    u = s * (1.0 - s)
    du = 1.0 - 2.0 * s
    return 64.0 * u ** 3, 192.0 * u * u * du, 192.0 * (2.0 * u * du * du - 2.0 * u * u)


@dataclass(frozen=True)
class SwingProfile:
    """One swing: ``start`` and ``end`` poses ``(x, y, z, yaw)`` of the foot frame, in [m] and [rad]."""

    start_s: float
    duration_s: float
    start: tuple[float, float, float, float]
    end: tuple[float, float, float, float]
    height_m: float

    def at(self, time_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float, float]:
        """``(position, velocity, acceleration, yaw, yaw rate, yaw acceleration)`` at ``time_s`` (held at the ends)."""
        T = self.duration_s
        s = min(max((time_s - self.start_s) / T, 0.0), 1.0)
        q, dq, ddq = _blend(s)
        b, db, ddb = _bump(s)
        p0, p1 = np.array(self.start[:3]), np.array(self.end[:3])
        delta = p1 - p0
        pos = p0 + q * delta
        vel = dq / T * delta
        acc = ddq / (T * T) * delta
        pos[2] += self.height_m * b
        vel[2] += self.height_m * db / T
        acc[2] += self.height_m * ddb / (T * T)
        dyaw = math.remainder(self.end[3] - self.start[3], 2.0 * math.pi)
        return pos, vel, acc, self.start[3] + q * dyaw, dq / T * dyaw, ddq / (T * T) * dyaw


class RetargetedSwing:
    """A :class:`SwingProfile` whose landing moves during the swing, its reference smooth through every move.

    Each move of the landing by ``delta`` at ``t_j`` adds ``q(s_j) delta``
    to the horizontal reference, ``s_j = (t - t_j) / (t_end - t_j)`` (the
    minimum-jerk blend over what is left of the swing): zero with its first
    two derivatives at ``t_j``, the whole move at touchdown. The reference
    (position, velocity, acceleration) stays continuous however often the
    landing moves, and ends on the last landing at the same touchdown.
    """

    def __init__(self, base: SwingProfile) -> None:
        self.base = base
        self.start_s = base.start_s
        self.duration_s = base.duration_s
        self.start = base.start
        self.end = base.end
        self._t: list[float] = []
        self._delta: list[tuple[float, float]] = []

    def retarget(self, time_s: float, landing_xy) -> None:
        """The landing moves to ``landing_xy`` (the foot frame's x, y in [m]) at ``time_s``."""
        end_s = self.start_s + self.duration_s
        dx, dy = float(landing_xy[0]) - self.end[0], float(landing_xy[1]) - self.end[1]
        if dx == 0.0 and dy == 0.0:
            return
        # a move in the last instant of the swing cannot be blended: it jumps (the foot lands where it can)
        self._t.append(min(float(time_s), end_s - 1e-6))
        self._delta.append((dx, dy))
        self.end = (float(landing_xy[0]), float(landing_xy[1]), *self.end[2:])

    def at(self, time_s: float):
        pos, vel, acc, yaw, wz, az = self.base.at(time_s)
        if self._t:
            end_s = self.start_s + self.duration_s
            tj = np.asarray(self._t)
            T = end_s - tj
            s = np.clip((time_s - tj) / T, 0.0, 1.0)
            s2 = s * s
            q = s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
            dq = 30.0 * s2 * (1.0 - s) ** 2 / T
            ddq = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (T * T)
            d = np.asarray(self._delta)
            pos = pos.copy()
            vel = vel.copy()
            acc = acc.copy()
            pos[:2] += q @ d
            vel[:2] += dq @ d
            acc[:2] += ddq @ d
        return pos, vel, acc, yaw, wz, az


@dataclass(frozen=True)
class PlannedSwing:
    """Step ``k`` of the plan: which foot swings when, and where it lands."""

    step: int
    foot: int
    start_s: float
    end_s: float
    landing: tuple[float, float, float]  # x, y, yaw of the foot frame


def _planned_swings(plan: FootstepPlan) -> tuple[PlannedSwing, ...]:
    """A footstep plan's swings: the foot that lands in each single support, its times and its landing pose."""
    f = plan.footsteps
    swings = []
    for ph in plan.phases:
        if ph.kind == "single":
            k = ph.index // 2 + 1  # SSP_k is phase 2k - 1
            land = f[k + 1]
            swings.append(PlannedSwing(k, 0 if land.side == "left" else 1, ph.start_s, ph.end_s,
                                       (land.position_m[0], land.position_m[1], land.yaw_rad)))
    return tuple(swings)


class Gait:
    """Per-foot modes, the swing reference and the walking figures over one run (module docstring).

    ``plan``: the footstep plan; ``foot_height_m``: the height of the foot
    frames above the floor when the soles are flat on it; ``step_height_m``:
    the swing's bump. Feet are indexed 0 (left), 1 (right).
    """

    def __init__(self, plan: FootstepPlan | None, foot_height_m: float, step_height_m: float) -> None:
        self.plan = plan
        self.foot_height_m = float(foot_height_m)
        self.step_height_m = float(step_height_m)
        #: the plan's swings, one per single support (none without a plan: :class:`CommandedGait`)
        self.swings = () if plan is None else _planned_swings(plan)
        self.reset()

    def reset(self) -> None:
        self.mode = [STANCE, STANCE]
        self.enabled = np.ones(2, dtype=bool)
        self._next = 0
        self._active: list[tuple[PlannedSwing, SwingProfile] | None] = [None, None]
        self._landing_time = [0.0, 0.0]
        self._late_counted = [False, False]
        #: the swing reference of the foot that has one (else None): (foot, pos, vel, acc, yaw, yaw rate, yaw acc)
        self.reference = None
        self.early_landings = 0
        self.late_landings = 0
        #: lift-offs postponed because the other foot had not landed yet
        self.delayed_liftoffs = 0
        self.liftoff_delays_s: list[float] = []
        self._awaiting_liftoff = [None, None]
        #: per step: (step, foot, planned x, y, yaw, landed x, y, yaw, contact time, planned touchdown)
        self.landings: list[tuple] = []
        self._contact_time = [None, None]
        #: per stance: (foot, start time, largest horizontal displacement of the sole while held [m])
        self.stances: list[list] = []
        self._stance_origin: list[np.ndarray | None] = [None, None]
        self._stance_row: list[list | None] = [None, None]

    def heading_rad(self, foot_yaws: np.ndarray) -> float:
        """The yaw the pelvis and torso hold: the circular mean of the feet's (reference) yaws."""
        yaws = list(foot_yaws)
        if self.reference is not None:
            yaws[self.reference[0]] = self.reference[4]
        return math.atan2(math.sin(yaws[0]) + math.sin(yaws[1]), math.cos(yaws[0]) + math.cos(yaws[1]))

    def update(self, time_s: float, foot_force_N: np.ndarray, foot_pos_m: np.ndarray, foot_yaw_rad: np.ndarray,
               held: np.ndarray, sole_xy_m: np.ndarray) -> None:
        """Advance the modes to ``time_s`` from the feet's measured normal forces, frame positions, yaws,
        whether the QP held them at the last step and where their soles are (the mean of each foot's contact
        points, ``(2, 2)``); set :attr:`enabled` and :attr:`reference`."""
        self._begin_swing(time_s, foot_pos_m, foot_yaw_rad)
        self.reference = None
        for i in range(2):
            mode = self.mode[i]
            loaded = foot_force_N[i] > CONTACT_FORCE_N
            if mode == SWING:
                sw, prof = self._active[i]
                end_s = prof.start_s + prof.duration_s
                if self._awaiting_liftoff[i] is not None and not loaded:
                    self.liftoff_delays_s.append(time_s - self._awaiting_liftoff[i])
                    self._awaiting_liftoff[i] = None
                descending = time_s >= prof.start_s + 0.5 * prof.duration_s
                if loaded and descending and self._awaiting_liftoff[i] is None:
                    self._contact_time[i] = time_s
                    if time_s < end_s - EARLY_TOLERANCE_S:
                        self.early_landings += 1
                    self.mode[i] = mode = LANDING
                elif time_s >= end_s - 1e-9:
                    self.mode[i] = mode = LANDING
            if mode == LANDING:
                sw, prof = self._active[i]
                end_s = prof.start_s + prof.duration_s
                if loaded and self._contact_time[i] is None:
                    self._contact_time[i] = time_s
                if self._contact_time[i] is None and time_s > end_s + LATE_TOLERANCE_S and not self._late_counted[i]:
                    self.late_landings += 1
                    self._late_counted[i] = True
                if held[i] and loaded:
                    self._land(i, time_s, foot_pos_m[i], foot_yaw_rad[i])
                    mode = STANCE
            if mode == SWING or mode == LANDING:
                sw, prof = self._active[i]
                end_s = prof.start_s + prof.duration_s
                pos, vel, acc, yaw, wz, az = prof.at(time_s)
                if mode == LANDING and time_s > end_s:
                    # a late foot goes down until it touches, then its reference stays where it touched
                    touched = self._contact_time[i]
                    lowered = min(time_s, touched if touched is not None else time_s) - end_s
                    if lowered > 0.0:
                        pos = pos.copy()
                        pos[2] -= LOWER_SPEED_MPS * lowered
                    if touched is None:
                        vel = np.array([0.0, 0.0, -LOWER_SPEED_MPS])
                self.reference = (i, pos, vel, acc, yaw, wz, az)
            elif self._stance_row[i] is not None and held[i]:
                row = self._stance_row[i]
                if self._stance_origin[i] is None:
                    self._stance_origin[i] = np.array(sole_xy_m[i], dtype=float)
                row[2] = max(row[2], float(np.linalg.norm(sole_xy_m[i] - self._stance_origin[i])))
            elif self._stance_row[i] is None and mode == STANCE:
                self._open_stance(i, time_s)
        self.enabled[:] = [m != SWING for m in self.mode]

    def _begin_swing(self, time_s: float, foot_pos_m: np.ndarray, foot_yaw_rad: np.ndarray) -> None:
        """A planned swing begins: lift-off from the measured pose, once the other foot stands (a late landing
        of the other foot postpones it; the swing then keeps its planned touchdown, or half its time if later)."""
        if self._next < len(self.swings) and time_s >= self.swings[self._next].start_s - 1e-9 and (
                self.mode[1 - self.swings[self._next].foot] == STANCE):
            sw = self.swings[self._next]
            self._next += 1
            if time_s > sw.start_s + 1e-6:
                self.delayed_liftoffs += 1
            self._lift_off(sw, time_s, foot_pos_m, foot_yaw_rad)

    def _lift_off(self, sw: PlannedSwing, time_s: float, foot_pos_m: np.ndarray, foot_yaw_rad: np.ndarray) -> None:
        """Foot ``sw.foot`` leaves its stance at ``time_s``: its swing from the measured pose to ``sw.landing``."""
        i = sw.foot
        self._close_stance(i)
        start = (*foot_pos_m[i], foot_yaw_rad[i])
        end = (sw.landing[0], sw.landing[1], self.foot_height_m, sw.landing[2])
        duration = max(sw.end_s - time_s, 0.5 * (sw.end_s - sw.start_s))
        self._active[i] = (sw, SwingProfile(time_s, duration, start, end, self.step_height_m))
        self.mode[i] = SWING
        self._awaiting_liftoff[i] = sw.start_s
        self._contact_time[i] = None
        self._late_counted[i] = False

    def _open_stance(self, i: int, time_s: float) -> None:
        row = [i, float(time_s), 0.0]
        self.stances.append(row)
        self._stance_row[i] = row
        self._stance_origin[i] = None

    def _close_stance(self, i: int) -> None:
        self._stance_row[i] = None
        self._stance_origin[i] = None

    def _land(self, i: int, time_s: float, pos: np.ndarray, yaw: float) -> None:
        sw, _ = self._active[i]
        self.landings.append((sw.step, i, sw.landing[0], sw.landing[1], sw.landing[2], float(pos[0]), float(pos[1]),
                              float(yaw), self._contact_time[i], sw.end_s))
        self.mode[i] = STANCE
        self._active[i] = None
        self._open_stance(i, time_s)

    def figures(self) -> dict:
        """The ``walking`` record of ``metrics.json``: slip, landing errors, early and late landings."""
        slips = [row[2] for row in self.stances]
        errors = [math.hypot(r[5] - r[2], r[6] - r[3]) for r in self.landings]
        yaw_errors = [abs(math.remainder(r[7] - r[4], 2 * math.pi)) for r in self.landings]
        return {
            "steps_planned": len(self.swings),
            "steps_landed": len(self.landings),
            "early_landings": int(self.early_landings),
            "late_landings": int(self.late_landings),
            "slip_max_m": float(max(slips, default=0.0)),
            "slip_per_stance_m": [float(v) for v in slips],
            "landing_error_max_m": float(max(errors, default=0.0)),
            "landing_error_per_step_m": [float(v) for v in errors],
            "landing_yaw_error_max_rad": float(max(yaw_errors, default=0.0)),
            "touchdown_delay_per_step_s": [None if r[8] is None else float(r[8] - r[9]) for r in self.landings],
            "liftoff_delay_max_s": float(max(self.liftoff_delays_s, default=0.0)),
            "delayed_liftoffs": int(self.delayed_liftoffs),
        }


class CommandedGait(Gait):
    """The gait of a robot that steps where its controller says: the swings are a stepping schedule's steps.

    ``schedule``: a :class:`~fri_mpc.stepping.support.SteppingSupport` whose
    footstep commands (lift-off, landing, touchdown time) the controller
    extends as the run goes (the simulator passes them on before the plant
    advances). A new step lifts its foot off at once (no waiting for the
    other foot: the schedule starts one only when both stand); while it
    swings, its landing and touchdown follow the schedule's latest command:
    the profile keeps its lift-off pose and time, and ends at the commanded
    landing at the commanded touchdown. Touchdown, the early and late
    landings and the landing errors (against the last commanded landing)
    are as for a plan.
    """

    def __init__(self, schedule, foot_height_m: float, step_height_m: float, landing_yaw_rad: float = 0.0) -> None:
        self.schedule = schedule
        self.landing_yaw_rad = float(landing_yaw_rad)
        super().__init__(None, foot_height_m, step_height_m)

    def reset(self) -> None:
        super().reset()
        self._started = 0  # schedule steps lifted off so far
        self._regrip = None  # (foot, time, x, y, yaw): a stance foot that lost its contact, held flat over its spot
        #: times a stance foot lost its contact after a step and was held flat until it touched again
        self.regrips = 0

    def update(self, time_s: float, foot_force_N: np.ndarray, foot_pos_m: np.ndarray, foot_yaw_rad: np.ndarray,
               held: np.ndarray, sole_xy_m: np.ndarray) -> None:
        """As :meth:`Gait.update`; after a step has landed, a stance foot that carries no force and is not held
        (the trailing foot, when the CoM has moved beyond its leg's reach over the landed one) is held flat over
        where it lost its contact by the swing-foot task, lowered at :data:`LOWER_SPEED_MPS`, until it is held
        again: unheld, nothing else keeps its sole level."""
        super().update(time_s, foot_force_N, foot_pos_m, foot_yaw_rad, held, sole_xy_m)
        if self.reference is not None or not self.landings:
            self._regrip = None
            return
        if self._regrip is not None:
            i = self._regrip[0]
            if held[i] and foot_force_N[i] > CONTACT_FORCE_N:
                self._regrip = None
        if self._regrip is None:
            for i in range(2):
                if self.mode[i] == STANCE and not held[i] and foot_force_N[i] <= CONTACT_FORCE_N:
                    self._regrip = (i, float(time_s), float(foot_pos_m[i][0]), float(foot_pos_m[i][1]),
                                    float(foot_yaw_rad[i]))
                    self.regrips += 1
                    break
        if self._regrip is not None:
            i, t0, x, y, yaw = self._regrip
            pos = np.array([x, y, self.foot_height_m - LOWER_SPEED_MPS * (time_s - t0)])
            self.reference = (i, pos, np.array([0.0, 0.0, -LOWER_SPEED_MPS]), np.zeros(3), yaw, 0.0, 0.0)

    def _begin_swing(self, time_s: float, foot_pos_m: np.ndarray, foot_yaw_rad: np.ndarray) -> None:
        steps = self.schedule.steps_taken
        if not steps:
            return
        k = len(steps) - 1
        s = steps[k]
        sw = PlannedSwing(k + 1, 0 if s.foot == "left" else 1, s.lift_off_s, s.touchdown_s,
                          (s.landing_m[0], s.landing_m[1], self.landing_yaw_rad))
        if k >= self._started:
            if time_s < s.lift_off_s - 1e-9:
                return
            self._started = k + 1
            self._lift_off(sw, time_s, foot_pos_m, foot_yaw_rad)
            i = sw.foot
            self._active[i] = (sw, RetargetedSwing(self._active[i][1]))
            return
        active = self._active[sw.foot]
        if active is None or self.mode[sw.foot] != SWING:
            return  # landed (or landing): the last command stands
        old, prof = active
        if old.landing == sw.landing and old.end_s == sw.end_s:
            return
        if abs(sw.end_s - old.end_s) > 1e-9:  # the touchdown moves: the swing is stretched to it
            end = (sw.landing[0], sw.landing[1], self.foot_height_m, sw.landing[2])
            duration = max(sw.end_s - prof.start_s, time_s - prof.start_s)
            prof = RetargetedSwing(SwingProfile(prof.start_s, duration, prof.start, end, self.step_height_m))
        else:
            prof.retarget(time_s, sw.landing[:2])
        self._active[sw.foot] = (sw, prof)

    def figures(self) -> dict:
        out = super().figures()
        out["steps_planned"] = int(self._started)
        out["regrips"] = int(self.regrips)
        return out
