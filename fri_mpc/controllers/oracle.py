"""A reference controller that knows the disturbance: it realises the physical capability bound.

With ankle torque only, the DCM ``xi = x + xdot / w`` obeys
``xi' = w (xi - p) + d / w`` (the LIPM ``xddot = w2 (x - p) + d``). Its only
bounded solution is ``xi(t) = integral_t^inf w e^{-w (s - t)} (p(s) - d(s) / w2) ds``:
the DCM must equal a weighted mean of the future CoP minus the *disturbance
offset*::

    D(t) = (1 / w) integral_0^inf e^{-w u} d(t + u) du      [m]

(differentiating, ``D' = w D - d / w``). The weights ``w e^{-w (s - t)}`` are
positive and sum to one, so for a CoP history inside a convex sole the mean
lies in the sole: the robot can stay up (with the foot flat) from the state
at ``t = 0`` **only if** ``c = xi(0) + D(0)`` lies in the sole, and then the
constant CoP ``p = c`` does it (with it ``xi + D`` stays equal to ``c``).
So a controller that holds ``xi + D`` at ``c`` survives exactly when any CoP
history inside the sole can: it is the physical limit for any disturbance,
not only for the paper's sinusoid.

The oracle commands ``p = c + k (xi + D(t) - c)``, ``k = 2`` (with it
``e = xi + D - c`` obeys ``e' = w (1 - k) e``: the discretisation's small
errors decay at rate ``w``), projected onto the polygon in force, with ``c``
fixed at reset. ``D(t)`` is evaluated in closed form for every component of
:class:`~fri_mpc.disturbance.Disturbance` (:func:`dcm_offset_m`).

It is a reference for a constant sole (the capability sweeps): on a walk the
polygon moves and a fixed ``c`` is not the right target. It reads the true
disturbance (registered ``privileged``) and is not in the benchmark's
controller matrix.
"""

from __future__ import annotations

import math

import numpy as np

from ..disturbance import Disturbance
from .base import Controller, ControllerContext, Measurement, register

DCM_GAIN = 2.0


def dcm_offset_m(disturbance: Disturbance, omega: float, time_s: float) -> np.ndarray:
    """``D(t) = (1 / w) integral_0^inf e^{-w u} d(t + u) du`` per axis, in [m], in closed form.

    Per component of ``d``: a sinusoid ``A sin(W t + phi)`` gives
    ``A (w sin(W t + phi) + W cos(W t + phi)) / (w (w2 + W^2))``; a constant
    ``a`` gives ``a / w2``; a step ``a`` at ``t_s`` gives ``a / w2`` after it
    and ``a e^{-w (t_s - t)} / w2`` before; a push ``a`` over ``[t_0, t_1)``
    gives ``(a / w2) (e^{-w (max(t, t_0) - t)} - e^{-w (t_1 - t)})`` while
    ``t < t_1``, else 0.
    """
    w, w2, t = float(omega), float(omega) ** 2, float(time_s)
    amp = np.asarray(disturbance.sine_amplitude_mps2, float)
    om = np.asarray(disturbance.sine_frequency_radps, float)
    ph = om * t + np.asarray(disturbance.sine_phase_rad, float)
    D = amp * (w * np.sin(ph) + om * np.cos(ph)) / (w * (w2 + om * om))
    D = D + np.asarray(disturbance.constant_mps2, float) / w2
    step = np.asarray(disturbance.step_mps2, float)
    D = D + step / w2 * (1.0 if t >= disturbance.step_time_s else math.exp(-w * (disturbance.step_time_s - t)))
    for push in disturbance.pushes:
        end = push.start_s + push.duration_s
        if t < end:
            f = math.exp(-w * (max(t, push.start_s) - t)) - math.exp(-w * (end - t))
            D = D + np.asarray(push.acceleration_mps2, float) / w2 * f
    return D


@register("oracle_dcm", uses_estimator=False, summary="knows d exactly: the physical capability limit (reference only)",
          privileged=True)
class OracleDCM(Controller):
    """DCM controller with perfect knowledge of the disturbance (handed in as ``disturbance``)."""

    def __init__(self, context: ControllerContext, *, disturbance: Disturbance) -> None:
        super().__init__(context)
        self._d = disturbance
        self._c = np.zeros(2)

    def target_cop_m(self) -> np.ndarray:
        """``c = xi(0) + D(0)``: the constant CoP that keeps the DCM bounded, in [m] (after :meth:`reset`)."""
        return self._c.copy()

    def _reset(self, m: Measurement) -> None:
        w = self.model.omega
        xi0 = m.com_m + m.com_velocity_mps / w
        self._c = xi0 + dcm_offset_m(self._d, w, m.time_s)

    def _control(self, m: Measurement, dhat: np.ndarray) -> np.ndarray:
        w = self.model.omega
        xi = m.com_m + m.com_velocity_mps / w
        p = self._c + DCM_GAIN * (xi + dcm_offset_m(self._d, w, m.time_s) - self._c)
        p = self.context.support.polygon_at(m.time_s).project(p)
        return self._torque_from_cop(p)
