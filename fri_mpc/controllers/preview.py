"""ZMP preview control (Kajita et al. 2003), realised on the LIPM plant.

Planning model, per axis (the cart-table): state ``X = [x, xdot, xddot]``,
input the CoM jerk ``u`` held over one control period ``T``, output the ZMP of
the cart-table ``z = x - xddot / w2``, which is the eq.-(9) FRI. Exact
discretisation::

    X+ = A X + B u,   A = [[1, T, T^2/2], [0, 1, T], [0, 0, 1]],
                      B = [T^3/6, T^2/2, T],   z = C X,  C = [1, 0, -1/w2]

Gains (Katayama et al. 1985, as used by Kajita 2003): the incremental system
with state ``[e_k, dX_k]`` (``e = z - z_ref``, ``dX_k = X_k - X_{k-1}``)::

    At = [[1, C A], [0, A]],   Bt = [C B; B],   cost  sum Qe e^2 + dX' Qx dX + R du^2

``P`` from :func:`scipy.linalg.solve_discrete_are`; with
``S = R + Bt' P Bt`` and ``It = [1, 0, 0, 0]'``, ``Ft = [C A; A]``::

    Gi = S^-1 Bt' P It,   Gx = S^-1 Bt' P Ft,   Ac = At - Bt S^-1 Bt' P At
    Gp(1) = -Gi,  X_1 = -Ac' P It,  Gp(j) = S^-1 Bt' X_{j-1},  X_j = Ac' X_{j-1}

and the control law ``u_k = -Gi sum_{i<=k} e_i - Gx X_k - sum_{j=1}^{NL} Gp(j) z_ref[k+j]``.

What is planned and what is applied. Each control step the state is the
measured CoM position and velocity and the *model's* acceleration under the
CoP held since the last step, ``xddot = w2 (x - p_prev) + dhat``; the law above
gives the jerk, the cart-table predicts ``X+`` and with it the planned ZMP at
the next sample ``z+ = C X+``. The LIPM cannot take a jerk: its input is the
CoP. The controller commands the CoP that realises the planned ZMP,
``p = z+ + dhat / w2`` (for ``preview`` ``dhat = 0``, so the demanded CoP equals
the planned ZMP), held over the period, as the ankle torque that puts the
ground CoP there at the measured CoM, ``u = -m g p - m w2 h_a (x - p)``
(:func:`fri_mpc.model.torque_from_ground_cop` with the model's ankle height
``h_a``; ``-m g p`` with the ankle on the sole). Under the plant
``xddot = w2 (x - p) + d``, so the realised FRI is
``p - d / w2 = z+ + (dhat - d) / w2``: the planned ZMP exactly when the
estimate is right.

``preview_ude`` feeds the UDE estimate forward in both places (the model
acceleration and the CoP shift): equivalently it tracks the CoP reference
``z_ref + dhat / w2``. Neither controller looks at the support polygon: the
demanded CoP may leave the foot (the benchmark shows when).

Settings: the preview window is ``horizon * mpc_period_s`` (1 s by default,
``NL`` control periods); ``preview_zmp_weight`` (``Qe``, [1/m^2]),
``preview_jerk_weight`` (``R``, [s^6/m^2]) and ``preview_state_weight``
(``Qx = q I``, [1/m^2]) set the cost per control period.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import solve_discrete_are

from ..errors import ParameterError, check_positive
from ..model import LIPMParameters
from ..mpc.window import HorizonWindow
from .base import Controller, ControllerContext, Measurement, register


def cart_table(params: LIPMParameters, period_s: float):
    """Exact discrete cart-table of one axis: ``(A (3, 3), B (3,), C (3,))``."""
    T = float(period_s)
    A = np.array([[1.0, T, T * T / 2.0], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
    B = np.array([T**3 / 6.0, T * T / 2.0, T])
    C = np.array([1.0, 0.0, -1.0 / params.omega2])
    return A, B, C


@dataclass(frozen=True)
class PreviewGains:
    """Gains of the preview controller of one axis (module docstring).

    Attributes
    ----------
    period_s:
        Control period ``T`` the gains are for, in [s].
    integral:
        ``Gi``, gain on the summed ZMP error, in [1/(m s^3)] per [m].
    state:
        ``Gx`` (3,), gains on ``[x, xdot, xddot]``.
    preview:
        ``Gp(j)``, ``j = 1..NL``, gains on the future ZMP reference.
    riccati:
        ``P`` (4, 4), the DARE solution of the incremental system.
    A, B, C:
        The cart-table.
    At, Bt, Qt, R:
        The incremental system and its weights (for checks).
    """

    period_s: float
    integral: float
    state: np.ndarray
    preview: np.ndarray
    riccati: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    At: np.ndarray
    Bt: np.ndarray
    Qt: np.ndarray
    R: float

    @property
    def n_preview(self) -> int:
        return len(self.preview)

    def closed_loop_matrix(self) -> np.ndarray:
        """``Ac = At - Bt K`` of the incremental system (stable: spectral radius < 1)."""
        K = np.concatenate([[self.integral], self.state])
        return self.At - np.outer(self.Bt, K)


def preview_gains(
    params: LIPMParameters,
    period_s: float,
    n_preview: int,
    zmp_weight: float,
    jerk_weight: float,
    state_weight: float,
) -> PreviewGains:
    """Kajita's preview gains for the cart-table at ``period_s`` (module docstring)."""
    if isinstance(n_preview, bool) or not isinstance(n_preview, int) or n_preview < 1:
        raise ParameterError("controller.horizon", n_preview, "a preview of at least one sample")
    qe = check_positive("controller.preview_zmp_weight", zmp_weight, "1/m^2")
    r = check_positive("controller.preview_jerk_weight", jerk_weight, "s^6/m^2")
    qx = check_positive("controller.preview_state_weight", state_weight, "1/m^2", allow_zero=True)
    A, B, C = cart_table(params, period_s)
    At = np.zeros((4, 4))
    At[0, 0] = 1.0
    At[0, 1:] = C @ A
    At[1:, 1:] = A
    Bt = np.concatenate([[C @ B], B])
    Qt = np.diag([qe, qx, qx, qx])
    P = solve_discrete_are(At, Bt[:, None], Qt, np.array([[r]]))
    S = r + Bt @ P @ Bt
    It = np.array([1.0, 0.0, 0.0, 0.0])
    Ft = np.vstack([C @ A, A])
    gi = float(Bt @ P @ It / S)
    gx = (Bt @ P @ Ft) / S
    Ac = At - np.outer(Bt, Bt @ P @ At) / S
    gp = np.empty(n_preview)
    gp[0] = -gi
    X = -Ac.T @ P @ It
    for j in range(1, n_preview):
        gp[j] = Bt @ X / S
        X = Ac.T @ X
    return PreviewGains(float(period_s), gi, gx, gp, P, A, B, C, At, Bt, Qt, r)


