"""DAQP's interface constants, written once for every caller of DAQP.

The MPC's DAQP backend (:mod:`fri_mpc.mpc.backends.daqp_`), the stepping
MPC's workspace (:mod:`fri_mpc.mpc.stepping_workspace`) and the whole-body
QP (:mod:`fri_mpc.wbc.formulation`) all hand DAQP bounds, constraint senses
and read back its exit flag; the numbers DAQP gives these meanings are here.
"""

from __future__ import annotations

#: DAQP's infinity: a bound at +-DAQP_INF is no bound
DAQP_INF = 1e30
#: DAQP's constraint sense bits for an equality row: ACTIVE (1) | IMMUTABLE (4)
SENSE_EQUALITY = 5
#: DAQP's exit flag for a solve stopped by its time limit
DAQP_TIME_LIMIT = -7
#: DAQP's exit flags, as the project's solver statuses
EXIT_STATUS = {
    1: "optimal",
    2: "optimal",  # soft optimal: the project's QPs have no soft rows
    -1: "infeasible",
    -2: "error",  # cycling
    -3: "error",  # unbounded
    -4: "max_iter",
    -5: "error",  # non-convex
    -6: "error",  # overdetermined initial active set
    DAQP_TIME_LIMIT: "time_limit",
}


def exit_status(exitflag) -> str:
    """The project's status for one of DAQP's exit flags (an unknown flag is ``"error"``)."""
    return EXIT_STATUS.get(int(exitflag), "error")
