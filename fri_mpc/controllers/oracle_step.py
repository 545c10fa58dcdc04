"""A reference controller that knows the disturbance and may step: it realises the N-step capture bound.

With the disturbance offset ``D`` of :mod:`fri_mpc.controllers.oracle`, the
effective capture point ``z = xi + D`` obeys ``z' = w (z - p)``
(docs/formulation.md, section 16 (Push recovery by stepping)). At reset the
oracle knows ``z(t0)``:

- inside the stance sole: no step; it holds ``z`` there as ``oracle_dcm`` does;
- else one step, if eq. (3)'s ``conv(K_0 ∪ K_1)`` holds ``z``: a linear
  program finds ``z(t0) = (1 - mu) s + mu (f + q)`` with ``s`` in the stance
  sole, ``f`` in the reachable region, ``q`` in the landed sole and
  ``0 <= mu <= a = e^{-w dt_s}`` (homogenised: ``Y = (1 - mu) s``,
  ``F = mu f``, ``Q = mu q`` make it linear), with the largest common margin
  inside the polygons. The CoP is held at ``s`` during the swing (with
  feedback on the planned ``z``), the foot lands at ``f`` at the earliest
  touchdown, and after it ``z`` lies in the double-support hull, where it is
  held;
- else, with two steps allowed, ``z(t0) = (1 - a) p + a (f + c)`` with
  ``c`` in the one-step set from the landed foot; at touchdown the one-step
  plan is made again from there.

Each time the CoP is ``p_plan + k (z - z_plan)`` (``k = 2``: the errors of
the sampled loop decay at rate ``w``), projected onto the polygon in force.
It reads the true disturbance (registered ``privileged``) and is only a
reference for the stepping capability sweeps.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linprog

from ..disturbance import Disturbance
from ..stepping.bounds import koolen_region
from ..stepping.region import mirrored
from ..stepping.support import Footstep, SteppingSupport
from ..support import SupportPolygon
from .base import Controller, ControllerContext, Measurement, register
from .oracle import DCM_GAIN, dcm_offset_m

MARGIN_CAP_M = 0.01  # the LP's margin objective is capped: beyond it, any plan is as good


def _one_step_plan(z0, stance: SupportPolygon, zone: SupportPolygon, landed_rel: SupportPolygon, a: float):
    """``(s, f, mu, margin)`` of ``z0 = (1 - mu) s + mu (f + q)`` (module docstring) with the largest margin."""
    S, R, L = stance, zone, landed_rel
    nS, nR, nL = len(S.b), len(R.b), len(L.b)
    # x = [Y(2), F(2), Q(2), mu, t]; maximise t
    A_ub = np.zeros((nS + nR + nL, 8))
    b_ub = np.zeros(nS + nR + nL)
    A_ub[:nS, 0:2], A_ub[:nS, 6], A_ub[:nS, 7], b_ub[:nS] = S.A, S.b, 1.0, S.b  # A Y <= (1 - mu) b - t
    A_ub[nS:nS + nR, 2:4], A_ub[nS:nS + nR, 6], A_ub[nS:nS + nR, 7] = R.A, -R.b, 1.0  # A F <= mu b - t
    A_ub[nS + nR:, 4:6], A_ub[nS + nR:, 6], A_ub[nS + nR:, 7] = L.A, -L.b, 1.0  # A Q <= mu b - t
    A_eq = np.zeros((2, 8))
    A_eq[:, 0:2] = A_eq[:, 2:4] = A_eq[:, 4:6] = np.eye(2)
    c = np.zeros(8)
    c[7] = -1.0
    bounds = [(None, None)] * 6 + [(0.0, a), (None, MARGIN_CAP_M)]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=np.asarray(z0, float), bounds=bounds, method="highs")
    x = res.x
    mu = float(x[6])
    s = x[0:2] / (1.0 - mu)
    f = x[2:4] / mu if mu > 1e-12 else R.project(np.asarray(z0, float))
    return s, f, mu, float(x[7])


def _two_step_plan(z0, stance: SupportPolygon, zone: SupportPolygon, then: SupportPolygon, a: float):
    """``(p, f, margin)`` of ``z0 = (1 - a) p + a (f + c)``, ``c`` in ``then`` (relative to ``f``)."""
    S, R, P = stance, zone, then
    nS, nR, nP = len(S.b), len(R.b), len(P.b)
    A_ub = np.zeros((nS + nR + nP, 7))  # x = [p(2), f(2), c(2), t]
    A_ub[:nS, 0:2], A_ub[nS:nS + nR, 2:4], A_ub[nS + nR:, 4:6] = S.A, R.A, P.A
    A_ub[:, 6] = 1.0
    b_ub = np.concatenate([S.b, R.b, P.b])
    A_eq = np.zeros((2, 7))
    A_eq[:, 0:2], A_eq[:, 2:4], A_eq[:, 4:6] = (1 - a) * np.eye(2), a * np.eye(2), a * np.eye(2)
    c = np.zeros(7)
    c[6] = -1.0
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=np.asarray(z0, float),
                  bounds=[(None, None)] * 6 + [(None, MARGIN_CAP_M)], method="highs")
    x = res.x
    return x[0:2], x[2:4], float(x[6])


@register("oracle_step", uses_estimator=False, privileged=True,
          summary="knows d exactly and may step: the N-step capture limit (reference only)")
class OracleStep(Controller):
    """Stepping DCM controller with perfect knowledge of the disturbance (handed in as ``disturbance``)."""

    can_step = True

    def __init__(self, context: ControllerContext, *, disturbance: Disturbance) -> None:
        super().__init__(context)
        self._d = disturbance
        support = context.support
        self._stepping = support if isinstance(support, SteppingSupport) else None
        T = context.control_period_s
        if self._stepping is not None:
            self._swing_s = math.ceil(self._stepping.min_swing_time_s / T - 1e-9) * T  # on the control grid
        self._plan: dict = {}

    def plan(self) -> dict:
        """The current plan: ``cop_m`` held, ``z_m`` planned at ``start_s``, and ``footstep`` (or None)."""
        return dict(self._plan)

    def _z(self, m: Measurement) -> np.ndarray:
        w = self.model.omega
        return m.com_m + m.com_velocity_mps / w + dcm_offset_m(self._d, w, m.time_s)

    def _reset(self, m: Measurement) -> None:
        self._replan(m.time_s, self._z(m))

    def _replan(self, t0: float, z0: np.ndarray) -> None:
        """A plan from ``z0`` at ``t0``: hold ``z0`` on the feet on the ground, or lift the next foot now."""
        st = self._stepping
        in_force = self.context.support.polygon_at(t0)
        self._plan = {"start_s": t0, "z_m": z0, "cop_m": in_force.project(z0), "footstep": None, "touchdown_s": None}
        if st is None:
            return
        ankle, sole_rel, swing, left = st.stance(t0)
        stance_world = sole_rel.transformed(ankle)
        if left <= 0 or in_force.contains(z0):  # the feet on the ground hold z: no (further) step
            return
        a = math.exp(-self.model.omega * self._swing_s)
        zone = st.region.polygon(swing).transformed(ankle)
        landed_rel = mirrored(sole_rel)
        s, f, _mu, margin = _one_step_plan(z0, stance_world, zone, landed_rel, a)
        if margin < 0 and left >= 2:
            next_zone = st.region.polygon("left" if swing == "right" else "right")
            then = SupportPolygon.hull_of([landed_rel, koolen_region(self.model.omega, self._swing_s,
                                                                     [landed_rel, mirrored(landed_rel)], [next_zone])])
            p, f2, margin2 = _two_step_plan(z0, stance_world, zone, then, a)
            if margin2 > margin:
                s, f = p, f2
        touchdown = t0 + self._swing_s
        self._plan.update(cop_m=s, footstep=Footstep((float(f[0]), float(f[1])), touchdown), touchdown_s=touchdown)
        self._footstep = self._plan["footstep"]
        self._swing_polygon = stance_world

    def _control(self, m: Measurement, dhat: np.ndarray) -> np.ndarray:
        z = self._z(m)
        plan = self._plan
        td = plan["touchdown_s"]
        if td is not None and m.time_s >= td - 1e-9:  # landed: hold z in the new support, or take the next step
            self._replan(m.time_s, z)
            plan = self._plan
            if plan["footstep"] is None:
                self._plan["touchdown_s"] = None
        t0, z0, s = plan["start_s"], plan["z_m"], plan["cop_m"]
        if plan["touchdown_s"] is not None:  # swinging: z_plan(t) = s + (z0 - s) e^{w (t - t0)}
            z_plan = s + (z0 - s) * math.exp(self.model.omega * (m.time_s - t0))
            polygon = self._swing_polygon
        else:
            z_plan = s
            polygon = self.context.support.polygon_at(m.time_s)
        p = polygon.project(s + DCM_GAIN * (z - z_plan))
        return self._torque_from_cop(p)
