"""Controllers, one interface (``reset``, ``step``), picked by name from a registry.

Importing this package loads no controller module: the registry
(:mod:`.registry`) imports a built-in the first time it is built or asked
about, so the SFC runs without the MPC's solver stack being imported.
"""

from .base import ControlCommand, Controller, ControllerContext, Measurement
from .registry import (
    CONTROLLERS,
    RegistryEntry,
    benchmark_controller_names,
    controller_names,
    make_controller,
    register,
    registry_entry,
)

__all__ = [
    "CONTROLLERS",
    "ControlCommand",
    "Controller",
    "ControllerContext",
    "Measurement",
    "RegistryEntry",
    "benchmark_controller_names",
    "controller_names",
    "make_controller",
    "register",
    "registry_entry",
]
