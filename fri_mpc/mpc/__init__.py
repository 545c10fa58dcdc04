"""The support-polygon-constrained MPC: one QP, built once, behind several backends.

Modules, in the order a reader needs them:

- :mod:`~fri_mpc.mpc.problem`: what to solve (horizon, period, weights,
  reserve) and the equations of the cost and constraints;
- :mod:`~fri_mpc.mpc.qp`: the condensed QP, in three files of one job each:
  :mod:`~fri_mpc.mpc.formulation` (the CasADi expressions),
  :mod:`~fri_mpc.mpc.structure` (the constant part, built once) and
  :mod:`~fri_mpc.mpc.workspace` (cheap per-step updates, the exact fast path);
- :mod:`~fri_mpc.mpc.polygons`: support polygons as the QP's rows (padding,
  the CoP reserve capped at half the inradius);
- :mod:`~fri_mpc.mpc.window`: the reference and support polygons over the
  horizon, sampled from a cache on the control lattice;
- :mod:`~fri_mpc.mpc.backends`: one module per QP backend, and the registry
  (:func:`check_backend` for the configuration loader);
- :mod:`~fri_mpc.mpc.plan`: the result of one solve;
- :mod:`~fri_mpc.mpc.solver`: one call per control step, state to plan;
- :mod:`~fri_mpc.mpc.timing`: solve-time statistics in constant memory.

The controllers that use it are ``mpc`` and ``mpc_ude`` in
:mod:`fri_mpc.controllers.mpc`.
"""

from .backends import BACKENDS, Backend, BackendResult, backend_names, check_backend, make_backend, register_backend
from .plan import Plan
from .problem import MPCProblem, MPCWeights
from .qp import CondensedQP, ConstraintWindow, QPStructure, QPUpdate, build_qp, formulate
from .solver import MPCSolver
from .timing import LatencyHistogram
from .window import HorizonWindow, Window

__all__ = [
    "BACKENDS",
    "Backend",
    "BackendResult",
    "CondensedQP",
    "ConstraintWindow",
    "HorizonWindow",
    "LatencyHistogram",
    "MPCProblem",
    "MPCSolver",
    "MPCWeights",
    "Plan",
    "QPStructure",
    "QPUpdate",
    "Window",
    "backend_names",
    "build_qp",
    "check_backend",
    "formulate",
    "make_backend",
    "register_backend",
]
