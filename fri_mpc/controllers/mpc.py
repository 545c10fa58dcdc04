"""The support-polygon-constrained MPC FRI tracker, with and without the UDE.

Every control step (``context.control_period_s``, 1 ms by default) the MPC
re-solves one QP over its own prediction grid (``horizon`` samples of
``mpc_period_s``; see :mod:`fri_mpc.mpc.problem` for the cost and the
constraints) from the measured CoM position and velocity.

What is planned: the CoP ``p_k`` (both axes) of each predicted sample, under
the LIPM with the disturbance estimate ``dhat`` (``0`` for ``mpc``, the UDE
estimate for ``mpc_ude``) held constant over the horizon or forecast by a
harmonic model (``controller.disturbance_model``, :mod:`fri_mpc.mpc.predictor`), inside the
support polygon of that sample (hard), with a soft terminal capturability
constraint whose slack is the shortfall.

What is applied: the first planned CoP ``p_0``, as the ankle torque that puts
the ground CoP there at the measured CoM ``x``,
``u = -m g p_0 - m w2 h_a (x - p_0)`` (:func:`fri_mpc.model.torque_from_ground_cop`
with the model's ankle height ``h_a``; ``-m g p_0`` when the ankle is on the
sole, the paper's LIPM), held over the control period. Because the decision
variable is the ground CoP itself, the polygon constraint holds for the
applied command by construction; ``dhat`` serves the prediction (without it the planned CoM
motion ignores the push).

Failures never raise in the loop. A solver error, a non-optimal status or a
time-out makes the controller apply the previous successful plan, shifted to
the current time (its sample at ``t``), projected onto the current polygon;
each such step is counted in ``fallback_steps``.

Deadline (``controller.deadline_s``, default the control period). A robot
must send a torque every period, so a plan that is not ready
``deadline_s`` after the step began is abandoned: the backend is given the
time left as its time limit (DAQP stops there), an answer that comes later
is dropped, and the step applies the fallback above; such steps are counted
in ``deadline_misses`` (``fallback_steps`` counts the solver failures only,
so that it does not depend on the machine's load). The stepping QP of a
swing obeys the same deadline (``_step_control``): a miss applies the last
stepping plan of the swing at ``t`` and counts in ``deadline_misses`` and
``stepping_qp.deadline_misses``. As a last guard, a first CoP
that a solver returns outside the polygon by more than rounding (1e-12 m; ADMM
tolerances) is projected onto it; projections larger than 1e-9 m are counted
in ``cop_projected_steps`` and the largest is ``cop_projected_max_m``.

``mpc_ude`` uses the same UDE adapter as ``sfc_ude``
(:class:`~fri_mpc.controllers.estimation.LIPMDisturbanceEstimator`):
``update(velocity)`` gives ``dhat`` at the sample, ``hold(position,
velocity, torque)`` records the torque held over the period.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..errors import FriMpcError
from ..mpc.backends import check_backend
from ..mpc.plan import Plan
from ..mpc.predictor import DisturbancePredictor, estimator_lag_s
from ..mpc.problem import MPCProblem
from ..mpc.solver import MPCSolver
from ..mpc.stepping_workspace import SteppingQP
from ..mpc.timing import LatencyHistogram
from ..mpc.window import HorizonWindow, padded_halfplanes
from ..stepping.region import mirrored, other
from ..stepping.support import Footstep, SteppingSupport
from .base import Controller, ControllerContext, Measurement, register

#: slack above this counts as a slack step, in [m]
SLACK_TOL_M = 1e-6
#: a first CoP farther outside than this (edge-line distance) is projected, in [m];
#: below it the excess is rounding of the solver's own arithmetic
ROUNDING_M = 1e-12
#: a projection of the first CoP that moves it farther than this is counted, in [m]
PROJECTION_TOL_M = 1e-9
#: the landing is fixed this long before touchdown, in [s]: the swing's last periods prepare the ankle-only MPC's
#: first step on the new support (_MPCController._prepare_touchdown)
LANDING_COMMIT_S = 0.008
#: what a warm-up solve at the end of a swing leaves of its period, in [s] (a DAQP round that starts before it ends
#: after it: 0.3-0.5 ms on the G1 on a loaded machine; seven warm-up periods hold the 1-3 ms a forward step needs)
WARMUP_MARGIN_S = 600e-6
#: after a step that leaves the reference out of reach: CoP = c + k (q - c), the capture-point error decaying at
#: rate (k - 1) w (as in fri_mpc/controllers/oracle.py)
HOLD_GAIN = 2.0


def _inside(polygon, point_m: np.ndarray) -> np.ndarray:
    """``point_m`` if ``polygon`` holds it, else its projection (a projection costs about 0.1 ms, the test 2 us)."""
    if polygon.excess_xy(float(point_m[0]), float(point_m[1])) <= 0.0:
        return point_m
    return polygon.project(point_m)


class _MPCController(Controller):
    """Shared by ``mpc`` and ``mpc_ude``."""

    can_step = True  # with a SteppingSupport (``[stepping] enabled = true``): fri_mpc/mpc/stepping.py

    def __init__(self, context: ControllerContext) -> None:
        super().__init__(context)
        s = context.settings
        self.problem = MPCProblem.from_settings(context.model, s, context.control_period_s)
        backend, solver = check_backend(s.backend, s.solver)
        self.solver = MPCSolver(self.problem, backend, solver, s.solver_time_limit_s, s.fast_path)
        #: how long after the step began a plan may arrive, in [s] (0 in the settings: the control period)
        self.deadline_s = float(s.deadline_s) if s.deadline_s > 0 else float(context.control_period_s)
        self._deadline_ns = int(round(self.deadline_s * 1e9))
        self.enforce_deadline = bool(s.enforce_deadline)
        self.window = HorizonWindow(
            context.reference,
            context.support,
            context.model.omega,
            self.problem.horizon,
            self.problem.period_s,
            context.control_period_s,
            self.problem.max_polygon_edges,
            self.problem.cop_reserve_m,
            first_period_s=self.problem.first_s,
        )
        # a polygon with more edges than the QP has rows for is refused now, not in the loop
        for polygon in context.support.known_polygons():
            padded_halfplanes(polygon, self.problem.max_polygon_edges)
        # what the plan assumes the disturbance does over the horizon (fri_mpc/mpc/predictor.py)
        lag = estimator_lag_s(context.estimator) if self.uses_estimator else np.zeros(2)
        self.predictor = DisturbancePredictor(s.disturbance_model, self.problem.sample_offsets_s, context.model.omega,
                                              context.control_period_s, s.disturbance_frequency_radps,
                                              s.disturbance_rate_time_constant_s, lag)
        # the window's horizon is checked once, here, not in every step
        self.solver.check_window(self.window.at(0.0))
        #: wall time of each step. (No per-step CPU-time clock: reading the thread's CPU
        #: clock is a system call that itself took over 0.5 ms on 0.07 % of the calls on
        #: this machine's VM, twice per step; benchmarks/soak.py reports the run's CPU share.)
        self.timer = LatencyHistogram()
        self._stepping = context.support if isinstance(context.support, SteppingSupport) else None
        if self._stepping is not None:
            T = context.control_period_s
            self._swing_s = math.ceil(self._stepping.min_swing_time_s / T - 1e-9) * T  # on the control grid
            self._step_qp = SteppingQP(self.model.omega, self.problem.first_s)  # its shapes persist across runs
            #: the reachable region of each swing foot, relative to the stance ankle (built once: a box costs 0.3 ms)
            self._regions = {side: self._stepping.region.polygon(side) for side in ("left", "right")}
            _, sole, swing, left = self._stepping.stance(0.0)
            for _ in range(left):  # every shape of every step the run may take, built now and not inside a step
                self._step_qp.prepare(self._swing_s, sole, mirrored(sole), self._regions[swing])
                sole, swing = mirrored(sole), other(swing)
        self._reset_counters()

    def _reset_counters(self) -> None:
        self.fallback_steps = 0
        self.deadline_misses = 0
        self.deadline_overruns = 0
        self.slack_steps = 0
        self.slack_max_m = 0.0
        self.cop_projected_steps = 0
        self.cop_projected_max_m = 0.0
        self.last_status = "none"
        self.statuses: dict[str, int] = {}
        self._plan: Plan | None = None
        self.timer.reset()
        self.solver.reset()
        self.predictor.reset()
        self._touchdown_s = None  # a swing in progress: its touchdown time
        self._landing_m = None  # the landing commanded last in this swing
        self._window_ready = False  # the window reads the schedule of the coming touchdown already
        self._warm_done = False  # an ankle-only solve on the touchdown window has ended in this swing
        self._hold_m = None  # after a step that left the reference behind: the capture point held
        self.step_qp_solves = 0
        self.step_qp_slack_max_m = 0.0
        self.step_qp_failures = 0
        self.step_qp_deadline_misses = 0
        self.step_qp_deadline_overruns = 0
        self._step_plan = None

    def _reset(self, measurement: Measurement) -> None:
        self._reset_counters()
        # at rest the CoP under the CoM is the equilibrium: start the rate term there
        self._cop_prev = np.array(measurement.com_m, dtype=float)
        # the first step's window (a block of the reference and the schedule, about 0.5 ms) is read now, before the
        # loop, and not inside the first step; the schedule may have been reset since the last run
        self.window.invalidate()
        self.window.at(measurement.time_s)

    @property
    def plan(self) -> Plan | None:
        """The last successful plan."""
        return self._plan

    def _control(self, measurement: Measurement, dhat: np.ndarray) -> np.ndarray:
        # the arguments' shapes were checked at build (the window's horizon) or are the
        # base class's (measurement and estimate: (2,) float arrays): no per-step checks
        t0 = time.perf_counter_ns()
        t = measurement.time_s
        if self._stepping is not None:
            cop = self._step_control(measurement, dhat, t0)
            if cop is not None:
                self.timer.add((time.perf_counter_ns() - t0) * 1e-3)
                self._cop_prev = cop
                return self._torque_from_cop(cop)
        window = self.window.at(t)
        forecast = self.predictor.forecast(dhat)
        deadline_ns = t0 + self._deadline_ns
        plan = self.solver.solve_step(t, measurement.com_m, measurement.com_velocity_mps, forecast, self._cop_prev,
                                      window, deadline_ns if self.enforce_deadline else None)
        if not self.enforce_deadline and time.perf_counter_ns() > deadline_ns:
            self.deadline_overruns += 1  # would have been abandoned on a robot; kept here so the run is reproducible
        if plan.ok:
            self._plan = plan
            cop = plan.first_cop_m
            if plan.slack_m > SLACK_TOL_M:
                self.slack_steps += 1
                self.slack_max_m = max(self.slack_max_m, plan.slack_m)
            # a fast-path plan passed the same rows (A_0 p_0 <= b_0 exactly): the guard is for backend answers;
            # sample 0's rows are the current polygon's own (no reserve), checked on floats (1 us less than numpy);
            # unbounded support has no rows, so its excess is -inf and it is never projected
            poly = window.current_polygon
            if not plan.fast_path and poly.excess_xy(float(cop[0]), float(cop[1])) > ROUNDING_M:
                projected = poly.project(cop)
                moved = float(np.hypot(*(projected - cop)))
                if moved > PROJECTION_TOL_M:
                    self.cop_projected_steps += 1
                self.cop_projected_max_m = max(self.cop_projected_max_m, moved)
                cop = projected
        else:
            if plan.status == "deadline":
                self.deadline_misses += 1  # a late answer: counted apart from solver failures
            else:
                self.fallback_steps += 1
            poly = window.current_polygon
            cop = self._plan.cop_at(t) if self._plan is not None else self._cop_prev
            cop = poly.project(cop) if poly.is_bounded else np.array(cop, dtype=float)
        status = plan.status
        self.statuses[status] = self.statuses.get(status, 0) + 1
        self.last_status = status
        self.timer.add((time.perf_counter_ns() - t0) * 1e-3)
        self._cop_prev = cop = np.array(cop, dtype=float)
        return self._torque_from_cop(cop)  # the ground CoP at the measured CoM (ankle height aware)

    def _step_control(self, measurement: Measurement, dhat: np.ndarray, t0_ns: int) -> np.ndarray | None:
        """The CoP of a step (and its footstep command), or None when the ankle-only MPC acts this period.

        A step starts when the capture point ``q = xi + dhat / w2`` leaves the
        polygon in force (what the ankle can absorb with the estimate held) and
        a step is left; until its touchdown the stepping QP plans the CoP and
        moves the landing. At touchdown the ankle-only MPC takes over on the
        new support (its window reads the schedule again: it changed).

        The schedule's :class:`~fri_mpc.stepping.policy.StepPolicy` (``[stepping]``)
        changes three things, for the humanoid, whose estimate in single
        support is mostly the LIPM's residual: the trigger's ``q`` takes only a
        share of ``dhat / w2`` (``trigger_estimate_weight``); the stepping QP and
        the hold read the measured DCM (``estimate_in_landing = false``); past a
        share of the swing the landing stays and the QP plans the CoPs for it
        (``landing_freeze_fraction``). The defaults are the rule above.

        The deadline acts on the stepping QP as on the ankle-only one: with
        ``enforce_deadline`` DAQP gets the time left (or
        ``solver_time_limit_s`` if shorter) and a plan that is not ready at
        the deadline is abandoned; the step then applies the last plan of
        this swing, shifted to now (its CoP at ``t``, its landing), and is
        counted in ``deadline_misses`` (and ``stepping_qp.deadline_misses``).
        Without it every solve finishes and a late one is counted in
        ``deadline_overruns``.
        """
        t = measurement.time_s
        st = self._stepping
        w = self.model.omega
        policy = st.policy
        xi = measurement.com_m + measurement.com_velocity_mps / w
        offset = dhat / self.model.omega2  # the estimate's capture-point offset, held as if it lasted
        # the capture point of the stepping QP and of the hold after a step (the measured DCM on the humanoid, whose
        # estimate in single support is mostly the LIPM's residual: stepping.estimate_in_landing)
        q = xi + offset if policy.estimate_in_landing else xi
        if self._touchdown_s is not None and t >= self._touchdown_s - 1e-9:
            self._touchdown_s = None
            if not self._window_ready:  # else read in the last period of the swing, on the final schedule
                self.window.invalidate()
            self._window_ready = False
            ref = self.context.reference.sample(t)  # a grid time: the sampled reference's table, not a new sample
            ref_dcm = ref.com_m + ref.com_velocity_mps / w
            polygon = st.polygon_at(t)
            # the reference stands on the stance foot; when the feet now on the ground no longer reach it, the
            # capture point is held where it landed (the DCM law of oracle_dcm, with the estimate for D)
            self._hold_m = None if polygon.contains(ref_dcm) else polygon.project(q)
        if self._touchdown_s is None:
            ankle, sole_rel, swing, left = st.stance(t)
            polygon = st.polygon_at(t)
            # the trigger's capture point: the estimate's share stepping.trigger_estimate_weight (1: held as if it
            # lasted, the ankle-only MPC's terminal condition; less: a push expected to end)
            weight = policy.trigger_estimate_weight
            qt = xi + offset if weight == 1.0 else xi + weight * offset
            if left <= 0 or polygon.excess_xy(float(qt[0]), float(qt[1])) <= 0.0:
                if self._hold_m is None:
                    return None
                return _inside(polygon, self._hold_m + HOLD_GAIN * (q - self._hold_m))
            self._touchdown_s = t + self._swing_s
            self._step_plan = None  # (time, plan) of the last stepping QP solved in this swing
            self._landing_m = None
            self._warm_done = False
        ankle, sole_rel, swing, _ = st.stance(t)
        region_rel = self._regions[swing]
        committed = self._landing_m is not None and self._touchdown_s - t <= LANDING_COMMIT_S + 1e-9
        # stepping.landing_freeze_fraction < 1: past that share of the swing the landing stays, and the QP plans the
        # CoPs for it (late moves, driven by what the LIPM does not model, pull a foot that cannot follow)
        frozen = (self._landing_m is not None and policy.landing_freeze_fraction < 1.0
                  and self._touchdown_s - t <= (1.0 - policy.landing_freeze_fraction) * self._swing_s + 1e-9)
        if committed and not self._window_ready and self._step_plan is not None:
            # the period that reads the touchdown window (_prepare_touchdown) applies the last stepping plan at t
            # instead of solving a new one: the window alone takes about half the period
            t_plan, last = self._step_plan
            landing, cop = self._landing_m, ankle + _inside(sole_rel, last.cop_after(t - t_plan) - ankle)
        else:
            landing, cop = self._step_qp_answer(t, t0_ns, q, ankle, sole_rel, region_rel,
                                                self._landing_m if frozen else None)
        cop = np.array(cop, dtype=float)
        if frozen:
            landing = self._landing_m
        if committed:
            # the end of the swing: the landing commanded last stays (the schedule is final), and the ankle-only
            # MPC's first window on the new support is read, and its QP solved, now
            landing = self._landing_m
            self._prepare_touchdown(measurement, dhat, cop, t0_ns)
        self._landing_m = landing
        self._footstep = Footstep((float(landing[0]), float(landing[1])), self._touchdown_s)
        return cop

    def _step_qp_answer(self, t: float, t0_ns: int, q: np.ndarray, ankle: np.ndarray, sole_rel, region_rel,
                        landing_fixed_m=None):
        """``(landing, cop)`` of this period's stepping QP, in [m] (world), with the deadline applied
        (``landing_fixed_m``: the landing the QP keeps, or None)."""
        deadline_ns = t0_ns + self._deadline_ns
        limit_s = self.solver.time_limit_s  # the [controller] solver_time_limit_s (0: none)
        plan, missed = None, False
        if self.enforce_deadline:  # the time left, as the ankle-only solves get it (MPCSolver.solve_step)
            left_s = (deadline_ns - time.perf_counter_ns()) * 1e-9
            missed = left_s <= 0.0
            limit_s = left_s if limit_s <= 0.0 else min(left_s, limit_s)
        if not missed:
            try:
                plan = self._step_qp.solve(self._touchdown_s - t, q, self._cop_prev, ankle, sole_rel,
                                           mirrored(sole_rel), region_rel, limit_s, landing_fixed_m=landing_fixed_m)
            except FriMpcError:
                plan = None
            self.step_qp_solves += 1
            now = time.perf_counter_ns()
            if now > deadline_ns and not self.enforce_deadline:
                self.deadline_overruns += 1  # would have been abandoned on a robot
                self.step_qp_deadline_overruns += 1
            elif self.enforce_deadline:
                # a late answer, or DAQP stopped by the time left (10 us: the solver's own clock)
                missed = now > deadline_ns or (plan is not None and plan.status == "time_limit"
                                               and now >= deadline_ns - 10_000)
        if missed:
            self.deadline_misses += 1
            self.step_qp_deadline_misses += 1
            if self._step_plan is not None:  # the last plan of this swing, shifted to now
                t_plan, last = self._step_plan
                return last.landing_m, ankle + _inside(sole_rel, last.cop_after(t - t_plan) - ankle)
            # none yet: the capture point's nearest landing, the CoP nearest to it
            return ankle + region_rel.project(q - ankle), ankle + sole_rel.project(q - ankle)
        if plan is None or plan.status != "optimal":
            self.step_qp_failures += 1
            return ankle + region_rel.project(q - ankle), ankle + sole_rel.project(q - ankle)
        self._step_plan = (t, plan)
        self.step_qp_slack_max_m = max(self.step_qp_slack_max_m, plan.slack_m)
        # the QP's CoP is in the stance sole to DAQP's tolerance: projected only when it is outside
        return plan.landing_m, ankle + _inside(sole_rel, plan.cop_m - ankle)

    def _prepare_touchdown(self, measurement: Measurement, dhat: np.ndarray, cop: np.ndarray, t0_ns: int) -> None:
        """In the last ``LANDING_COMMIT_S`` of a swing: the window at touchdown, and ankle-only solves on it, dropped.

        At touchdown the ankle-only MPC meets a new polygon, the double-support
        hull, on every sample: a new window (about 0.3 ms) and a QP whose DAQP
        workspace must find the hull's active diagonal rows (several rounds,
        1-3 ms on the G1 after a forward step). Once the landing is fixed
        (``LANDING_COMMIT_S`` before touchdown; the foot is not moved after)
        the schedule is final, so that work is done in the swing's last
        periods: the first reads the window at touchdown (and applies the last
        stepping plan instead of solving one), the next ones solve the QP on
        it from the state now (the estimate held) until one solve ends; the
        plans are not used. The touchdown step then finds its window cached and
        DAQP warm (the same rows, their working set found). With
        ``enforce_deadline`` a warm-up gets the time left in its period less
        ``WARMUP_MARGIN_S``; a cut one keeps the rows it found and the next
        period goes on from them. Without it the first warm-up runs to its
        end, so results stay a function of the configuration alone. (The
        warm-ups count in the solver's ``backend_solves`` and
        ``fast_path_steps``.)
        """
        if self._warm_done:
            return
        td = self._touchdown_s
        if not self._window_ready:  # this period reads the window; the next ones solve
            self.window.invalidate()
            self.window.at(td)
            self._window_ready = True
            return
        window = self.window.at(td)
        deadline_ns = None
        if self.enforce_deadline:
            deadline_ns = t0_ns + self._deadline_ns - int(WARMUP_MARGIN_S * 1e9)
            if time.perf_counter_ns() >= deadline_ns:
                return
        plan = self.solver.solve_step(td, measurement.com_m, measurement.com_velocity_mps, dhat, cop, window,
                                      deadline_ns)
        self._warm_done = plan.ok

    def report(self) -> dict[str, Any]:
        out = super().report()
        out["mpc"] = {
            "fallback_steps": int(self.fallback_steps),
            "deadline_misses": int(self.deadline_misses),
            "deadline_overruns": int(self.deadline_overruns),
            "deadline_enforced": self.enforce_deadline,
            "deadline_s": self.deadline_s,
            "slack_steps": int(self.slack_steps),
            "slack_max_m": float(self.slack_max_m),
            "solve_us": self.timer.summary(),
            "solve_p99_9_us": self.timer.percentile(99.9),
            "solve_share_over_500us": self.timer.share_above(500.0),
            "solve_share_over_1ms": self.timer.share_above(1000.0),
            "backend": self.solver.backend_name,
            "solver": self.solver.solver_name,
            "fast_path_steps": int(self.solver.fast_path_steps),
            "backend_solves": int(self.solver.backend_solves),
            "cop_projected_steps": int(self.cop_projected_steps),
            "cop_projected_max_m": float(self.cop_projected_max_m),
            "statuses": dict(self.statuses),
            "horizon": self.problem.horizon,
            "mpc_period_s": self.problem.period_s,
            "disturbance_model": self.predictor.model,
        }
        if self._stepping is not None:
            out["mpc"]["stepping_qp"] = {"solves": int(self.step_qp_solves), "failures": int(self.step_qp_failures),
                                         "slack_max_m": float(self.step_qp_slack_max_m),
                                         "deadline_misses": int(self.step_qp_deadline_misses),
                                         "deadline_overruns": int(self.step_qp_deadline_overruns)}
        return out


@register("mpc", uses_estimator=False, summary="support-polygon-constrained MPC on the CoP, no disturbance estimate")
class MPC(_MPCController):
    pass


@register("mpc_ude", uses_estimator=True, summary="constrained MPC on the CoP with the UDE estimate fed forward")
class MPCWithUDE(_MPCController):
    pass