class _Preview(Controller):
    """Shared by ``preview`` and ``preview_ude``."""


    def __init__(self, context: ControllerContext) -> None:
        super().__init__(context)
        s = context.settings
        dt = context.control_period_s
        horizon = s.horizon
        period = s.mpc_period_s
        if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1:
            raise ParameterError("controller.horizon", horizon, "an integer >= 1 (samples)")
        period = check_positive("controller.mpc_period_s", period, "s")
        self.preview_time_s = horizon * period
        n_preview = max(1, int(round(self.preview_time_s / dt)))
        self.gains = preview_gains(
            context.model,
            dt,
            n_preview,
            s.preview_zmp_weight,
            s.preview_jerk_weight,
            s.preview_state_weight,
        )
        # the reference at t, t + dt, ..., t + NL dt (the support is not used)
        self.window = HorizonWindow(
            context.reference, context.support, context.model.omega, n_preview + 1, dt, dt, rows=0, reserve_m=0.0,
            polygons=False
        )
        self._gp = self.gains.preview

    def _reset(self, measurement: Measurement) -> None:
        self._error_sum = np.zeros(2)
        self._cop_prev = np.array(measurement.com_m, dtype=float)  # at rest: CoP under the CoM

    def _control(self, measurement: Measurement, dhat: np.ndarray) -> np.ndarray:
        m, g = self.model, self.gains
        x, xd = np.asarray(measurement.com_m, float), np.asarray(measurement.com_velocity_mps, float)
        acc = m.omega2 * (x - self._cop_prev) + dhat  # model acceleration under the held CoP
        X = np.vstack([x, xd, acc])  # (3, axes)
        ref = self.window.at(measurement.time_s).fri_ref_m  # (NL + 1, 2): z_ref[k..k+NL]
        self._error_sum += g.C @ X - ref[0]
        jerk = -g.integral * self._error_sum - g.state @ X - self._gp @ ref[1:]
        X_next = g.A @ X + np.outer(g.B, jerk)
        zmp_planned = g.C @ X_next  # planned ZMP (= eq.-(9) FRI) at the next sample
        cop = zmp_planned + dhat / m.omega2
        self._cop_prev = cop
        return self._torque_from_cop(cop)  # the ground CoP at the measured CoM (ankle height aware)

    def report(self) -> dict[str, Any]:
        out = super().report()
        g = self.gains
        out["preview"] = {
            "preview_time_s": self.preview_time_s,
            "n_preview": g.n_preview,
            "integral_gain": g.integral,
            "state_gains": g.state.tolist(),
            "closed_loop_spectral_radius": float(np.max(np.abs(np.linalg.eigvals(g.closed_loop_matrix())))),
        }
        return out


@register("preview", uses_estimator=False, summary="Kajita 2003 ZMP preview control (cart-table), unconstrained")
class Preview(_Preview):
    pass


@register("preview_ude", uses_estimator=True, summary="Kajita 2003 preview control with the UDE estimate fed forward")
class PreviewWithUDE(_Preview):
    pass
