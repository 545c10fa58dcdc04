"""The exact LIPM plant: each horizontal axis ``xdd = w2_u x + b u + d``, sampled exactly.

This is the torque form of the model (:class:`~fri_mpc.model.LIPMParameters`:
``w2_u = g / (Zc - h_a)``, ``b = 1 / (m (Zc - h_a))``, the paper's
``g / Zc`` and ``1 / (m Zc)`` with the ankle on the sole, ``h_a = 0``).

Timing. The controller's torque is held over the control period ``T``
(zero-order hold); the plant is integrated at its own step ``h = T / M``
(default 0.1 ms). Within a step the held input enters through the exact
matrix exponential (:func:`fri_mpc.model.zoh`) and the disturbance through
Simpson's rule on the variation-of-constants integral::

    s(t+h) = e^{Ah} s(t) + G u + (h/6) [e^{Ah} E d(t) + 4 e^{Ah/2} E d(t+h/2) + E d(t+h)]

which is exact for any held input and fourth-order accurate in ``d``. Because
the plant is linear, the ``M`` steps of one period compose into one map
``s[k+1] = Phi s[k] + Gamma u[k] + sum_j W_j d(t_k + j h/2)``: the same
arithmetic as stepping ``M`` times, done once. The disturbance term depends on
time alone, so it is computed ahead in blocks of :data:`BLOCK` periods.

Contact. A :mod:`contact model <fri_mpc.plants.contact>` turns the demanded
ground CoP into the applied one (``ideal``: unchanged; ``rigid_foot``:
projected onto the sole of the moment). Both are ground CoPs at the start of
the period, :func:`~fri_mpc.model.ground_cop_from_torque` of the torque at
the true CoM position (``-u / (m g)`` when ``h_a = 0``); a projected CoP is
turned back into the torque that produces it there
(:func:`~fri_mpc.model.torque_from_ground_cop`), held over the period.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ..disturbance import Disturbance
from ..model import LIPMParameters, continuous_matrices, ground_cop_from_torque, torque_from_ground_cop, zoh
from ..support import SupportSchedule
from .base import NO_EXTRA, PlantContext, PlantState, PlantStep
from .contact import Contact, IdealContact, make_contact
from .registry import register_plant

#: control periods of disturbance input computed at once (memory stays small on long runs)
BLOCK = 4096


def period_map(params: LIPMParameters, plant_step_s: float, substeps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Phi, Gamma, W)`` of one control period of ``substeps`` plant steps (one axis).

    ``W`` has one row per half plant step: the weight of ``d(t_k + j h / 2)``,
    ``j = 0 .. 2M``, in the state update.
    """
    A, B, E = continuous_matrices(params)
    h, M = plant_step_s, substeps
    Ph, (Gh,) = zoh(A, [B], h)
    Ph2 = expm(A * h / 2)
    step_w = [h / 6 * (Ph @ E), 4 * h / 6 * (Ph2 @ E), h / 6 * E]  # Simpson weights of one plant step
    Gamma = np.zeros(2)
    W = np.zeros((2 * M + 1, 2))
    for n in range(M):
        Gamma = Ph @ Gamma + Gh
        later = np.linalg.matrix_power(Ph, M - 1 - n)
        for j in range(3):
            W[2 * n + j] += later @ step_w[j]
    return np.linalg.matrix_power(Ph, M), Gamma, W


