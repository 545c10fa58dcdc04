"""Linear inverted pendulum model (LIPM) of a humanoid, per horizontal axis.

Each horizontal axis obeys (paper eq. (14))::

    xdd = w2 * x + b * u + d(t),     w2 = g / Zc,  b = 1 / (m Zc)

with ``u`` the ankle torque that drives that axis and ``d`` an unknown
acceleration disturbance. The ground reaction then acts at the centre of
pressure (CoP) ``p = -u / (m g)``, which gives the familiar form
``xdd = w2 (x - p) + d``.

Axis convention: index 0 is the x (sagittal) axis, driven by the ankle torque
*about the y axis* (the paper's ``u_x`` in eq. (4), ``u_y`` in eq. (7));
index 1 is the y (lateral) axis, driven by the torque about the x axis. Both
axes share one formula, as in the paper; arrays of shape ``(..., 2)`` hold
``[x, y]``.

Three quantities are called "FRI" in or around the paper; this module gives
each its own name so they cannot be confused (docs/formulation.md, section 2):

- :func:`fri_eq9` ``x - xdd / w2``: the tracking output (paper eq. (9)),
  equal to ``p - d / w2`` under the plant;
- :func:`fri_eq7` ``x - xdd / w2 + u / (m g)`` (paper eq. (7)), identically
  ``-d / w2`` whatever the torque: a disturbance read-out, never a tracking
  output;
- :func:`cop_from_torque` ``-u / (m g)``: the demanded CoP, the point the
  support polygon must contain for the foot to stay flat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

from .errors import check_positive


@dataclass(frozen=True)
class LIPMParameters:
    """Physical parameters of the pendulum (:meth:`from_settings` for a ``[plant]`` section).

    Attributes
    ----------
    mass_kg:
        Total mass m, in [kg].
    com_height_m:
        Constant CoM height Zc above the ground, in [m].
    gravity_mps2:
        Gravitational acceleration g, in [m/s^2].
    ankle_height_m:
        Height h_a of the ankle axis above the sole, in [m], ``0 <= h_a < Zc``.
        0 (default) is the paper's LIPM. With ``h_a > 0`` the model has two
        forms (see "Ankle above the sole" below): the **CoP form**
        ``xdd = w2 (x - p) + d`` in the ground CoP ``p`` (:attr:`omega2`,
        ``g / Zc``: the FRI, the DCM, the support-polygon constraint) and the
        **torque form** ``xdd = w2_u x + b u + d`` in the ankle torque ``u``
        (:attr:`torque_form_omega2` ``g / (Zc - h_a)`` and :attr:`torque_gain`
        ``1 / (m (Zc - h_a))``: the plant's integration, the SFC law, the
        estimator's mean acceleration). With ``h_a = 0`` the two coincide.
    """

    mass_kg: float
    com_height_m: float
    gravity_mps2: float
    ankle_height_m: float

    def __post_init__(self) -> None:
        check_positive("mass_kg", self.mass_kg, "kg")
        check_positive("com_height_m", self.com_height_m, "m")
        check_positive("gravity_mps2", self.gravity_mps2, "m/s^2")
        h = check_positive("ankle_height_m", self.ankle_height_m, "m", allow_zero=True)
        if h >= self.com_height_m:
            from .errors import ParameterError

            raise ParameterError("ankle_height_m", self.ankle_height_m,
                                 f"a height in [0, {self.com_height_m:g}) m (the CoM above the ankle: below Zc)")

    @classmethod
    def from_settings(cls, plant: Any) -> "LIPMParameters":
        """The pendulum of a ``[plant]`` section (a :class:`~fri_mpc.config.PlantSettings`, read by attribute).

        ``LIPMParameters.from_settings(PlantSettings())`` is the NAO of the
        paper's Table I: the defaults live in the settings only.
        """
        return cls(plant.mass_kg, plant.com_height_m, plant.gravity_mps2, plant.ankle_height_m)

    @property
    def omega2(self) -> float:
        """CoP form: squared natural frequency w2 = g / Zc, in [1/s^2] (``xdd = w2 (x - p) + d``)."""
        return self.gravity_mps2 / self.com_height_m

    @property
    def omega(self) -> float:
        """CoP form: natural frequency w = sqrt(g / Zc), in [1/s] (the DCM's)."""
        return math.sqrt(self.omega2)

    @property
    def leg_length_m(self) -> float:
        """Ankle-to-CoM height L = Zc - h_a, in [m]: the pendulum the ankle torque acts on."""
        return self.com_height_m - self.ankle_height_m

    @property
    def torque_form_omega2(self) -> float:
        """Torque form: g / (Zc - h_a), in [1/s^2] (``xdd = this * x + b u + d``); = :attr:`omega2` at h_a = 0."""
        return self.gravity_mps2 / self.leg_length_m

    @property
    def torque_gain(self) -> float:
        """Torque form: input gain b = 1 / (m (Zc - h_a)), in [1/(kg m^2)] (acceleration per torque)."""
        return 1.0 / (self.mass_kg * self.leg_length_m)

    @property
    def weight_N(self) -> float:
        """Weight m g, in [N]."""
        return self.mass_kg * self.gravity_mps2


# --------------------------------------------------------------------------
# Algebraic relations (vectorised: any broadcastable arrays)
# --------------------------------------------------------------------------


def cop_from_torque(params: LIPMParameters, torque_Nm: ArrayLike) -> np.ndarray:
    """CoP ``p = -u / (m g)`` of an ankle on the sole plane, in [m].

    The ground CoP when ``ankle_height_m = 0``; with the ankle above the sole
    use :func:`ground_cop_from_torque`.
    """
    return -np.asarray(torque_Nm, dtype=float) / params.weight_N


def torque_from_cop(params: LIPMParameters, cop_m: ArrayLike) -> np.ndarray:
    """Ankle torque ``u = -m g p`` that places the CoP at ``p`` with the ankle on the sole plane, in [N m].

    With the ankle above the sole use :func:`torque_from_ground_cop`.
    """
    return -params.weight_N * np.asarray(cop_m, dtype=float)


def acceleration(params: LIPMParameters, position_m: ArrayLike, torque_Nm: ArrayLike,
                 disturbance_mps2: ArrayLike = 0.0) -> np.ndarray:
    """CoM acceleration of the torque form ``w2_u x + b u + d`` (paper eq. (14) at h_a = 0), in [m/s^2]."""
    return (
        params.torque_form_omega2 * np.asarray(position_m, dtype=float)
        + params.torque_gain * np.asarray(torque_Nm, dtype=float)
        + np.asarray(disturbance_mps2, dtype=float)
    )


def fri_eq9(params: LIPMParameters, position_m: ArrayLike, acceleration_mps2: ArrayLike) -> np.ndarray:
    """FRI of paper eq. (9), ``x - xdd / w2``, in [m]: the tracking output."""
    return np.asarray(position_m, dtype=float) - np.asarray(acceleration_mps2, dtype=float) / params.omega2


def fri_eq7(params: LIPMParameters, position_m: ArrayLike, acceleration_mps2: ArrayLike,
            torque_Nm: ArrayLike) -> np.ndarray:
    """FRI of paper eq. (7), ``x - xdd / w2 - p``, in [m], ``p`` the ground CoP of the torque.

    ``p = -u / (m g)`` with the ankle on the sole (the paper's
    ``x - xdd / w2 + u / (m g)``); :func:`ground_cop_from_torque` otherwise.
    Under the plant this equals ``-d / w2`` exactly, whatever the torque: it
    reads out the disturbance and must not be used as a tracking output.
    """
    return fri_eq9(params, position_m, acceleration_mps2) - ground_cop_from_torque(params, torque_Nm, position_m)


def dcm(params: LIPMParameters, position_m: ArrayLike, velocity_mps: ArrayLike) -> np.ndarray:
    """Divergent component of motion ``xi = x + xdot / w``, in [m].

    It obeys ``xi' = w (xi - p) + d / w``: the only unstable mode of the LIPM.
    """
    return np.asarray(position_m, dtype=float) + np.asarray(velocity_mps, dtype=float) / params.omega


# --------------------------------------------------------------------------
# State-space form, per axis: state s = [x, xdot]
# --------------------------------------------------------------------------


#: the two input forms of the model (see :class:`LIPMParameters`)
FORMS = ("torque", "cop")


def continuous_matrices(params: LIPMParameters, form: str = "torque") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous-time matrices of one axis, ``s' = A s + B u + E d``.

    ``form = "torque"``: the input is the ankle torque in [N m]
    (``A[1, 0] = g / (Zc - h_a)``, ``B[1] = 1 / (m (Zc - h_a))``);
    ``form = "cop"``: the input is the ground CoP in [m]
    (``A[1, 0] = g / Zc``, ``B[1] = -g / Zc``). Identical dynamics; the
    forms differ in their matrices only when ``ankle_height_m > 0``.

    Returns
    -------
    A : (2, 2) array
    B : (2,) array, input gain
    E : (2,) array, input gain of the disturbance in [m/s^2]
    """
    if form == "torque":
        A = np.array([[0.0, 1.0], [params.torque_form_omega2, 0.0]])
        B = np.array([0.0, params.torque_gain])
    elif form == "cop":
        A = np.array([[0.0, 1.0], [params.omega2, 0.0]])
        B = np.array([0.0, -params.omega2])
    else:
        from .errors import UnknownNameError

        raise UnknownNameError("form", form, list(FORMS))
    E = np.array([0.0, 1.0])
    return A, B, E


@dataclass(frozen=True)
class DiscreteLIPM:
    """Exact zero-order-hold discretisation of one axis at period ``period_s``.

    ``s[k+1] = Ad s[k] + Bd u[k] + Ed d[k]`` holds exactly when ``u`` and ``d``
    are constant over each period (computed with a matrix exponential, not
    Euler); ``u`` is the torque or the ground CoP as ``form`` says.
    """

    params: LIPMParameters
    period_s: float
    Ad: np.ndarray
    Bd: np.ndarray
    Ed: np.ndarray
    form: str = "torque"

    @property
    def Bcop(self) -> np.ndarray:
        """Input gain of a held ground CoP, in [m] -> state.

        The CoP form's ``Bd``; from the torque form ``-m g Bd``, which is
        a held CoP only with the ankle on the sole (with ``h_a > 0`` a held
        torque is not a held ground CoP: discretise with ``form = "cop"``).
        """
        if self.form == "cop":
            return self.Bd
        if self.params.ankle_height_m != 0.0:
            from .errors import ParameterError

            raise ParameterError("plant.ankle_height_m", self.params.ankle_height_m,
                                 "0 for a CoP gain of the torque-form model (use discretise(..., form='cop'))")
        return -self.params.weight_N * self.Bd


def zoh(A: np.ndarray, inputs: list[np.ndarray], period_s: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """Exact zero-order-hold discretisation ``(e^{A T}, [int_0^T e^{A s} ds b for b in inputs])``.

    One augmented matrix exponential ``expm([[A, B], [0, 0]] T)``: the single
    place where the project discretises a linear system (the controllers'
    model, the estimator's mean acceleration, the simulated plant).
    """
    n, m = A.shape[0], len(inputs)
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    for j, b in enumerate(inputs):
        M[:n, n + j] = b
    Phi = expm(M * period_s)
    return Phi[:n, :n].copy(), [Phi[:n, n + j].copy() for j in range(m)]


def discretise(params: LIPMParameters, period_s: float, form: str = "torque") -> DiscreteLIPM:
    """Exact ZOH discretisation of one LIPM axis in the given input form (see :func:`zoh`).

    With the ankle on the sole the CoP form is computed as ``-m g`` times the
    torque form's input gain, so that both forms give the same numbers bit
    for bit as before the two forms existed.
    """
    check_positive("period_s", period_s, "s")
    if form == "cop" and params.ankle_height_m == 0.0:
        t = discretise(params, period_s, "torque")
        return DiscreteLIPM(params, t.period_s, t.Ad, -params.weight_N * t.Bd, t.Ed, "cop")
    A, B, E = continuous_matrices(params, form)
    Ad, (Bd, Ed) = zoh(A, [B, E], period_s)
    return DiscreteLIPM(params, float(period_s), Ad, Bd, Ed, form)


def free_response(params: LIPMParameters, position0_m: float | np.ndarray, velocity0_mps: float | np.ndarray,
                  time_s: ArrayLike) -> np.ndarray:
    """Closed-form motion ``x0 cosh(w t) + (v0 / w) sinh(w t)`` with the ground CoP at 0, in [m]."""
    w = params.omega
    t = np.asarray(time_s, dtype=float)
    return position0_m * np.cosh(w * t) + velocity0_mps / w * np.sinh(w * t)


# --------------------------------------------------------------------------
# Ankle above the sole: the ground CoP differs from -u / (m g)
# --------------------------------------------------------------------------
#
# With the ankle axis at height h_a above the sole, moment balance of a
# massless foot about the ankle gives the ground CoP. Forces on the foot: the
# ground reaction G at (p, 0) and, at the ankle (0, h_a), the reaction -F of
# the force F it exerts on the leg, and the reaction -u of the ankle torque u
# it exerts on the leg. For a massless leg, F is the force on the point mass,
# F = m (xdd - d, g) (the mass carries gravity and the disturbance force m d).
# The massless foot has G = F; the y component of its moments about the
# ankle (the x axis; the y axis is the same with signs mirrored) is, with the
# ground point at (p, -h_a) relative to the ankle,
#
#     -h_a G_x - p G_z - u = 0,    G_x = m (xdd - d),  G_z = m g
#
# so ``p = -u / (m g) - h_a (xdd - d) / g``. With h_a = 0 this is the LIPM's
# ``p = -u / (m g)``. Moment balance of the whole system about p gives the
# other relation, ``xdd = w2 (x - p) + d`` with ``w2 = g / Zc`` (Zc the CoM
# height above the ground): the CoP form of the LIPM does not change. The two
# together eliminate xdd: ``xdd - d = w2 (x - p)``, hence
#
#     p = -(Zc u / (m g) + h_a x) / (Zc - h_a)
#     u = -m g p - m w2 h_a (x - p)
#
# The disturbance cancels: the ground CoP a torque produces, and the torque a
# desired ground CoP needs, depend on the CoM position only, not on d or its
# estimate. In torque form the pendulum is shorter,
# ``xdd = g x / (Zc - h_a) + u / (m (Zc - h_a)) + d``.


def check_ankle_height(params: LIPMParameters, ankle_height_m: float, name: str = "plant.ankle_height_m") -> float:
    """``ankle_height_m`` as a float if ``0 <= h_a < Zc`` (the CoM above the ankle), else ParameterError."""
    from .errors import ParameterError

    h = check_positive(name, ankle_height_m, "m", allow_zero=True)
    if h >= params.com_height_m:
        raise ParameterError(name, ankle_height_m, f"a height in [0, {params.com_height_m:g}) m (below the CoM height Zc)")
    return h


def ground_cop_from_acceleration(params: LIPMParameters, torque_Nm: ArrayLike, com_acceleration_mps2: ArrayLike,
                                 disturbance_mps2: ArrayLike = 0.0) -> np.ndarray:
    """Ground CoP of a massless foot, ``p = -u / (m g) - h_a (xdd - d) / g``, in [m].

    The measured form: the torque, the CoM acceleration and the disturbance
    as they acted; ``h_a`` is ``params.ankle_height_m``.
    """
    g = params.gravity_mps2
    xdd = np.asarray(com_acceleration_mps2, dtype=float)
    h = params.ankle_height_m
    return cop_from_torque(params, torque_Nm) - h * (xdd - np.asarray(disturbance_mps2, dtype=float)) / g


def ground_cop_from_torque(params: LIPMParameters, torque_Nm: ArrayLike, position_m: ArrayLike) -> np.ndarray:
    """Ground CoP the ankle torque produces at CoM position ``x``: ``-(Zc u / (m g) + h_a x) / (Zc - h_a)``, in [m].

    The model form of :func:`ground_cop_from_acceleration` (``xdd - d``
    eliminated with ``xdd = w2 (x - p) + d``); independent of ``d``. With
    ``h_a = 0`` it is :func:`cop_from_torque` (computed as that, bit for bit).
    """
    h = params.ankle_height_m
    if h == 0.0:
        return cop_from_torque(params, torque_Nm)
    zc = params.com_height_m
    u = np.asarray(torque_Nm, dtype=float)
    x = np.asarray(position_m, dtype=float)
    return -(zc * u / params.weight_N + h * x) / (zc - h)


def torque_from_ground_cop(params: LIPMParameters, cop_m: ArrayLike, position_m: ArrayLike) -> np.ndarray:
    """Ankle torque that puts the ground CoP at ``p`` at CoM position ``x``: ``-m g p - m w2 h_a (x - p)``, in [N m].

    Inverse of :func:`ground_cop_from_torque`. No disturbance estimate is
    needed: ``d`` cancels between the foot's and the whole body's moment
    balances. With ``h_a = 0`` it is :func:`torque_from_cop` (bit for bit).
    """
    h = params.ankle_height_m
    if h == 0.0:
        return torque_from_cop(params, cop_m)
    p = np.asarray(cop_m, dtype=float)
    x = np.asarray(position_m, dtype=float)
    return -params.weight_N * p - params.mass_kg * params.omega2 * h * (x - p)
