"""The MPC's condensed QP, formulated once with CasADi, updated cheaply each step.

Formulation (:func:`~fri_mpc.mpc.formulation.formulate`): CasADi symbols for the decision vector ``z``
and the parameter vector ``theta``; the LIPM rolled out from the numeric
matrices of :func:`fri_mpc.model.discretise` (no second copy of the
equations); cost and constraints written as CasADi expressions (see
:mod:`fri_mpc.mpc.problem` for the equations). The condensed QP::

    minimise    0.5 z' H z + g(theta)' z
    subject to  G(theta) z <= h(theta),     lb <= z <= ub

is then extracted once as CasADi Functions of ``theta``: ``H`` (constant),
``g`` (affine), ``G`` (fixed sparsity; only its values depend on the polygon
data), ``h``, the objective, the terminal capture point and the predicted DCM.

The decision vector ``z``, the parameter vector ``theta`` and the order of the
constraint rows are laid out in :mod:`~fri_mpc.mpc.formulation`, the one place
they are written. ``lb``/``ub`` hold only ``s >= 0``. The offsets ``b_k`` of
samples ``1..N-1`` are the polygon's tightened by the CoP reserve (:meth:`CondensedQP.set_polygons`).

Cheap per-step update: the cost is a sum over axes with identical blocks, so
the gradient is ``g_axis = Q1 @ Theta[:, axis]`` with ``Theta`` the per-axis
stack ``[x0, xdot0, d_0..d_{N-1}, d_term, p_prev, fri_ref, xi_ref]`` (one ``N x (3N + 4)``
matrix product for both axes); the terminal bounds need the free capture point
(a 3-term dot product per axis). ``G`` is evaluated (through CasADi) only when
the polygon window changes. Every numeric map is read off the CasADi
expressions, and checked against their structure at build time.

Fast path (:meth:`CondensedQP.unconstrained`): ``H`` is constant, so the
unconstrained minimiser with ``s = 0``, ``p* = K Theta``, is a precomputed
linear map. When ``p*`` satisfies every polygon row and the terminal rows with
``s = 0`` it is the exact optimum of the constrained QP (KKT holds with zero
multipliers on those rows and multiplier ``rho_1 >= 0`` on ``s >= 0``).

The three jobs live in their own modules, in the order they run:
:mod:`~fri_mpc.mpc.formulation` (the CasADi expressions),
:mod:`~fri_mpc.mpc.structure` (the constant part, built once per problem) and
:mod:`~fri_mpc.mpc.workspace` (the per-step update); the polygon rows come from
:mod:`~fri_mpc.mpc.polygons`. This module gathers their names.
"""

from .formulation import Formulation, ThetaLayout, formulate
from .polygons import PAD_OFFSET_M
from .structure import QPStructure, structure_of
from .workspace import CondensedQP, ConstraintWindow, QPUpdate, build_qp

__all__ = ["PAD_OFFSET_M", "CondensedQP", "ConstraintWindow", "Formulation", "QPStructure", "QPUpdate", "ThetaLayout",
           "build_qp", "formulate", "structure_of"]
