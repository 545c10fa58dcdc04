"""The interface every controller shares, and the registry that names them.

The simulator and the benchmark never branch on the controller type: they
call :meth:`Controller.reset` once and :meth:`Controller.step` every control
period. A controller is built from a :class:`ControllerContext` (what it may
know: its model of the robot, the reference, the support schedule, the control
period and its validated settings) by the factory registered under its name.

The disturbance estimator is wired here, once, for every controller
registered with ``uses_estimator=True``: each step the base class updates the
UDE from the measured velocity and hands the estimate ``dhat`` to the control
law (:meth:`Controller._control`). Which torque is then held over the period
is the loop's decision, not the controller's (the simulator holds the last
command after a controller exception and applies zero for a non-finite one):
the loop tells the controller through :meth:`Controller.applied`, and the
estimator's model learns that torque. A control law never builds, resets or
feeds an estimator itself.

No controller is given the true disturbance. A reference ("oracle")
controller that exists to realise a physical bound is registered with
``privileged=True``; :func:`make_controller` then hands it the true
disturbance through a separate keyword, and reports mark it as privileged.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from math import isfinite
from typing import Any, NamedTuple

import numpy as np

from ..errors import ParameterError
from ..model import LIPMParameters, torque_from_ground_cop
from ..reference import Reference
from ..support import SupportSchedule
from .estimation import LIPMDisturbanceEstimator
from .registry import register  # noqa: F401  (the decorator every controller module uses)


@dataclass(frozen=True)
class Measurement:
    """What the controller measures at one sample.

    Attributes
    ----------
    time_s:
        Sample time, in [s].
    com_m:
        CoM position ``[x, y]``, in [m].
    com_velocity_mps:
        CoM velocity ``[xdot, ydot]``, in [m/s].
    """

    time_s: float
    com_m: np.ndarray
    com_velocity_mps: np.ndarray

    def __post_init__(self) -> None:
        x, v = self.com_m, self.com_velocity_mps
        if type(x) is np.ndarray and type(v) is np.ndarray and x.shape == v.shape == (2,):
            return  # the simulator's case, checked at the cost of two attribute reads
        for name, value in (("com_m", x), ("com_velocity_mps", v)):
            if np.shape(value) != (2,):
                raise ParameterError(f"Measurement.{name}", value, "[x, y]: an array of shape (2,)")
            object.__setattr__(self, name, np.asarray(value, dtype=float))  # a list or tuple: held as an array

    @property
    def is_finite(self) -> bool:
        x, v = self.com_m, self.com_velocity_mps
        return (math.isfinite(self.time_s) and math.isfinite(x[0]) and math.isfinite(x[1])
                and math.isfinite(v[0]) and math.isfinite(v[1]))


class ControlCommand(NamedTuple):  # immutable; made every control period, cheaper than a frozen dataclass
    """Output of one controller step.

    Attributes
    ----------
    torque_Nm:
        Ankle torques ``[drives x (about y), drives y (about x)]``, in [N m].
    disturbance_estimate_mps2:
        The controller's estimate ``dhat`` of ``d`` per axis, in [m/s^2], or
        ``None`` when it has no estimator.
    footstep:
        A :class:`~fri_mpc.stepping.support.Footstep` (landing position in
        [m], touchdown time in [s]) for the stepping support, or ``None``
        (no step commanded this period; only a controller with ``can_step``).
    """

    torque_Nm: np.ndarray
    disturbance_estimate_mps2: np.ndarray | None = None
    footstep: Any = None


@dataclass(frozen=True)
class ControllerContext:
    """Everything a controller may know when it is built.

    ``model`` is the controller's belief about the robot; the simulated plant
    may differ from it (model mismatch). ``settings`` is the validated
    ``[controller]`` section and ``estimator`` the ``[estimator]`` section
    (typed settings objects, read by attribute). The true disturbance is not
    here: see :func:`make_controller`.
    """

    model: LIPMParameters
    reference: Reference
    support: SupportSchedule
    control_period_s: float
    settings: Any = None
    estimator: Any = None


class Controller(ABC):
    """Base of every controller: ``reset`` once, then ``step`` each period.

    A subclass implements the control law :meth:`_control` (measurement and
    disturbance estimate in, torque out) and, if it keeps state, :meth:`_reset`.
    :meth:`step` guards the loop: a measurement with NaN or inf (a sensor
    drop-out) is never passed to the control law; the previous command is held
    and the event counted in ``faults.bad_measurement_steps``.
    """

    #: registry name, whether it feeds the UDE estimate forward, and whether it
    #: reads the true disturbance; set by :func:`register`
    name: str = ""
    uses_estimator: bool = False
    privileged: bool = False
    #: whether the control law may command footsteps (``[stepping] enabled = true`` needs it)
    can_step: bool = False

    def __init__(self, context: ControllerContext) -> None:
        self.context = context
        self.model = context.model
        self._last = ControlCommand(np.zeros(2), None)
        self.bad_measurement_steps = 0
        self.estimator = None
        if self.uses_estimator:
            self.estimator = LIPMDisturbanceEstimator(context.model, context.control_period_s, context.estimator)
        self._zero_estimate = np.zeros(2)
        self._com_now_m = np.zeros(2)  # the CoM of the measurement being acted on (for _torque_from_cop)
        self._awaiting: tuple[list[float], list[float]] | None = None  # the sample whose applied torque is due
        self._footstep = None  # set by a stepping control law for the command of this period

    def reset(self, measurement: Measurement) -> None:
        """Start a run from ``measurement`` (clears all internal state)."""
        self.bad_measurement_steps = 0
        self._last = ControlCommand(np.zeros(2), None)
        self._awaiting = None
        self._footstep = None
        if self.estimator is not None:
            self.estimator.reset(measurement.com_velocity_mps)
        self._reset(measurement)

    def step(self, measurement: Measurement) -> ControlCommand:
        """Command for the period that starts at ``measurement.time_s``.

        The loop then says which torque it applies (:meth:`applied`). A caller
        that never does applies the command as it is: the next step tells the
        estimator so.
        """
        x, v = measurement.com_m, measurement.com_velocity_mps
        (x0, x1), (v0, v1) = x.tolist(), v.tolist()  # plain floats: cheaper than numpy here
        if not (isfinite(x0) and isfinite(x1) and isfinite(v0) and isfinite(v1) and isfinite(measurement.time_s)):
            self.bad_measurement_steps += 1
            return self._last
        self._com_now_m = x
        est = self.estimator
        if est is None:
            torque = np.asarray(self._control(measurement, self._zero_estimate), dtype=float)
            footstep, self._footstep = self._footstep, None
            self._last = ControlCommand(torque, None, footstep)
            return self._last
        if self._awaiting is not None:  # the last command was never acknowledged: it was applied as it was
            self.applied(self._last.torque_Nm)
        dhat = np.array(est.update_values([v0, v1]))  # paper eq. (21)
        # from here the estimator's model needs the torque held over this period, from applied(); the
        # measured state it is held from is that of this sample, whether or not the control law succeeds
        self._awaiting = ([x0, x1], [v0, v1])
        torque = np.asarray(self._control(measurement, dhat), dtype=float)
        footstep, self._footstep = self._footstep, None
        self._last = ControlCommand(torque, dhat, footstep)
        return self._last

    def applied(self, torque_Nm) -> None:
        """The torque the loop holds over the period of the last :meth:`step`, in [N m].

        The loop decides it (the command, the previous command after a failed
        step, zero for a non-finite command); the estimator's model learns it
        here. Without an estimator, or after a step that did not update the
        estimator (a bad measurement), there is nothing to learn.
        """
        awaiting = self._awaiting
        if awaiting is None:
            return
        self._awaiting = None
        u0, u1 = torque_Nm.tolist() if type(torque_Nm) is np.ndarray else (float(torque_Nm[0]), float(torque_Nm[1]))
        self.estimator.hold_values(awaiting[0], awaiting[1], [u0, u1])

    @property
    def last_command(self) -> ControlCommand:
        """The command of the last step (zero torque before the first)."""
        return self._last

    def report(self) -> dict[str, Any]:
        """Controller-specific metrics merged into ``metrics.json``."""
        out: dict[str, Any] = {"faults": {"bad_measurement_steps": self.bad_measurement_steps}}
        if self.estimator is not None:
            out["faults"]["estimate_clipped_steps"] = self.estimator.clip_count
        if self.privileged:
            out["privileged"] = "reads the true disturbance (reference controller, not realisable)"
        return out

    def _reset(self, measurement: Measurement) -> None:
        """Clear the control law's own state (the estimator is reset by :meth:`reset`)."""

    @abstractmethod
    def _control(self, measurement: Measurement, dhat_mps2: np.ndarray) -> np.ndarray:
        """Ankle torques ``[drives x, drives y]`` in [N m] for this period.

        ``dhat_mps2`` is the UDE estimate of ``d`` (zeros for a controller
        without an estimator).
        """

    # the one conversion for controllers whose decision is a CoP
    def _torque_from_cop(self, cop_m, com_m=None) -> np.ndarray:
        """Ankle torque that puts the ground CoP at ``cop_m`` [m] at the CoM ``com_m`` [m], in [N m].

        ``-m g p - m w2 h_a (x - p)`` (:func:`~fri_mpc.model.torque_from_ground_cop`
        with the model's ankle height; ``-m g p`` on the sole plane). ``com_m``
        defaults to the measured CoM of the current :meth:`step`.
        """
        return torque_from_ground_cop(self.model, cop_m, self._com_now_m if com_m is None else com_m)
