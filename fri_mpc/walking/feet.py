"""Footstep plans on a robot's own feet: its soles, its standing foot spacing, its reach.

:meth:`FootstepPlan.straight` and :meth:`FootstepPlan.turning` lay NAO
soles along a walk. A robot of another size (the G1 of
:mod:`fri_mpc.plants.humanoid`) needs its own soles under the same phase
layout, and its two standing feet exactly where the plan starts, so that
nothing jumps at ``t = 0``. :class:`SoleFootstep` is a footprint that carries
its sole (in the ankle frame); :func:`walk_on_feet` lays such footprints
along a straight or turning walk from the two standing ankles, with the
one arc geometry of every generated walk
(:func:`fri_mpc.walking.plan.arc_footprints`), where ``step_width_m`` is
the standing ankles' distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..support import SupportPolygon
from .plan import Footstep, FootstepPlan, arc_footprints, check_walk


@dataclass(frozen=True)
class SoleFootstep(Footstep):
    """A footprint with its own sole: ``sole_local`` is the sole polygon in the ankle frame (x forward)."""

    sole_local: SupportPolygon | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.sole_local, SupportPolygon) or not self.sole_local.is_bounded:
            raise ParameterError("footstep.sole_local", self.sole_local, "a bounded SupportPolygon (the sole)")

    def sole(self) -> SupportPolygon:
        """This foot's sole, placed and yawed, in [m]."""
        return self.sole_local.transformed(self.position_m, self.yaw_rad)

    @property
    def centre_m(self) -> np.ndarray:
        """FRI/CoP reference point of the foot: the middle of its sole's extent (its bounding box), in [m].

        A standing posture (:func:`fri_mpc.humanoid.posture.standing_posture`) puts the CoM above the middle
        of the contact points' extent, so with this point the plan starts the CoM at rest exactly where the
        robot stands; for a rectangular sole it is the centroid (the G1's, a trapezoid 5 cm wide at the heel
        and 6 cm at the toe, has its centroid 2.6 mm ahead of it).
        """
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        v = self.sole_local.vertices_m
        local = 0.5 * (v.min(axis=0) + v.max(axis=0))
        return np.asarray(self.position_m) + np.array([[c, -s], [s, c]]) @ local


@dataclass(frozen=True)
class RobotFeet:
    """A robot's feet as a plan needs them.

    Attributes
    ----------
    left_ankle_m, right_ankle_m:
        Where the standing ankles (the foot frames' origins) are on the ground, ``(x, y)`` in [m].
    left_sole, right_sole:
        Each sole in its ankle frame (the hull of the foot's contact points), in [m].
    max_step_length_m:
        Longest advance of a step the legs reach, in [m] (:func:`fri_mpc.humanoid.posture.reach_limit_m`).
    swing_time_per_m_s:
        Shortest swing per metre the swing foot travels, in [s/m]: a minimum-jerk profile peaks at
        1.875 times its mean speed, which must stay below the foot speed the slowest leg joint allows
        (:func:`fri_mpc.humanoid.posture.foot_speed_limit_mps`).
    """

    left_ankle_m: tuple[float, float]
    right_ankle_m: tuple[float, float]
    left_sole: SupportPolygon
    right_sole: SupportPolygon
    max_step_length_m: float
    swing_time_per_m_s: float

    @property
    def width_m(self) -> float:
        """Distance between the standing ankles, in [m]."""
        return float(np.linalg.norm(np.subtract(self.left_ankle_m, self.right_ankle_m)))


def walk_on_feet(feet: RobotFeet, n_steps: int, step_length_m: float, step_width_m: float,
                 turn_per_step_rad: float, single_support_s: float, double_support_s: float,
                 initial_double_support_s: float, final_double_support_s: float, first_swing: str) -> FootstepPlan:
    """A straight (``turn_per_step_rad = 0``) or turning walk on ``feet``, from its standing ankles.

    The arguments are the ``[reference]`` keys of the same names
    (:func:`fri_mpc.walking.plan.walk_arguments`); the footprints are
    :func:`fri_mpc.walking.plan.arc_footprints`'s, as on NAO soles. Refused
    with a :class:`ParameterError` naming the ``[reference]`` key, beside
    :func:`~fri_mpc.walking.plan.check_walk`'s refusals: a step longer than
    ``feet.max_step_length_m``, a single support shorter than the joints'
    speed limits allow for the step, a ``step_width_m`` other than the
    standing feet's (within 1 mm: the plan starts where the feet are).
    """
    turn = check_walk(n_steps, turn_per_step_rad, first_swing)
    length = float(step_length_m)
    if not math.isfinite(length) or abs(length) > feet.max_step_length_m:
        raise ParameterError("reference.step_length_m", step_length_m,
                             f"a step within the legs' reach, |step| <= {feet.max_step_length_m:.3f} m")
    width = feet.width_m
    if abs(step_width_m - width) > 1e-3:
        raise ParameterError("reference.step_width_m", step_width_m,
                             f"the robot's standing foot spacing {width:.4f} m (within 1 mm: the walk starts "
                             "where its feet stand)")
    # the swing foot travels from f_{k-1} to f_{k+1}: twice the advance (and at least the yawing of the foot)
    travel = 2.0 * abs(length)
    shortest = feet.swing_time_per_m_s * travel
    if single_support_s < shortest:
        raise ParameterError("reference.single_support_s", single_support_s,
                             f"at least {shortest:.3g} s: the joints' speed limits for a swing of {travel:.3g} m")
    left, right = np.asarray(feet.left_ankle_m, dtype=float), np.asarray(feet.right_ankle_m, dtype=float)
    lateral_axis = left - right
    heading = math.atan2(-lateral_axis[0], lateral_axis[1])  # the left foot is at +90 degrees from the heading
    soles = {"left": feet.left_sole, "right": feet.right_sole}
    prints = arc_footprints(0.5 * (left + right), heading, width, int(n_steps), length, turn, first_swing)
    steps = tuple(SoleFootstep(position, yaw, side, soles[side]) for position, yaw, side in prints)
    return FootstepPlan.assemble(steps, single_support_s, double_support_s, initial_double_support_s,
                                 final_double_support_s, "reference.turn_per_step_rad", turn_per_step_rad)
