"""The interface every QP backend shares.

A backend is built once on the constant part of one QP, a
:class:`~fri_mpc.mpc.qp.QPStructure` (``H``, ``lb``, ``ub``, the sparsity of
``G``; its persistent workspace, if it has one, is set up then or on the
first solve), and then solves, each step, the QP whose numbers come in a
:class:`~fri_mpc.mpc.qp.QPUpdate`::

    minimise 0.5 z' H z + g' z   s.t.  G z <= h,  lb <= z <= ub

Everything that changes reaches the backend through the update: ``g``, ``h``
and ``update.constraints`` (the polygon window: ``G``'s values, the
half-planes, the padding mask), which is a new object exactly when ``G``
changes (``update.G_version``). A backend never reads the QP's workspace.

A backend never lets a solver library's exception escape: it returns a
:class:`BackendResult` with a non-optimal status, or raises
:class:`~fri_mpc.errors.SolverError`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import numpy as np

from ..qp import QPStructure, QPUpdate


@dataclass(frozen=True)
class BackendResult:
    """Raw answer of a backend.

    Attributes
    ----------
    z:
        Decision vector ``(n,)``, or ``None`` when the solver returned none.
    status:
        ``"optimal"``, or why not (``"infeasible"``, ``"max_iter"``,
        ``"time_limit"``, ``"inaccurate"``, ``"error"``).
    iterations:
        Solver iterations, ``-1`` when the solver does not say.
    active_rows:
        Number of active polygon and terminal rows at the solution (the
        slack's own bound ``s >= 0`` excluded), or ``None`` when the solver
        does not say.
    """

    z: np.ndarray | None
    status: str
    iterations: int = -1
    active_rows: int | None = None


class Backend(ABC):
    """A QP solver behind the MPC's one interface.

    Subclasses set :attr:`name` and :attr:`default_solver` and implement
    :meth:`installed_solvers` and :meth:`solve`.
    """

    name: ClassVar[str] = ""
    default_solver: ClassVar[str] = ""

    def __init__(self, structure: QPStructure, solver: str, time_limit_s: float = 0.0, options: Mapping[str, Any] | None = None) -> None:
        self.structure = structure
        self.solver = solver
        self.time_limit_s = float(time_limit_s)
        self.options = dict(options or {})

    def set_time_limit(self, time_limit_s: float) -> None:
        """Time limit of the next solves, in [s] (0: none).

        Called before each solve when the controller has a deadline. The
        default keeps the limit given at construction (a backend whose solver
        cannot change it cheaply); the controller still abandons a late answer.
        """

    @classmethod
    @abstractmethod
    def installed_solvers(cls) -> list[str]:
        """Solvers this backend can use on this machine."""

    @abstractmethod
    def solve(self, update: QPUpdate, warm_start: np.ndarray | None = None) -> BackendResult:
        """Solve the QP with the vectors of ``update``."""
