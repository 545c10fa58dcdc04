"""The controller registry: names -> factories, loaded only when asked for.

The built-in controllers are known by name without importing them, so that a
configuration can be validated and ``sfc_ude`` simulated without loading the
MPC's solver stack (CasADi, OSQP, DAQP, qpsolvers). :func:`make_controller`
and :func:`registry_entry` import a built-in's module the first time it is
needed; importing the module runs its :func:`register` decorator.

A user's own controller registers itself the same way::

    @register("my_lqr", uses_estimator=True, summary="LQR on the CoM error")
    class MyLQR(Controller):
        def _control(self, measurement, dhat_mps2): ...
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Callable, TypeVar

from ..errors import ParameterError, UnknownNameError

#: built-in controller name -> the module (in this package) that registers it
BUILTIN_MODULES = {
    "sfc": "sfc",
    "sfc_ude": "sfc",
    "mpc": "mpc",
    "mpc_ude": "mpc",
    "preview": "preview",
    "preview_ude": "preview",
    "oracle_dcm": "oracle",
    "oracle_step": "oracle_step",
}


@dataclass(frozen=True)
class RegistryEntry:
    """One registered controller: its class and what the registry says of it."""

    name: str
    factory: Callable[..., Any]
    uses_estimator: bool
    summary: str
    in_benchmark: bool = True
    privileged: bool = False


CONTROLLERS: dict[str, RegistryEntry] = {}

T = TypeVar("T")


def register(name: str, *, uses_estimator: bool, summary: str, in_benchmark: bool = True,
             privileged: bool = False) -> Callable[[type[T]], type[T]]:
    """Class decorator: make a controller constructible by ``name``.

    ``uses_estimator``: the base class feeds it the UDE estimate.
    ``privileged = True``: a reference controller that is handed the true
    disturbance (``cls(context, disturbance=...)``); it is kept out of the
    benchmark's default matrix.
    """

    def deco(cls: type[T]) -> type[T]:
        cls.name = name
        cls.uses_estimator = uses_estimator
        cls.privileged = privileged
        CONTROLLERS[name] = RegistryEntry(name, cls, uses_estimator, summary, in_benchmark and not privileged, privileged)
        return cls

    return deco


def controller_names() -> list[str]:
    """Every controller name: the built-ins and those registered since."""
    return sorted(set(BUILTIN_MODULES) | set(CONTROLLERS))


def registry_entry(name: str) -> RegistryEntry:
    """The entry of ``name`` (importing a built-in's module if needed)."""
    if name not in CONTROLLERS and name in BUILTIN_MODULES:
        importlib.import_module(f"{__package__}.{BUILTIN_MODULES[name]}")
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise UnknownNameError("controller.name", name, controller_names()) from None


def benchmark_controller_names() -> list[str]:
    """Controllers that the benchmark runs by default (every one but the privileged references)."""
    return [n for n in controller_names() if registry_entry(n).in_benchmark]


def make_controller(name: str, context: Any, *, disturbance: Any = None) -> Any:
    """Build the controller registered as ``name`` (a :class:`~fri_mpc.controllers.base.Controller`).

    ``context`` is a :class:`~fri_mpc.controllers.base.ControllerContext`; both are
    typed ``Any`` here because the registry must not import the controllers' base
    (the settings' validator imports the registry).

    ``disturbance`` (the true one) reaches only a controller registered as
    ``privileged``; it is required for those and never passed to the others.
    """
    entry = registry_entry(name)
    if entry.privileged:
        if disturbance is None:
            raise ParameterError("controller.name", name, "a run that hands this reference controller the true disturbance")
        return entry.factory(context, disturbance=disturbance)
    return entry.factory(context)
