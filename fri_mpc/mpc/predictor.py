"""What the MPC assumes the disturbance does over its horizon.

The QP takes one disturbance value per predicted sample, ``d_k`` (held over
sample ``k``), and a terminal equivalent ``d_term`` (below). Two models:

``held`` (the first release's): ``d_k = d_term = dhat``, the estimate now.

``harmonic``: the disturbance is taken to be a sinusoid of a known frequency
``om`` (``controller.disturbance_frequency_radps``) with unknown amplitude and
phase, so that from its value ``a = d(t)`` and rate ``d'(t) = om b`` now::

    d(t + s) = a cos(om s) + b sin(om s)

*Value and rate from the estimator.* The UDE's estimate is the disturbance
through its filter, ``dhat = G_f d``. For the first-order filter
``G_f = 1 / (tau s + 1)``, ``d = dhat + tau dhat'`` exactly; for the
second-order one, to first order in ``om``, ``d = dhat + (2 zeta_f / w_f)
dhat'`` (the filter's lag ``L``, :func:`estimator_lag_s`). The rate
``dhat'`` is a first-order-filtered difference ``v`` of successive estimates
(time constant ``tau_v``, ``controller.disturbance_rate_time_constant_s``),
which lags ``dhat'`` by ``tau_v``; under the harmonic model
``dhat'' = -om^2 dhat``, so ``dhat' = v - tau_v om^2 dhat`` and
``d' = dhat' + L dhat'' = dhat' - L om^2 dhat`` (both to first order in
``om tau``). Hence ``a = dhat + L dhat'`` and ``b = d' / om``.

*Samples.* ``d_k`` is the model at the middle of sample ``k``.

*Terminal equivalent.* The plan ends capturable when a constant CoP ``c``
inside the polygon keeps the DCM bounded after the horizon. With
``xi' = w (xi - p) + d / w`` (the LIPM in DCM form) the bounded DCM is
``xi(t_N) = c - (1 / w) integral_0^inf w e^{-w u} d(t_N + u) du``, i.e.
``c = xi_N + d_term / w2`` with ``d_term = w integral_0^inf e^{-w u}
d(t_N + u) du``. For the held model ``d_term = dhat``; for the harmonic one,
with ``a_N, b_N`` the model's coefficients at the horizon's end,
``d_term = (w2 a_N + w om b_N) / (w2 + om^2)``.

The harmonic model is exact for a sinusoid at ``om`` (the paper's
``2 (sin t, cos t)`` at ``om = 1``); for a push that stays constant it
predicts a decay (``cos(om s)``), so ``held`` is the default.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError

MODELS = ("held", "harmonic")


def estimator_lag_s(estimator) -> np.ndarray:
    """Low-frequency lag ``L`` of the UDE's filter per axis, in [s] (``dhat ~ d(t - L)``).

    First order ``1 / (tau s + 1)``: ``tau``; second order
    ``w_f^2 / (s^2 + 2 zeta_f w_f s + w_f^2)``: ``2 zeta_f / w_f``; a filter
    built for zero error on ramps (``double_zero_error``): 0.
    """
    kind = estimator.filter
    if kind == "first_order":
        return np.asarray(estimator.time_constant_s, float)
    if kind == "second_order":
        return 2.0 * np.asarray(estimator.damping_ratio, float) / np.asarray(estimator.natural_frequency_radps, float)
    return np.zeros(2)


class DisturbancePredictor:
    """Forecast of the disturbance over the MPC horizon from the UDE estimate (module docstring).

    Parameters
    ----------
    model:
        ``"held"`` or ``"harmonic"``.
    offsets_s:
        ``(N + 1,)`` start of samples ``0..N`` after now, in [s] (the last
        one is the horizon's end).
    omega:
        ``w`` of the controller's LIPM, in [1/s].
    control_period_s:
        Time between two estimates, in [s].
    frequency_radps:
        ``om`` of the harmonic model, in [rad/s] (> 0).
    rate_time_constant_s:
        ``tau_v`` of the rate filter, in [s].
    lag_s:
        ``(2,)`` lag ``L`` of the estimator's filter per axis, in [s].
    """

    def __init__(self, model: str, offsets_s, omega: float, control_period_s: float, frequency_radps: float,
                 rate_time_constant_s: float, lag_s=(0.0, 0.0)) -> None:
        if model not in MODELS:
            raise ParameterError("controller.disturbance_model", model, "one of " + ", ".join(repr(m) for m in MODELS))
        if not (math.isfinite(frequency_radps) and frequency_radps > 0):
            raise ParameterError("controller.disturbance_frequency_radps", frequency_radps, "a frequency > 0 in [rad/s]")
        if not (math.isfinite(rate_time_constant_s) and rate_time_constant_s >= 0):
            raise ParameterError("controller.disturbance_rate_time_constant_s", rate_time_constant_s, "a time >= 0 in [s]")
        self.model = model
        off = np.asarray(offsets_s, float)
        self._mid = 0.5 * (off[:-1] + off[1:])  # middle of samples 0..N-1
        self._end = float(off[-1])
        self.omega, self.om = float(omega), float(frequency_radps)
        self.dt = float(control_period_s)
        self.tau_v = float(rate_time_constant_s)
        self.lag = np.asarray(lag_s, float)
        om, w = self.om, self.omega
        self._c, self._s = np.cos(om * self._mid)[:, None], np.sin(om * self._mid)[:, None]
        cN, sN = math.cos(om * self._end), math.sin(om * self._end)
        k = 1.0 / (w * w + om * om)
        # d_term = k (w2 a_N + w om b_N), a_N = a cN + b sN, b_N = -a sN + b cN
        self._ta = k * (w * w * cN - w * om * sN)
        self._tb = k * (w * w * sN + w * om * cN)
        self._out = np.empty((len(self._mid) + 1, 2))
        self.reset()

    def reset(self) -> None:
        """Forget the rate estimate (a new run)."""
        self._prev = None
        self.rate_mps3 = np.zeros(2)

    def forecast(self, dhat: np.ndarray) -> np.ndarray:
        """``dhat`` itself (held) or the ``(N + 1, 2)`` forecast ``[d_0 .. d_{N-1}, d_term]``, in [m/s^2]."""
        dhat = np.asarray(dhat, float)
        if self.model == "held":
            return dhat
        if self._prev is not None:  # rate: first-order filter on the difference of successive estimates
            g = self.dt / (self.tau_v + self.dt)
            self.rate_mps3 = self.rate_mps3 + g * ((dhat - self._prev) / self.dt - self.rate_mps3)
        self._prev = dhat.copy()
        om2 = self.om * self.om
        dhat_rate = self.rate_mps3 - self.tau_v * om2 * dhat
        a = dhat + self.lag * dhat_rate
        b = (dhat_rate - self.lag * om2 * dhat) / self.om
        out = self._out
        out[:-1] = a * self._c + b * self._s
        out[-1] = self._ta * a + self._tb * b
        return out.copy()
