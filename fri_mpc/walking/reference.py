"""The LIPM CoM reference of a footstep plan, whose eq.-(9) FRI is the plan's CoP path.

The closed forms (the bounded DCM by a backward recursion over the knots,
the CoM forward from rest, the initiation knot) are derived in
:mod:`fri_mpc.walking`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..model import LIPMParameters
from ..reference import Reference, ReferenceSample
from .plan import FootstepPlan
from .schedule import WalkingSchedule


def _dcm_at_knots(omega: float, times: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bounded DCM at every knot, by the backward recursion of the module docstring."""
    h = np.diff(times)[:, None]
    m = np.diff(points, axis=0) / h
    decay = np.exp(-omega * h)
    xi = np.empty_like(points)
    xi[-1] = points[-1]
    for i in range(len(h) - 1, -1, -1):
        xi[i] = points[i] + m[i] / omega + decay[i] * (xi[i + 1] - points[i + 1] - m[i] / omega)
    return xi


@dataclass(frozen=True)
class WalkingReference(Reference):
    """LIPM CoM reference of a footstep plan; its eq.-(9) FRI is the plan's CoP path.

    Attributes
    ----------
    params:
        Model the reference is expressed with (sets ``w``).
    plan:
        The footsteps and timing; default: the NAO straight walk.

    Raises :class:`ParameterError` naming ``reference.initial_double_support_s``
    when the initial DSP is too short for the CoM to start at rest with the
    CoP inside the feet (module docstring).
    """

    params: LIPMParameters
    plan: FootstepPlan = field(default_factory=FootstepPlan.straight)
    #: the CoP shift at the middle of the initial DSP that starts the CoM at rest, in [m]
    initiation_point_m: np.ndarray = field(init=False, repr=False, compare=False)
    _knot_t: np.ndarray = field(init=False, repr=False, compare=False)
    _knot_p: np.ndarray = field(init=False, repr=False, compare=False)
    _seg: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.plan, FootstepPlan):
            raise ParameterError("reference.plan", self.plan, "a FootstepPlan")
        w = self.params.omega
        plan = self.plan
        p0 = plan.initial_com_m()
        t_init = plan.initial_double_support_s
        times = [0.0, 0.5 * t_init, t_init]
        points = [p0, p0, plan.footsteps[1].centre_m]  # the middle knot is solved for below
        for ph in plan.phases[1:]:
            times.append(ph.end_s)
            if ph.kind == "single":
                points.append(ph.stance.centre_m)
            elif ph.index < len(plan.phases) - 1:
                points.append(ph.feet[1].centre_m)
            else:
                points.append(0.5 * (ph.feet[0].centre_m + ph.feet[1].centre_m))
        t = np.array(times)
        pts = np.array(points, dtype=float)
        # xi(0) is affine in the middle knot q: xi0(q) = alpha + beta q (same beta on both axes)
        pts[1] = 0.0
        alpha = _dcm_at_knots(w, t, pts)[0]
        pts[1] = 1.0
        beta = _dcm_at_knots(w, t, pts)[0] - alpha
        q = (p0 - alpha) / beta
        pts[1] = q
        first = plan.phases[0].support_polygon()
        margin = float(first.signed_margin(q))
        if not margin < 0.0:
            raise ParameterError(
                "reference.initial_double_support_s",
                plan.initial_double_support_s,
                f"a longer initial double support: starting the CoM at rest needs the CoP at {q.round(4).tolist()} m, "
                f"{margin:.3g} m outside the feet",
            )
        object.__setattr__(self, "initiation_point_m", q)
        object.__setattr__(self, "_knot_t", t)
        object.__setattr__(self, "_knot_p", pts)
        object.__setattr__(self, "_seg", self._segments(w, t, pts))

    @staticmethod
    def _segments(w: float, t: np.ndarray, p: np.ndarray) -> tuple:
        """Per-segment constants: a head (t < 0), the K segments, a tail (t > t_K)."""
        h = np.diff(t)[:, None]
        m = np.diff(p, axis=0) / h
        xi = _dcm_at_knots(w, t, p)
        decay = np.exp(-w * h)
        E = xi[1:] - p[1:] - m / w
        x = np.empty_like(p)
        x[0] = p[0]  # at rest at the start point (xi[0] = p[0] to round-off)
        C = np.empty_like(m)
        for i in range(len(h)):
            C[i] = x[i] - p[i] - 0.5 * E[i] * decay[i]
            x[i + 1] = p[i + 1] + 0.5 * E[i] + C[i] * decay[i]
        z = np.zeros((1, 2))
        start = np.concatenate([[t[0]], t[:-1], [t[-1]]])
        end = np.concatenate([[t[0]], t[1:], [t[-1]]])
        p_start = np.concatenate([p[:1], p[:-1], p[-1:]])
        slope = np.concatenate([z, m, z])
        E_all = np.concatenate([z, E, z])
        C_all = np.concatenate([z, C, x[-1:] - p[-1:]])
        return start, end, p_start, slope, E_all, C_all

    # -- evaluation -----------------------------------------------------------

    def _evaluate(self, time_s):
        """``(p, xi - p, x - p)`` at ``time_s``, each of shape ``t.shape + (2,)``."""
        t = np.asarray(time_s, dtype=float)
        flat = t.reshape(-1)
        start, end, p_start, slope, E, C = self._seg
        j = np.searchsorted(self._knot_t, flat, side="right")  # 0: head, K+1: tail
        tau = np.maximum(flat - start[j], 0.0)[:, None]
        sigma = np.maximum(end[j] - flat, 0.0)[:, None]
        w = self.params.omega
        e_sigma = np.exp(-w * sigma)
        p = p_start[j] + slope[j] * tau
        dev_xi = slope[j] / w + E[j] * e_sigma
        dev_x = 0.5 * E[j] * e_sigma + C[j] * np.exp(-w * tau)
        shape = t.shape + (2,)
        return p.reshape(shape), dev_xi.reshape(shape), dev_x.reshape(shape)

    def sample(self, time_s) -> ReferenceSample:
        p, dev_xi, dev_x = self._evaluate(time_s)
        w, w2 = self.params.omega, self.params.omega2
        return ReferenceSample(p + dev_x, w * (dev_xi - dev_x), w2 * dev_x, p)

    def fri_reference(self, time_s) -> np.ndarray:
        """The planned FRI/CoP path ``p_ref(t)``, in [m] (equal to ``sample(t).fri_m``)."""
        return self._evaluate(time_s)[0]

    def dcm(self, time_s) -> np.ndarray:
        """Divergent component of motion ``xi = x + x'/w`` of the reference, in [m]."""
        p, dev_xi, _ = self._evaluate(time_s)
        return p + dev_xi

    def fri_knots(self) -> tuple[np.ndarray, np.ndarray]:
        """``(times_s, points_m)`` of the piecewise-linear FRI path (copies)."""
        return self._knot_t.copy(), self._knot_p.copy()

    def schedule(self) -> WalkingSchedule:
        """The support schedule of the same plan."""
        return WalkingSchedule(self.plan)

    @property
    def initial_com_m(self) -> np.ndarray:
        """CoM at ``t <= 0`` (at rest), in [m]: a simulation should start there."""
        return self._knot_p[0].copy()

    @property
    def final_fri_m(self) -> np.ndarray:
        """Where the FRI and the CoM settle: the midpoint of the last two sole centroids, in [m]."""
        return self._knot_p[-1].copy()

    def max_abs_com_m(self, duration_s: float) -> float:
        """Largest ``|x_des|`` per coordinate over ``[0, duration_s]`` (sampled finely), in [m]."""
        t = np.linspace(0.0, float(duration_s), 4001)
        return float(np.max(np.abs(self.sample(t).com_m)))
