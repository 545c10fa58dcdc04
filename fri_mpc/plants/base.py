"""The plant interface: what the simulator drives, whatever the physics engine.

The simulator (:mod:`fri_mpc.simulation`) never branches on the engine, and
it asks a plant only what :class:`Plant` declares (no attribute is looked up
optionally). Every control period it asks the plant for the true CoM state,
hands the applied ankle torque to :meth:`Plant.advance`, records the
:class:`PlantStep` that comes back and asks :meth:`Plant.fall_reason`; at the
end it merges :meth:`Plant.report` into ``metrics.json``. A plant is built by
the factory registered under its engine name (:mod:`.registry`) from a
:class:`PlantContext`. The disturbance is part of the world, so a plant is built with it and
applies ``d(t)`` itself over the period (the LIPM through its exact discrete
map, a multibody engine as the force ``m d`` on the CoM body).

Signals every plant reports (units in the names) are the fields of
:class:`PlantStep`; an engine adds its own under ``extra`` (for example
``foot_tilt_rad``, ``cop_measured_m``, ``leg_force_N``), declared up front in
:attr:`Plant.extra_signals`, and those become columns of the log as well.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Mapping, NamedTuple, Protocol, runtime_checkable

import numpy as np

from ..disturbance import Disturbance
from ..model import LIPMParameters
from ..support import SupportSchedule

#: the ``extra`` of a plant that reports nothing of its own (read-only, shared)
NO_EXTRA: Mapping = MappingProxyType({})


# PlantState and PlantStep are immutable named tuples rather than frozen dataclasses: one of each is made every
# control period, and a named tuple costs 0.35 us to build against 0.57 and 0.93 us for the dataclasses (measured)
class PlantState(NamedTuple):
    """The true horizontal CoM state at a sample: ``[x, y]`` each, in [m] and [m/s]."""

    com_m: np.ndarray
    com_velocity_mps: np.ndarray


class PlantStep(NamedTuple):
    """What the plant did over one control period, read at its start.

    Attributes
    ----------
    torque_applied_Nm:
        Ankle torques that reached the body ``[drives x, drives y]``, in [N m].
    cop_applied_m:
        Ground centre of pressure of the applied reaction, in [m].
    com_acceleration_mps2:
        Horizontal CoM acceleration at the start of the period, in [m/s^2].
    extra:
        Engine-specific signals of this sample: name (with unit) -> value, a
        float or a 2-vector.
    """

    torque_applied_Nm: np.ndarray
    cop_applied_m: np.ndarray
    com_acceleration_mps2: np.ndarray
    extra: Mapping = NO_EXTRA


@dataclass(frozen=True)
class PlantContext:
    """Everything a plant's factory is given (:func:`~fri_mpc.plants.registry.register_plant`).

    Attributes
    ----------
    params:
        The true robot (may differ from the controller's model).
    disturbance:
        The true ``d(t)``, which the plant applies itself.
    support:
        Where the CoP may act, over time (a walk: the footstep schedule).
    control_period_s:
        Period of :meth:`Plant.advance`, in [s].
    plant:
        The ``[plant]`` settings (:class:`fri_mpc.config.PlantSettings`).
    simulation:
        The ``[simulation]`` settings (:class:`fri_mpc.config.SimulationSettings`).
    settings:
        The plant's own section (``[mujoco]`` for ``mujoco``), ``None`` when
        it is registered without one.
    """

    params: LIPMParameters
    disturbance: Disturbance
    support: SupportSchedule
    control_period_s: float
    plant: Any
    simulation: Any
    settings: Any = None


@runtime_checkable
class Plant(Protocol):
    """One robot in one world: reset once, then advance one control period at a time.

    Every member is required: the simulator calls each one and looks nothing
    up optionally.
    """

    #: engine name written to ``metrics.json`` (its registry name: "lipm", "mujoco")
    engine: str
    #: the ``support.contact`` of ``metrics.json``: how the feet meet the ground ("ideal", "rigid_foot", ...)
    contact_name: str
    #: whether it follows a moving support (a walk); the registry entry says the same
    can_walk: bool
    #: the names of the ``PlantStep.extra`` signals it reports, and their width (1: a scalar, 2: ``[x, y]``)
    extra_signals: Mapping[str, int]

    def reset(self, com_m: np.ndarray, com_velocity_mps: np.ndarray) -> None:
        """Start at rest in the given CoM state, at time 0."""
        ...

    def state(self) -> PlantState:
        """The true CoM state now."""
        ...

    def advance(self, time_s: float, torque_Nm: np.ndarray) -> PlantStep:
        """Apply ``torque_Nm`` held over ``[time_s, time_s + T)`` with the disturbance; report what acted."""
        ...

    def fall_reason(self) -> str | None:
        """An engine-specific fall at the sample of the last advance (a tipped foot, a collapsed leg), else None."""
        ...

    def report(self) -> dict:
        """The plant's own figures for ``metrics.json`` (``{}`` when it has none; ``"faults"`` merged there)."""
        ...
