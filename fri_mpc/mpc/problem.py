"""What the MPC solves: horizon, sample period, cost weights, polygon size.

The MPC plans the centre of pressure (CoP) ``p_k = (px_k, py_k)`` of each
predicted sample ``k = 0..N-1``, held over one MPC period ``T`` (zero-order
hold), for both horizontal axes at once. Prediction model, per axis: the exact
ZOH LIPM of :func:`fri_mpc.model.discretise`,
``s_{k+1} = Ad s_k + Bcop p_k + Ed dhat`` with ``s = [x, xdot]`` and the
disturbance estimate ``dhat`` held constant over the horizon. With the DCM
``xi = x + xdot / w`` and the capture point ``q = xi + dhat / w2``::

    J = sum_{k=0}^{N-1} w_fri  ||p_k - dhat / w2 - fri_ref_k||^2     (predicted eq.-(9) FRI)
      + sum_{k=1}^{N}   w_dcm  ||xi_k - xi_ref_k||^2                 (DCM against the reference's)
      + sum_{k=0}^{N-1} w_rate ||p_k - p_{k-1}||^2                   (p_{-1}: CoP applied last)
      + rho_1 s + rho_2 s^2                                          (terminal slack s >= 0)

subject to::

    A_0 p_0 <= b_0                                  hard: the CoP applied now, full polygon
    A_k p_k <= b_k - r_k           k = 1..N-1       hard: planned CoPs, keeping a reserve r_k
    A_N q_N <= b_N + e^{w N T} s                    soft: terminal capturability

``A_k, b_k`` are the unit-normal half-planes of the support polygon in force at
sample ``k`` (so ``A p - b`` is an edge-line distance in [m]).

*First sample.* Sample 0 lasts ``T_0`` (the control period by default), the
others ``T``. The MPC is re-solved every control period, so ``p_0`` is only
ever applied for ``T_0``; a prediction that held it for a whole ``T`` would
choose the best *constant* CoP for the next ``T``, which leads a moving FRI
reference by about ``T / 2`` (on a walk, where the FRI moves at up to 1 m/s
in double support, millimetres). With ``T_0`` the applied CoP answers the
present. Samples ``k >= 1`` start at ``T_0 + (k - 1) T``.

*Grid.* The default plans ``N = 40`` samples of ``T = 0.025 s``: the same
1 s horizon as the first release's ``100 x 0.01 s``, with 81 decision
variables instead of 201. The grid does not set how well the MPC tracks (the
applied sample is ``T_0`` long whatever ``T``) nor how much it survives (the
terminal capture point does): on the benchmark's scenarios ``N = 40``,
``50`` and ``100`` give the same capability on every disturbance shape and the
same walk tracking to 0.02 mm (0.19-0.20 mm RMS, worse axis), while
``N = 25`` (``T = 0.04 s``, 40 % of the walk's 0.1 s double-support phase)
tracks it 4x worse (0.89 mm). On one sole with the polygon binding,
DAQP factors an active set of about ``N`` bounds every step, so the step costs
about half of what it did at ``N = 100`` (``fri-mpc bench``, "grid sweep").

*Terminal capturability.* With the estimate held, the DCM stays still when the
CoP sits at ``q``; ``q_N`` inside the polygon means the plan ends capturable.
If the CoP rests on an edge, ``q`` runs away from it as ``e^{w t}``, so the
terminal shortfall is ``e^{w N T}`` (``N T``: the horizon) times the shortfall now: the slack ``s`` is
scaled by that growth and reads in present-time metres, how far the capture
point now lies beyond what the plan can absorb. With ``r = 0`` it is positive
exactly when the estimated disturbance exceeds the foot.

*CoP reserve* (robust-MPC constraint tightening). The estimate is held
constant, but a real push keeps changing (the paper's ``2 sin t`` does). A plan
that parks the capture point on the edge with the CoP saturated is lost as
soon as the push grows: to hold ``q`` still against ``d'`` the CoP must lead
it by ``d' / (w w2)`` (from ``q' = w (q - p) + d' / w2``), and the estimate
lags ``d`` by about ``tau d'``. Planning the future CoPs ``r`` inside the polygon
keeps that authority in reserve for the CoP actually applied (sample 0, full
polygon); the terminal constraint then holds the capture point about ``r``
inside the foot. ``r >= |d'| / (w w2) + tau |d'| / w2`` = 0.012 + 0.003 m for
``d = 2 sin t`` with ``tau = 0.05 s`` on the NAO: default 0.015 m, capped at
half the inradius of each polygon. The slack then measures the shortfall
against the tightened plan (an earlier warning than the physical limit).

Units: residuals are lengths in [m]; ``w_*`` and ``rho_2`` are in [1/m^2] and
``rho_1`` in [1/m], so ``J`` is dimensionless. With the defaults a 1 cm FRI
error on one sample costs 1, and so does a 0.1 mm DCM error.

*Weights.* The DCM term is what gives the MPC its feedback: the FRI term
alone does not stabilise the pendulum's unstable mode (``w_fri = 1e5`` with
``w_dcm = 1e6`` already lets a walk's CoM wander by centimetres, measured),
and with the CoP the decision variable the FRI error of an unconstrained
plan is set by how hard the DCM error is corrected. At ``w_dcm = 1e6`` and
``w_rate = 1e4`` (the first release) the MPC tracked a walk's FRI 7x worse
than the SFC with the same estimate (0.65 / 1.80 mm RMS against 0.092 /
0.265 mm, x / y): a soft DCM correction, a rate term as heavy as the FRI
term, and a first sample held for a whole ``T``. With ``w_dcm = 1e8``,
``w_rate = 1e3`` and the short first sample it tracks as the SFC does
(0.084 / 0.242 mm) while the polygon is inactive. The exact penalty needs
``rho_1`` above the terminal rows' multiplier, which grows with ``w_dcm``:
``rho_1 = 1e8`` let the slack open on 1071 steps of the paper's double-support
run at ``w_dcm = 1e8`` although the terminal rows could be met; ``1e10``
keeps it shut (0 steps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config.settings import MPCSettings, field_spec
from ..errors import ParameterError
from ..model import LIPMParameters

#: longest prediction the condensed QP stays well-conditioned for, in [s]: its
#: Hessian's condition number grows like e^(2 w N T) (1.6e4 at 1 s, 1e9 at 2 s on
#: the NAO; its Cholesky factorisation fails between 3 and 4 s)
MAX_HORIZON_S = 3.0


def _check(key: str, value: Any) -> None:
    """Refuse ``value`` unless it is in the range ``[controller] key`` accepts (the one range, read off the settings).

    The settings' :class:`~fri_mpc.config.settings.Spec` holds each key's kind
    and range; a problem built in Python without a configuration is held to
    the same, with the same message (:class:`~fri_mpc.errors.ParameterError`
    naming ``controller.key``).
    """
    spec = field_spec(MPCSettings, key)
    number = not isinstance(value, bool) and isinstance(value, int if spec.kind == "int" else (int, float))
    ok = number and math.isfinite(value) and value <= spec.high
    ok = ok and (value > spec.low if spec.low_open else value >= spec.low)
    if not ok:
        raise ParameterError(f"controller.{key}", value, spec.expected())


@dataclass(frozen=True)
class MPCWeights:
    """Cost weights of the MPC (see the module docstring for the cost).

    Attributes
    ----------
    fri_per_m2:
        ``w_fri``, weight of the predicted eq.-(9) FRI error, in [1/m^2].
    dcm_per_m2:
        ``w_dcm``, weight of the DCM error, in [1/m^2].
    cop_rate_per_m2:
        ``w_rate``, weight of the CoP change between samples, in [1/m^2].
    terminal_slack_per_m2:
        ``rho_2``, quadratic penalty of the terminal slack, in [1/m^2].
    terminal_slack_linear_per_m:
        ``rho_1``, linear penalty of the terminal slack, in [1/m]. A linear
        term makes the penalty exact: the slack stays zero whenever the
        terminal constraint can be met and its multiplier is below ``rho_1``.
    """

    fri_per_m2: float
    dcm_per_m2: float
    cop_rate_per_m2: float
    terminal_slack_per_m2: float
    terminal_slack_linear_per_m: float

    def __post_init__(self) -> None:
        for key, value in self._keys().items():
            _check(key, value)

    def _keys(self) -> dict[str, float]:
        """``[controller]`` key -> this field's value."""
        return {"fri_weight": self.fri_per_m2, "dcm_weight": self.dcm_per_m2, "cop_rate_weight": self.cop_rate_per_m2,
                "terminal_slack_weight": self.terminal_slack_per_m2,
                "terminal_slack_linear_weight": self.terminal_slack_linear_per_m}

    @classmethod
    def from_settings(cls, settings: Any) -> "MPCWeights":
        """Weights from the validated ``[controller]`` settings (an :class:`~fri_mpc.config.MPCSettings`)."""
        return cls(
            fri_per_m2=settings.fri_weight,
            dcm_per_m2=settings.dcm_weight,
            cop_rate_per_m2=settings.cop_rate_weight,
            terminal_slack_per_m2=settings.terminal_slack_weight,
            terminal_slack_linear_per_m=settings.terminal_slack_linear_weight,
        )


