"""A reference controller that knows the disturbance: it realises the closed-form bound.

With ankle torque only, the DCM ``xi = x + xdot / w`` obeys
``xi' = w (xi - p) + d / w`` and stays bounded only if
``xi(t) = integral_t^inf w e^{-w (s - t)} (p(s) - d(s) / w2) ds``
(formulation note, section 7). For ``d = A sin(t + phi)`` and a constant CoP
``c`` the bounded DCM is::

    xi*(t) = c - (A / w2) w (w sin(t + phi) + cos(t + phi)) / (w2 + 1)

and matching ``xi*(0)`` to the initial DCM fixes ``c``. The oracle commands
``p = c + k (xi - xi*)`` with ``k = 2`` (DCM error decays at rate
``w (k - 1)``), clipped to the support polygon. It keeps the foot flat exactly
when ``c`` lies inside the polygon; for the paper's ``d_y = A cos t`` from rest
at the origin that is ``A / (w2 + 1) <= 0.050 m``, i.e. ``A <= 1.58 m/s^2`` on
the NAO left sole. The benchmark's capability sweep uses it to check its own
bisection against that number. Only sinusoidal disturbances are supported;
it is not in the benchmark's controller matrix.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .base import Controller, ControllerContext, Measurement, register

DCM_GAIN = 2.0


@register("oracle_dcm", uses_estimator=False, summary="knows d exactly: the closed-form capability bound (reference only)",
          privileged=True)
class OracleDCM(Controller):
    """DCM controller with perfect knowledge of a sinusoidal disturbance (handed in as ``disturbance``)."""

    def __init__(self, context: ControllerContext, *, disturbance) -> None:
        super().__init__(context)
        d = disturbance
        self._amp = np.asarray(d.sine_amplitude_mps2, float)
        self._om = np.asarray(d.sine_frequency_radps, float)
        self._phi = np.asarray(d.sine_phase_rad, float)
        if not np.allclose(self._om, 1.0):
            raise ParameterError("disturbance.sine_frequency_radps", list(self._om), "[1.0, 1.0] for oracle_dcm")
        self._c = np.zeros(2)

    def _xi_star_minus_c(self, t: float) -> np.ndarray:
        w, w2 = self.model.omega, self.model.omega2
        ph = t + self._phi
        return -(self._amp / w2) * w * (w * np.sin(ph) + np.cos(ph)) / (w2 + 1.0)

    def _reset(self, m: Measurement) -> None:
        xi0 = m.com_m + m.com_velocity_mps / self.model.omega
        self._c = xi0 - self._xi_star_minus_c(m.time_s)

    def _control(self, m: Measurement, dhat: np.ndarray) -> np.ndarray:
        xi = m.com_m + m.com_velocity_mps / self.model.omega
        xi_star = self._c + self._xi_star_minus_c(m.time_s)
        p = self._c + DCM_GAIN * (xi - xi_star)
        p = self.context.support.polygon_at(m.time_s).project(p)
        return self._torque_from_cop(p)
