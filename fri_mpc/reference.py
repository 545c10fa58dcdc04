"""Reference trajectories: the desired CoM motion and its eq.-(9) FRI.

A reference gives, at any time, the desired CoM position, velocity and
acceleration and the desired FRI ``x_des - xdd_des / w2`` (paper eq. (9)).
Every method is vectorised over time: ``sample(t)`` with ``t`` of shape
``(n,)`` returns arrays of shape ``(n, 2)`` (columns x, y).

:class:`PaperReference` is the paper's section II-E profile. Eq. (10) sets the
desired CoM acceleration::

    xdd_des(t) = w2 (C1 cosh(w s) + C2 sinh(w s)),   s = t - td

Written as ``w2 (P e^{w s} + M e^{-w s})`` with ``P = (C1 + C2) / 2`` and
``M = (C1 - C2) / 2`` and integrated twice from rest at the origin::

    xdot_des = w P e^{-w td} expm1(w t) - w M e^{w td} expm1(-w t)
    x_des    = P e^{-w td} (expm1(w t) - w t) + M e^{w td} (expm1(-w t) + w t)
    fri_des  = -(P e^{-w td} + M e^{w td}) - w t (P e^{-w td} - M e^{w td})

so the desired FRI is a ramp ``alpha + beta t``. The exponential form with
``expm1`` avoids the cancellation of ``C1 cosh + C2 sinh`` when ``C2 = -C1``
and the loss of digits near ``t = 0``. Unless ``C2 = -C1`` (``P = 0``) the
profile grows like ``e^{w t}``; :meth:`PaperReference.max_abs_com_m` lets a
caller refuse such a profile over a long run.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .model import LIPMParameters


@dataclass(frozen=True)
class ReferenceSample:
    """Desired motion at one or more times; each field has shape ``(..., 2)``."""

    com_m: np.ndarray
    com_velocity_mps: np.ndarray
    com_acceleration_mps2: np.ndarray
    fri_m: np.ndarray


class Reference(ABC):
    """Desired CoM motion and FRI, consistent with eq. (9) of the model."""

    @abstractmethod
    def sample(self, time_s) -> ReferenceSample:
        """Desired motion at ``time_s`` (scalar or array)."""


@dataclass(frozen=True)
class PaperReference(Reference):
    """Paper eq. (10) CoM profile integrated from rest at the origin.

    Attributes
    ----------
    params:
        Model the reference is expressed with (sets ``w``).
    c1_m, c2_m:
        ``(C_x1, C_y1)`` and ``(C_x2, C_y2)`` of eq. (10), in [m].
    switch_time_s:
        ``td``, the DSP-to-SSP change time (Table I: 0.1 s), in [s].
    """

    params: LIPMParameters
    c1_m: tuple[float, float] = (3e-4, 3e-4)
    c2_m: tuple[float, float] = (-3e-4, -3e-4)
    switch_time_s: float = 0.1

    def __post_init__(self) -> None:
        for name in ("c1_m", "c2_m"):
            v = getattr(self, name)
            if len(v) != 2 or not all(math.isfinite(float(c)) for c in v):
                raise ParameterError(f"reference.{name}", v, "two finite numbers [x, y] in m")
        if not (math.isfinite(self.switch_time_s) and self.switch_time_s >= 0):
            raise ParameterError("reference.switch_time_s", self.switch_time_s, "a finite number >= 0")

    @property
    def _pm(self):
        c1 = np.asarray(self.c1_m, dtype=float)
        c2 = np.asarray(self.c2_m, dtype=float)
        w, td = self.params.omega, self.switch_time_s
        # P e^{-w td} and M e^{w td}: the only combinations that appear.
        return 0.5 * (c1 + c2) * math.exp(-w * td), 0.5 * (c1 - c2) * math.exp(w * td)

    def sample(self, time_s) -> ReferenceSample:
        t = np.asarray(time_s, dtype=float)[..., None]
        w, w2 = self.params.omega, self.params.omega2
        p, m = self._pm
        with np.errstate(over="ignore"):
            ep = np.expm1(w * t)  # overflows to inf past w t ~ 709 (128 s on the NAO)
        em = np.expm1(-w * t)
        grows = p != 0.0  # per axis: P = 0 (C2 = -C1) has no e^{w t} term, however long the run
        com = _times(p, ep - w * t, grows) + m * (em + w * t)
        vel = w * (_times(p, ep, grows) - m * em)
        acc = w2 * (_times(p, ep + 1.0, grows) + m * (em + 1.0))
        fri = -(p + m) - w * t * (p - m)
        return ReferenceSample(com, vel, acc, np.broadcast_to(fri, com.shape).copy())

    def fri_ramp(self) -> tuple[np.ndarray, np.ndarray]:
        """``(alpha, beta)`` of the desired FRI ``alpha + beta t``, in [m] and [m/s]."""
        p, m = self._pm
        return -(p + m), -self.params.omega * (p - m)

    def max_abs_com_m(self, duration_s: float) -> float:
        """Largest ``|x_des|`` over ``[0, duration_s]`` (sampled finely), in [m]; inf past overflow."""
        t = np.linspace(0.0, duration_s, 2001)
        with np.errstate(over="ignore", invalid="ignore"):
            com = self.sample(t).com_m
        if not np.all(np.isfinite(com)):
            return math.inf
        return float(np.max(np.abs(com)))

    @property
    def is_bounded(self) -> bool:
        """Whether ``C2 = -C1`` on both axes (``P = 0``): no ``e^{w t}`` growth, a linear drift at most."""
        p, _ = self._pm
        return bool(np.all(p == 0.0))


def _times(coef: np.ndarray, factor: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """``coef * factor`` per axis, and exactly 0 on an axis where ``keep`` is False (0 * inf is not 0)."""
    with np.errstate(invalid="ignore"):
        return np.where(keep, coef * factor, 0.0)


class SampledReference(Reference):
    """A reference evaluated once on the control grid ``k T``, ``k = 0 .. n - 1``.

    ``sample(t)`` at a grid time returns the stored row (the same numbers the
    wrapped reference gives, computed once for the whole run instead of once
    per control step); any other time or an array of times is passed to the
    wrapped reference. Other attributes (a walking plan, say) are the wrapped
    reference's.
    """

    def __init__(self, reference: Reference, period_s: float, n_samples: int) -> None:
        self.wrapped = reference
        self.period_s = float(period_s)
        self.grid = self.wrapped.sample(np.arange(n_samples) * self.period_s)
        self.n_samples = int(n_samples)

    def index_of(self, time_s: float) -> int | None:
        """The grid index ``k`` with ``k T = time_s``, or None off the grid."""
        k = int(round(float(time_s) / self.period_s))
        if 0 <= k < self.n_samples and abs(k * self.period_s - float(time_s)) <= 1e-9 * self.period_s:
            return k
        return None

    def sample(self, time_s) -> ReferenceSample:
        if isinstance(time_s, (float, int)) or np.ndim(time_s) == 0:
            k = self.index_of(time_s)
            if k is not None:
                g = self.grid
                return ReferenceSample(g.com_m[k], g.com_velocity_mps[k], g.com_acceleration_mps2[k], g.fri_m[k])
        return self.wrapped.sample(time_s)

    def __getattr__(self, name: str):
        if name in ("wrapped", "grid", "n_samples", "period_s", "index_of"):  # not yet set (unpickling)
            raise AttributeError(name)
        return getattr(self.wrapped, name)