@dataclass(frozen=True)
class MPCProblem:
    """The MPC to solve, independent of any solver.

    Attributes
    ----------
    model:
        The controller's LIPM (the prediction model).
    horizon:
        Number of predicted samples ``N`` (>= 2).
    period_s:
        MPC sample period ``T``, in [s] (the prediction grid; independent of
        the control period at which the MPC is re-solved).
    weights:
        Cost weights.
    max_polygon_edges:
        Rows ``R`` reserved per sample for the support polygon. Every sample
        is padded to ``R`` rows (a padded row reads ``0 p <= 1``), so the
        constraint sparsity never changes when the polygon does.
    cop_reserve_m:
        ``r``: how far inside its polygon each planned CoP of samples
        ``1..N-1`` stays, in [m] (capped per polygon at half its inradius).
    first_period_s:
        Duration of sample 0, in [s] (0: ``period_s``, a uniform grid). The
        controller sets it to its control period: ``p_0`` is applied for one
        control period and then re-planned, so the prediction holds it for
        exactly that long (see *First sample* above).
    """

    model: LIPMParameters
    horizon: int
    period_s: float
    weights: MPCWeights
    max_polygon_edges: int
    cop_reserve_m: float
    first_period_s: float = 0.0

    def __post_init__(self) -> None:
        _check("horizon", self.horizon)
        _check("mpc_period_s", self.period_s)
        if self.horizon * self.period_s > MAX_HORIZON_S + 1e-12:
            raise ParameterError(
                "controller.horizon",
                self.horizon,
                f"horizon x mpc_period_s <= {MAX_HORIZON_S} s (got {self.horizon * self.period_s:g} s: the pendulum's "
                "unstable mode grows as e^(w N T) and the condensed QP becomes numerically singular)",
            )
        _check("max_polygon_edges", self.max_polygon_edges)
        _check("cop_reserve_m", self.cop_reserve_m)
        f = self.first_period_s
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not 0.0 <= f <= self.period_s * (1 + 1e-12):
            raise ParameterError("controller.mpc_first_period_s", f, f"a duration in [0, mpc_period_s = {self.period_s:g}] s")

    @property
    def first_s(self) -> float:
        """Duration of sample 0, ``T_0``, in [s]."""
        return float(self.first_period_s) if self.first_period_s > 0 else float(self.period_s)

    @property
    def horizon_s(self) -> float:
        """Prediction horizon ``T_0 + (N - 1) T``, in [s]."""
        return self.first_s + (self.horizon - 1) * self.period_s

    @property
    def sample_offsets_s(self) -> np.ndarray:
        """Start of samples ``0..N`` after the present, in [s]: ``0, T_0, T_0 + T, ..., T_0 + (N-1) T``."""
        return np.concatenate([[0.0], self.first_s + self.period_s * np.arange(self.horizon)])

    @classmethod
    def from_settings(cls, model: LIPMParameters, settings: Any, control_period_s: float = 0.0) -> "MPCProblem":
        """Problem from the validated ``[controller]`` settings (read by attribute).

        ``mpc_first_period_s = 0`` means the control period ``control_period_s``
        (capped at ``mpc_period_s``; 0 there too: a uniform grid).
        """
        first = settings.mpc_first_period_s if settings.mpc_first_period_s > 0 else control_period_s
        first = min(float(first), float(settings.mpc_period_s))
        return cls(
            model=model,
            horizon=settings.horizon,
            period_s=settings.mpc_period_s,
            weights=MPCWeights.from_settings(settings),
            max_polygon_edges=settings.max_polygon_edges,
            cop_reserve_m=settings.cop_reserve_m,
            first_period_s=first,
        )
