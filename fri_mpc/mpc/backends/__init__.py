"""QP backends of the MPC, one module each, picked by name.

========== ============================================ =================
backend    what                                         solvers
========== ============================================ =================
casadi     CasADi ``conic`` plugins                     qpoases (default), daqp, osqp
osqp       persistent ``osqp.OSQP`` workspace            osqp
daqp       persistent ``daqp.Model`` workspace           daqp
qpsolvers  any solver installed for qpsolvers            daqp (default), osqp, proxqp, clarabel, piqp, ...
========== ============================================ =================

:func:`check_backend` validates a (backend, solver) pair at configuration time
and raises :class:`~fri_mpc.errors.UnknownNameError` naming
``controller.backend`` or ``controller.solver`` with what is installed.
"""

from __future__ import annotations

from typing import Any, Mapping

from ...errors import UnknownNameError
from ..qp import QPStructure
from .base import Backend, BackendResult
from .casadi_ import CasadiBackend
from .daqp_ import DAQPBackend
from .osqp_ import OSQPBackend
from .qpsolvers_ import QPSolversBackend

INSTALL_HINT = "pip install 'fri-mpc[solvers]' for more"

BACKENDS: dict[str, type[Backend]] = {
    cls.name: cls for cls in (CasadiBackend, OSQPBackend, DAQPBackend, QPSolversBackend)
}


def register_backend(cls: type[Backend]) -> type[Backend]:
    """Make a :class:`Backend` subclass constructible by its ``name`` (plugins, tests)."""
    BACKENDS[cls.name] = cls
    return cls


def backend_names() -> list[str]:
    """Registered backends that have at least one installed solver."""
    return sorted(n for n, cls in BACKENDS.items() if cls.installed_solvers())


def check_backend(backend: str, solver: str) -> tuple[str, str]:
    """Validate ``(backend, solver)``; return it with ``"auto"`` (the backend's default solver) resolved.

    Raises :class:`UnknownNameError` (``controller.backend`` or
    ``controller.solver``) listing what is installed.
    """
    cls = BACKENDS.get(backend)
    if cls is None or not cls.installed_solvers():
        raise UnknownNameError("controller.backend", backend, backend_names(), hint=INSTALL_HINT)
    installed = cls.installed_solvers()
    if solver in (None, "auto"):
        solver = cls.default_solver if cls.default_solver in installed else installed[0]
    if solver not in installed:
        raise UnknownNameError("controller.solver", solver, ["auto", *installed], hint=INSTALL_HINT)
    return backend, solver


def make_backend(
    structure: QPStructure,
    backend: str,
    solver: str,
    time_limit_s: float,
    options: Mapping[str, Any] | None = None,
) -> Backend:
    """Build the named backend on the constant part of a QP (validated with :func:`check_backend`)."""
    backend, solver = check_backend(backend, solver)
    return BACKENDS[backend](structure, solver, time_limit_s, options)


__all__ = [
    "BACKENDS",
    "Backend",
    "BackendResult",
    "INSTALL_HINT",
    "backend_names",
    "check_backend",
    "make_backend",
    "register_backend",
]
