"""The LIPM side of the disturbance estimator.

``ude`` is a generic estimator for ``xdd = f(x) + b u + d`` and knows nothing
about humanoids. This adapter feeds it the two things it needs from the
pendulum: the measured CoM velocity at each sample and the model's *mean*
acceleration over the coming control period. The mean is exact for the LIPM:
with the torque held (zero-order hold) and ``d = 0``, the exact discrete model
predicts ``v[k+1]``, and ``(v[k+1] - v[k]) / T`` is the mean of
``w2_u x(t) + b u`` over the period. That is the torque form of the model
(``w2_u = g / (Zc - h_a)``, ``b = 1 / (m (Zc - h_a))``,
:func:`fri_mpc.model.discretise` with ``form = "torque"``): the estimator
sees the torque the controller holds, not a CoP. The estimator then recovers the interval
mean of ``d`` from the measured velocity increment alone: no acceleration is
measured or differentiated (paper eq. (21)).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

import ude

from ..config.settings import EstimatorSettings
from ..errors import ConfigError, UnknownNameError
from ..model import LIPMParameters, discretise


def filter_keys(name: str) -> tuple[str, ...]:
    """The ``[estimator]`` keys that parameterise ude's filter ``name``: the filter class's fields.

    ``ude`` builds a filter from exactly its dataclass fields
    (:func:`ude.make_filter`), and each is named as an ``[estimator]`` key
    (``time_constant_s``, ``natural_frequency_radps``, ``damping_ratio``), so the
    keys are read off the class rather than listed a second time here. A filter
    ``ude`` does not have, or one with a parameter that is no ``[estimator]``
    key, is refused (:class:`~fri_mpc.errors.ConfigError` naming
    ``estimator.filter``): it would otherwise be built from settings that do
    not describe it.
    """
    cls = ude.FILTERS.get(name) if isinstance(name, str) else None
    if cls is None:
        raise UnknownNameError("estimator.filter", name, sorted(ude.FILTERS))
    keys = tuple(f.name for f in fields(cls))
    unknown = [k for k in keys if k not in EstimatorSettings.model_fields or k == "filter"]
    if unknown:
        raise ConfigError("estimator.filter", name, f"a filter whose parameters are [estimator] keys ({', '.join(unknown)} "
                          "is not one)")
    return keys


def make_filters(settings: Any) -> list["ude.Filter"]:
    """One filter per axis from the ``[estimator]`` settings (per-axis pairs, read by attribute).

    A parameter ude refuses raises :class:`~fri_mpc.errors.ConfigError`
    naming its key (``estimator.time_constant_s``) and the pair given.
    """
    name = settings.filter
    keys = filter_keys(name)
    filters = []
    for axis in range(2):
        params = {k: float(getattr(settings, k)[axis]) for k in keys}
        try:
            filters.append(ude.make_filter(name, **params))
        except ude.InvalidParameterError as exc:
            key = exc.name if exc.name in keys else "filter"
            value = getattr(settings, key) if key in keys else name
            raise ConfigError(f"estimator.{key}", value, f"{exc.expected} (filter {name!r}, axis {'xy'[axis]})") from None
    return filters


class LIPMDisturbanceEstimator:
    """UDE of both axes of a LIPM, sampled at the control period.

    Call :meth:`update` with the measured velocity at each sample to get
    ``dhat``, then :meth:`hold` with the measured state and the torque that
    will be held over the period. When both axes use the same filter (the
    usual case) one two-channel :class:`ude.DiscreteUDE` serves both;
    otherwise one per axis.
    """

    def __init__(self, model: LIPMParameters, period_s: float, settings: Any) -> None:
        """``settings``: the ``[estimator]`` settings (:class:`fri_mpc.config.EstimatorSettings`)."""
        d = discretise(model, period_s, form="torque")
        self._period_s = float(period_s)
        # mean acceleration over the period, (v[k+1] - v[k]) / T, with v[k+1] from the exact model
        self._ax = float(d.Ad[1, 0]) / self._period_s
        self._av = (float(d.Ad[1, 1]) - 1.0) / self._period_s
        self._au = float(d.Bd[1]) / self._period_s
        bound = settings.estimate_bound_mps2
        filters = make_filters(settings)
        if filters[0] == filters[1]:
            self._estimators = [ude.DiscreteUDE(filters[0], period_s, n_channels=2, estimate_bound=bound)]
        else:
            self._estimators = [ude.DiscreteUDE(f, period_s, n_channels=1, estimate_bound=bound) for f in filters]
        self._single = self._estimators[0] if len(self._estimators) == 1 else None
        self._at_reset_sample = True

    def reset(self, velocity_mps) -> None:
        """Start at rest with ``dhat = 0``; the first :meth:`update` (same sample) returns it."""
        v = np.asarray(velocity_mps, dtype=float)
        if len(self._estimators) == 1:
            self._estimators[0].reset(v)
        else:
            for axis, est in enumerate(self._estimators):
                est.reset(v[axis : axis + 1])
        self._at_reset_sample = True

    def update(self, velocity_mps) -> np.ndarray:
        """Estimate ``dhat`` (both axes) from the velocity measured now, in [m/s^2]."""
        return np.array(self.update_values([float(velocity_mps[0]), float(velocity_mps[1])]))

    def update_values(self, velocity_mps: list[float]) -> list[float]:
        """:meth:`update` on plain floats ``[vx, vy]``; a new list ``[dhat_x, dhat_y]``."""
        if self._at_reset_sample:  # no interval has elapsed since reset
            self._at_reset_sample = False
            return [0.0, 0.0]
        if self._single is not None:
            return self._single.update_values(velocity_mps)
        return [est.update_values(velocity_mps[axis : axis + 1])[0] for axis, est in enumerate(self._estimators)]

    def hold(self, position_m, velocity_mps, torque_Nm) -> None:
        """Record the held torque: the model's mean acceleration over the period."""
        self.hold_values([float(position_m[0]), float(position_m[1])], [float(velocity_mps[0]), float(velocity_mps[1])],
                         [float(torque_Nm[0]), float(torque_Nm[1])])

    def hold_values(self, position_m: list[float], velocity_mps: list[float], torque_Nm: list[float]) -> None:
        """:meth:`hold` on plain floats, ``[x, y]`` each."""
        ax, av, au = self._ax, self._av, self._au
        acc = [ax * position_m[0] + av * velocity_mps[0] + au * torque_Nm[0],
               ax * position_m[1] + av * velocity_mps[1] + au * torque_Nm[1]]
        if self._single is not None:
            self._single.hold_values(acc)
        else:
            for axis, est in enumerate(self._estimators):
                est.hold_values(acc[axis : axis + 1])

    @property
    def clip_count(self) -> int:
        """Clipped (axis, update) pairs since reset: an update that clips both axes counts twice."""
        return int(sum(int(est.channel_clip_counts.sum()) for est in self._estimators))