class LIPMPlant:
    """The paper's pendulum as a :class:`~fri_mpc.plants.base.Plant` (``engine = "lipm"``).

    Parameters
    ----------
    params:
        The true robot (may differ from the controller's model).
    disturbance:
        ``d(t)``, applied exactly as above.
    support:
        Where the CoP may act, over time (for the contact model).
    control_period_s, plant_step_s:
        ``T`` and ``h``; ``T`` must be a whole multiple of ``h`` (checked by the build).
    contact:
        The contact model (default :class:`IdealContact`).
    """

    engine = "lipm"
    can_walk = True
    #: no signals beyond :class:`PlantStep`'s own
    extra_signals = NO_EXTRA

    def __init__(self, params: LIPMParameters, disturbance: Disturbance, support: SupportSchedule,
                 control_period_s: float, plant_step_s: float, contact: Contact | None = None) -> None:
        self.params = params
        self.disturbance = disturbance
        self.support = support
        self.contact = contact or IdealContact()
        self._ideal = isinstance(self.contact, IdealContact)  # every demand applied: no polygon to look up
        self.period_s = float(control_period_s)
        substeps = int(round(control_period_s / plant_step_s))
        Phi, Gamma, self._W = period_map(params, plant_step_s, substeps)
        (self._p00, self._p01), (self._p10, self._p11) = Phi.tolist()
        self._g0, self._g1 = Gamma.tolist()
        self._half_times = np.arange(2 * substeps + 1) * (plant_step_s / 2)
        self._w2, self._b, self._weight = params.torque_form_omega2, params.torque_gain, params.weight_N
        self._h_a = params.ankle_height_m
        self.reset(np.zeros(2), np.zeros(2))

    @classmethod
    def from_context(cls, ctx: PlantContext) -> "LIPMPlant":
        """The factory of ``plant.engine = "lipm"``: ``[plant] contact``, ``[simulation] plant_step_s``."""
        return cls(ctx.params, ctx.disturbance, ctx.support, ctx.control_period_s, ctx.simulation.plant_step_s,
                   make_contact(ctx.plant.contact))

    @property
    def contact_name(self) -> str:
        return self.contact.name

    def reset(self, com_m, com_velocity_mps) -> None:
        self._x = [float(com_m[0]), float(com_m[1])]
        self._v = [float(com_velocity_mps[0]), float(com_velocity_mps[1])]
        self._block_start = None

    def state(self) -> PlantState:
        return PlantState(np.array(self._x), np.array(self._v))

    def _load_block(self, k: int) -> None:
        """The disturbance input of periods ``k .. k + BLOCK - 1``, from time alone.

        Kept as flat lists of floats (index ``2 i + axis`` and ``4 i + 2 axis + state``): floats are not
        tracked by CPython's cyclic collector, so a block adds nothing for it to walk.
        """
        self._block_start = k
        t = (k + np.arange(BLOCK)) * self.period_s
        d = self.disturbance.value(t[:, None] + self._half_times[None, :])  # (BLOCK, 2M+1, 2 axes)
        self._d_flat = d[:, 0, :].ravel().tolist()
        self._w_flat = np.einsum("kja,js->kas", d, self._W).ravel().tolist()

    def advance(self, time_s: float, torque_Nm) -> PlantStep:
        k = int(round(time_s / self.period_s))
        start = self._block_start
        if start is None or not (start <= k < start + BLOCK):
            self._load_block(k)
            start = k
        i = k - start
        d_flat, w_flat = self._d_flat, self._w_flat
        x, v = self._x, self._v
        u0, u1 = (torque_Nm.tolist() if type(torque_Nm) is np.ndarray else (float(torque_Nm[0]), float(torque_Nm[1])))
        if self._h_a == 0.0:
            cop_dem = np.array([-u0 / self._weight, -u1 / self._weight])
        else:
            cop_dem = ground_cop_from_torque(self.params, np.array([u0, u1]), np.array(x))
        if self._ideal:
            cop_app = cop_dem
        else:
            cop_app = self.contact.applied_cop(cop_dem, self.support.polygon_at(time_s))
        if cop_app is not cop_dem:
            if self._h_a == 0.0:
                u0, u1 = -self._weight * float(cop_app[0]), -self._weight * float(cop_app[1])
            else:
                u0, u1 = torque_from_ground_cop(self.params, cop_app, np.array(x)).tolist()
        w2, b = self._w2, self._b
        acc = np.array([w2 * x[0] + b * u0 + d_flat[2 * i], w2 * x[1] + b * u1 + d_flat[2 * i + 1]])
        p00, p01, p10, p11, g0, g1 = self._p00, self._p01, self._p10, self._p11, self._g0, self._g1
        (x0, x1), (v0, v1) = x, v
        j = 4 * i  # w of this period: [x-axis position, x-axis velocity, y-axis position, y-axis velocity]
        self._x = [p00 * x0 + p01 * v0 + g0 * u0 + w_flat[j], p00 * x1 + p01 * v1 + g0 * u1 + w_flat[j + 2]]
        self._v = [p10 * x0 + p11 * v0 + g1 * u0 + w_flat[j + 1], p10 * x1 + p11 * v1 + g1 * u1 + w_flat[j + 3]]
        return PlantStep(np.array([u0, u1]), cop_app, acc)

    def fall_reason(self) -> str | None:
        return None  # the pendulum has no foot of its own to tip; the simulator's DCM test decides

    def report(self) -> dict:
        return {}  # nothing of its own to report


register_plant("lipm", None, LIPMPlant.from_context, can_walk=LIPMPlant.can_walk,
               summary="the exact LIPM, sampled exactly, with its contact model (plant.contact)")
