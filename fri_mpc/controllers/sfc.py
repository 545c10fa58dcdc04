"""The paper's state-feedback controller (SFC), with and without the UDE.

Control law (paper eqs. (11)-(13) and (15)-(16)), per axis::

    u   = (1 / b) (u_a + v + u_d)
    u_a = -w2_u x                    (cancels the pendulum's unstable term)
    v   = xdd_des + Kd edot + Kp e,  e = x_des - x   (CoM error)
    u_d = -dhat                      (0 for plain SFC)

so that ``edd + Kd edot + Kp e = dhat - d``: the error poles are the roots of
``s^2 + Kd s + Kp``. The paper leaves ``u_a`` undefined; ``-w2_u x`` is the
reading under which its eq. (21) estimator is exact. ``w2_u`` and ``b`` are
the torque form of the model (``g / (Zc - h_a)``, ``1 / (m (Zc - h_a))``;
the paper's ``g / Zc`` and ``1 / (m Zc)`` with the ankle on the sole): the
law is in the ankle torque, so the pendulum it cancels is the one from the
ankle to the CoM.

*Which error.* The paper writes the PD on the FRI error. That loop is unstable
for every positive gain: substituting ``x_FRI = x - xdd / w2`` gives the
characteristic polynomial ``Kd s^3 + (Kp - w2) s^2 - w2 Kd s - w2 Kp``, whose
constant term is negative, so it always has a root in the right half plane
(the pendulum's divergent mode returns as an unstable zero dynamic). The PD
therefore acts on the CoM error of the reference whose eq.-(9) FRI is the
desired one; :func:`fri_error_pd_polynomial` keeps the other loop for study.

Gains from settling time and damping (paper Table I: 0.1 s, 1)::

    wn = 4 / (zeta ts),  Kp = wn^2,  Kd = 2 zeta wn       -> 1600, 80

The "4 / (zeta wn)" rule is the envelope rule of an underdamped pair; the true
2 % settling time of the designed pair is :func:`settling_time_2pct`
(0.146 s for Table I).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import ParameterError
from .base import Controller, ControllerContext, Measurement, register


@dataclass(frozen=True)
class PDGains:
    """PD gains of one axis: ``Kp`` in [1/s^2], ``Kd`` in [1/s], ``wn`` in [rad/s]."""

    kp: float
    kd: float
    natural_frequency_radps: float
    damping_ratio: float

    @classmethod
    def from_settling_time(cls, settling_time_s: float, damping_ratio: float) -> "PDGains":
        """``wn = 4 / (zeta ts)``, ``Kp = wn^2``, ``Kd = 2 zeta wn``."""
        if not (math.isfinite(settling_time_s) and settling_time_s > 0):
            raise ParameterError("controller.settling_time_s", settling_time_s, "a finite number > 0 (s)")
        if not (math.isfinite(damping_ratio) and damping_ratio > 0):
            raise ParameterError("controller.damping_ratio", damping_ratio, "a finite number > 0")
        wn = 4.0 / (damping_ratio * settling_time_s)
        return cls(wn * wn, 2.0 * damping_ratio * wn, wn, damping_ratio)

    def closed_loop_poles(self) -> np.ndarray:
        """Roots of ``s^2 + Kd s + Kp`` (CoM-error loop), in [1/s]."""
        return np.roots([1.0, self.kd, self.kp])

    def settling_time_2pct(self) -> float:
        return settling_time_2pct(self.natural_frequency_radps, self.damping_ratio)


def _step_response(t, wn, zeta):
    """Unit step response of ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (closed form)."""
    if abs(zeta - 1.0) < 1e-9:
        return 1.0 - (1.0 + wn * t) * np.exp(-wn * t)
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta * zeta)
        return 1.0 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    r = math.sqrt(zeta * zeta - 1.0)
    s1, s2 = -wn * (zeta - r), -wn * (zeta + r)
    return 1.0 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2)


@functools.lru_cache(maxsize=256)  # a pure function of its arguments, asked for by every run's report
def settling_time_2pct(natural_frequency_radps: float, damping_ratio: float, band: float = 0.02) -> float:
    """True settling time of a second-order step response into ``+/- band``, in [s].

    The last time ``|y(t) - 1| = band``: found on a dense grid, refined with
    Brent's method. For ``zeta = 1`` it is ``5.834 / wn``.
    """
    wn, zeta = natural_frequency_radps, damping_ratio
    t_end = 50.0 / (min(zeta, 1.0) * wn)
    t = np.linspace(0.0, t_end, 200001)
    err = np.abs(_step_response(t, wn, zeta) - 1.0) - band
    outside = np.nonzero(err > 0)[0]
    if len(outside) == 0:
        return 0.0
    i = outside[-1]
    f = lambda s: abs(_step_response(s, wn, zeta) - 1.0) - band  # noqa: E731
    return float(brentq(f, t[i], t[i + 1], xtol=1e-12))


def com_error_polynomial(gains: PDGains) -> np.ndarray:
    """Characteristic polynomial of the CoM-error loop: ``s^2 + Kd s + Kp``."""
    return np.array([1.0, gains.kd, gains.kp])


def fri_error_pd_polynomial(gains: PDGains, omega2: float) -> np.ndarray:
    """Characteristic polynomial of a PD on the FRI error (the paper's literal eq. (13)).

    ``Kd s^3 + (Kp - w2) s^2 - w2 Kd s - w2 Kp``: constant term negative, so a
    right-half-plane root for every ``Kp, Kd > 0``.
    """
    return np.array([gains.kd, gains.kp - omega2, -omega2 * gains.kd, -omega2 * gains.kp])


class _StateFeedback(Controller):
    """SFC of eqs. (11)-(13); with ``uses_estimator`` the robust law of eq. (15)."""


    def __init__(self, context: ControllerContext) -> None:
        super().__init__(context)
        s = context.settings
        ts, zeta = s.settling_time_s, s.damping_ratio
        self.gains = [PDGains.from_settling_time(float(ts[i]), float(zeta[i])) for i in range(2)]
        self._kp = np.array([g.kp for g in self.gains])
        self._kd = np.array([g.kd for g in self.gains])
        self._kp_list, self._kd_list = self._kp.tolist(), self._kd.tolist()
        self._omega2, self._b = self.model.torque_form_omega2, self.model.torque_gain  # torque form
        self._reference = context.reference
        # the reference's part of v depends on time alone: on a sampled reference, once for the run
        grid = getattr(context.reference, "grid", None)
        self._feedforward = None if grid is None else self._reference_term(grid).tolist()

    def _reference_term(self, ref) -> np.ndarray:
        """``xdd_des + Kd xdot_des + Kp x_des``: the part of v of eq. (13) that does not depend on the state."""
        return ref.com_acceleration_mps2 + self._kd * ref.com_velocity_mps + self._kp * ref.com_m

    def _control(self, measurement: Measurement, dhat_mps2: np.ndarray) -> np.ndarray:
        k = self._reference.index_of(measurement.time_s) if self._feedforward is not None else None
        f = self._feedforward[k] if k is not None else self._reference_term(self._reference.sample(measurement.time_s)).tolist()
        (kp0, kp1), (kd0, kd1), w2, b = self._kp_list, self._kd_list, self._omega2, self._b
        (x0, x1), (v0, v1), (d0, d1) = measurement.com_m.tolist(), measurement.com_velocity_mps.tolist(), dhat_mps2.tolist()
        # eq. (13): v = xdd_des + Kd (xdot_des - xdot) + Kp (x_des - x); u_a = -w2 x; u_d = -dhat (eq. (16), 0 for sfc)
        return np.array([(f[0] - kd0 * v0 - kp0 * x0 - w2 * x0 - d0) / b,  # eq. (11) / (15)
                         (f[1] - kd1 * v1 - kp1 * x1 - w2 * x1 - d1) / b])

    def report(self):
        out = super().report()
        out["gains"] = {
            "kp_per_s2": self._kp.tolist(),
            "kd_per_s": self._kd.tolist(),
            "settling_time_2pct_s": [g.settling_time_2pct() for g in self.gains],
        }
        return out


@register("sfc", uses_estimator=False, summary="paper's state feedback, eqs. (11)-(13), no estimator")
class SFC(_StateFeedback):
    pass


@register("sfc_ude", uses_estimator=True, summary="paper's robust SFC with the UDE, eqs. (15)-(21)")
class SFCWithUDE(_StateFeedback):
    pass
