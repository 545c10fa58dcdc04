"""One call per control step: from the measured state to a :class:`Plan`.

:class:`MPCSolver` holds the QP (built once) and one backend. Each step it
sets the polygon window, tries the fast path (when enabled), and otherwise
updates the QP's vectors and calls the backend. It never raises for a solver
failure: a failed solve comes back as a plan with ``ok == False`` and the
backend's status, for the controller to handle.

Fast path (option ``fast_path``): the unconstrained minimiser of the QP with
zero slack is a precomputed linear map of the parameters. When it satisfies
every polygon row and the terminal rows it is the exact optimum (KKT with zero
multipliers), so no backend runs. This is the same point a dual active-set
solver starts from; the count of steps it served is kept in
:attr:`MPCSolver.fast_path_steps`. While the constraints are active the check
is wasted work, so after a backend solution with active rows (when the backend
reports them) the next few steps go straight to the backend; a change of the
polygon window re-enables the check at once. This only decides which method
answers the same problem, never the problem.
"""

from __future__ import annotations

import math
import time
from typing import Any, Mapping

import numpy as np

from ..errors import ParameterError, SolverError
from .backends import make_backend
from .plan import Plan
from .problem import MPCProblem
from .qp import build_qp
from .window import Window

#: after a backend solve with active rows, steps that go straight to the backend
FAST_PATH_SKIP_STEPS = 4


