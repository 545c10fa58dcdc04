"""How a stepping MPC uses its disturbance estimate around a step: the ``[stepping]`` keys that say it.

Three places read the capture point ``xi + dhat / w2`` in a step of
``mpc`` / ``mpc_ude`` (fri_mpc/controllers/mpc.py, docs/formulation.md,
section 16): the trigger (a step starts when it leaves the polygon in force),
the stepping QP that plans the swing's CoP and the landing, and, after
touchdown, the ankle-only MPC (or the hold of the capture point where it
landed, when the feet no longer reach the reference). On the LIPM engine the estimate is the push alone and every place
reads it whole. On the humanoid it is also the LIPM's residual (the swing
leg's angular momentum, the whole-body controller's CoP error, docs/humanoid.md,
"Stepping"), which these keys keep out of the landing.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config.settings import SteppingSettings


@dataclass(frozen=True)
class StepPolicy:
    """Where a stepping MPC reads the estimate.

    ``trigger_estimate_weight``: the share of ``dhat / w2`` in the trigger's
    capture point, in [0, 1] (1: the estimate held as if it lasted, 0: the
    measured DCM). ``estimate_in_landing``: the stepping QP and the hold
    after a step read ``dhat`` (else the measured DCM).
    ``landing_freeze_fraction``: the share of the swing, in (0, 1], after which
    the landing is fixed (the stepping QP then plans the CoPs for it; 1: only
    in the swing's last ``LANDING_COMMIT_S``).
    """

    trigger_estimate_weight: float
    estimate_in_landing: bool
    landing_freeze_fraction: float

    def __post_init__(self) -> None:
        # the ranges are the [stepping] section's: a policy built from Python is checked by the same rule
        SteppingSettings(trigger_estimate_weight=self.trigger_estimate_weight,
                         estimate_in_landing=self.estimate_in_landing,
                         landing_freeze_fraction=self.landing_freeze_fraction)

    @classmethod
    def from_settings(cls, stepping: SteppingSettings) -> "StepPolicy":
        """The policy of a ``[stepping]`` section (a ``SteppingSettings``)."""
        return cls(float(stepping.trigger_estimate_weight), bool(stepping.estimate_in_landing),
                   float(stepping.landing_freeze_fraction))


#: the rule of a schedule built without a ``[stepping]`` section (the LIPM engine's, and the section's defaults:
#: tests/humanoid/test_stepping.py checks they agree): the estimate everywhere, the landing free to the swing's end
ESTIMATE_EVERYWHERE = StepPolicy(1.0, True, 1.0)