class MPCSolver:
    """QP + backend + fast path.

    No argument has a default: the defaults are the ``[controller]``
    settings' (:class:`~fri_mpc.config.MPCSettings`), and
    :meth:`from_settings` builds a solver from them.

    Parameters
    ----------
    problem:
        What to solve.
    backend, solver:
        Backend name and its solver (``"auto"``: the backend's default).
    time_limit_s:
        Solver time limit per solve, in [s] (0: none), passed to solvers that
        support one.
    fast_path:
        Try the unconstrained minimiser first (exact when feasible).
    backend_options:
        Solver options passed through to the backend (e.g. tolerances).
    """

    def __init__(
        self,
        problem: MPCProblem,
        backend: str,
        solver: str,
        time_limit_s: float,
        fast_path: bool,
        backend_options: Mapping[str, Any] | None = None,
    ) -> None:
        self.problem = problem
        self.qp = build_qp(problem)
        self.time_limit_s = float(time_limit_s)
        self.backend = make_backend(self.qp.structure, backend, solver, time_limit_s, backend_options)
        self.fast_path = bool(fast_path)
        self.reset()

    @classmethod
    def from_settings(cls, problem: MPCProblem, settings: Any) -> "MPCSolver":
        """The solver the validated ``[controller]`` settings ask for (backend, solver, time limit, fast path)."""
        return cls(problem, settings.backend, settings.solver, settings.solver_time_limit_s, settings.fast_path)

    def reset(self) -> None:
        """Forget the warm start and the counters."""
        self._warm: np.ndarray | None = None
        self._warm_cops: np.ndarray | None = None  # (N, 2) of a fast-path plan, joined into _warm when needed
        self._skip_fast = 0
        self.fast_path_steps = 0
        self.backend_solves = 0

    @property
    def backend_name(self) -> str:
        return self.backend.name

    @property
    def solver_name(self) -> str:
        return self.backend.solver

    def _check_shapes(self, x0, dhat, cop_prev, window: Window) -> None:
        N = self.problem.horizon
        if np.shape(x0) != (4,):
            raise ParameterError("x0", np.shape(x0), "a state [x, y, xdot, ydot] of shape (4,)")
        if np.shape(dhat) not in ((2,), (N + 1, 2)):  # a forecast: samples 0..N-1 and the terminal equivalent
            raise ParameterError("dhat", np.shape(dhat),
                                 f"a disturbance estimate of shape (2,) or a forecast ({N + 1}, 2)")
        if np.shape(cop_prev) != (2,):
            raise ParameterError("cop_prev", np.shape(cop_prev), "the last CoP [x, y] of shape (2,)")
        if np.shape(window.fri_ref_m) != (N, 2) or np.shape(window.poly_b)[0] != N + 1:
            raise ParameterError("window", f"a window of {np.shape(window.fri_ref_m)[0]} samples",
                                 f"a window of this problem's horizon, {N} samples (HorizonWindow with horizon={N})")

    def solve(self, time_s: float, x0, dhat, cop_prev, window: Window, deadline_ns: int | None = None) -> Plan:
        """Plan from the state ``x0 = [x, y, xdot, ydot]``, ``dhat``, last CoP and window.

        ``deadline_ns`` (a :func:`time.perf_counter_ns` instant): a backend
        solve gets at most the time left until then as its time limit (for
        backends that take one), and an answer that arrives after it is
        abandoned: the plan comes back failed with status ``"deadline"``.

        A state, estimate, CoP or window of the wrong shape (a window built
        for another horizon, say) raises :class:`~fri_mpc.errors.ParameterError`
        naming the argument.
        """
        self._check_shapes(x0, dhat, cop_prev, window)
        x0 = np.array(x0, dtype=float)
        return self.solve_step(time_s, x0[:2], x0[2:], np.array(dhat, dtype=float), np.array(cop_prev, dtype=float),
                               window, deadline_ns)

    def check_window(self, window: Window) -> None:
        """Refuse a window built for another horizon (:class:`~fri_mpc.errors.ParameterError`)."""
        self._check_shapes(np.zeros(4), np.zeros(2), np.zeros(2), window)

    def solve_step(self, time_s: float, com_m: np.ndarray, com_velocity_mps: np.ndarray, dhat: np.ndarray,
                   cop_prev: np.ndarray, window: Window, deadline_ns: int | None = None) -> Plan:
        """:meth:`solve` without the checks, for a caller that validated once at build (the controller).

        ``com_m``, ``com_velocity_mps``, ``cop_prev``: float ``(2,)`` arrays;
        ``dhat``: float ``(2,)`` or ``(N + 1, 2)``; ``window`` of this
        problem's horizon (:meth:`check_window`). They are copied into the
        QP's parameters and not kept.
        """
        qp = self.qp
        if qp.set_window(window):
            self._skip_fast = 0
        theta = qp.prepare_window(com_m, com_velocity_mps, dhat, cop_prev, window)
        period, name, solver = self.problem.period_s, self.backend.name, self.backend.solver
        if self.fast_path and self._skip_fast <= 0:
            cops, q_N, ok = qp.unconstrained()
            if ok:
                self.fast_path_steps += 1
                self._warm, self._warm_cops = None, cops  # the decision vector is joined only if a backend asks
                return Plan(time_s, period, cops, 0.0, "optimal", 0, True, name, solver, q_N,
                            self._objective(None, theta, cops), self.problem.first_s)
        self._skip_fast -= 1
        update = qp.update()
        if deadline_ns is not None:
            left_s = (deadline_ns - time.perf_counter_ns()) * 1e-9
            if left_s <= 0.0:
                return Plan.failed("deadline", time_s, period, qp.horizon, name, solver)
            limit = left_s if self.time_limit_s <= 0.0 else min(left_s, self.time_limit_s)
            self.backend.set_time_limit(limit)
        self.backend_solves += 1
        if self._warm is None and self._warm_cops is not None:
            self._warm = qp.join(self._warm_cops)
        try:
            res = self.backend.solve(update, self._warm)
        except SolverError:
            return Plan.failed("error", time_s, period, qp.horizon, name, solver)
        if deadline_ns is not None and time.perf_counter_ns() > deadline_ns:
            self._skip_fast = 0
            return Plan.failed("deadline", time_s, period, qp.horizon, name, solver, res.iterations)
        # a NaN or an infinity anywhere makes the sum non-finite (0.8 us against 1.9 for isfinite().all())
        if res.status != "optimal" or res.z is None or not math.isfinite(res.z.sum()):
            status = res.status if res.status != "optimal" else "error"  # optimal but no finite solution
            if status == "time_limit" and deadline_ns is not None and time.perf_counter_ns() >= deadline_ns - 10_000:
                status = "deadline"  # the limit was the time left to the deadline (10 us: the solver's own clock)
            return Plan.failed(status, time_s, period, qp.horizon, name, solver, res.iterations)
        # a solution with active rows predicts that the next unconstrained
        # minimiser is infeasible too: skip the (exact but wasted) check for a
        # few steps; never when the backend cannot say
        self._skip_fast = FAST_PATH_SKIP_STEPS if res.active_rows else 0
        self._warm, self._warm_cops = res.z, None
        cops, slack = qp.split(res.z)
        return Plan(time_s, period, cops, max(slack, 0.0), "optimal", res.iterations, False, name, solver,
                    qp.terminal_capture_point(cops), self._objective(res.z, theta), self.problem.first_s)

    def _objective(self, z, theta_stack, cops=None):
        """The plan's cost, computed only if asked (from a copy of this step's parameters; ``z`` or ``cops``)."""
        qp, (A, b) = self.qp, self.qp.polygon_window
        stack = theta_stack.copy()

        def objective() -> float:
            return qp.objective(qp.join(cops) if z is None else z, qp.theta_of_stack(stack, A, b))

        return objective
