"""Walking reference: footsteps, support phases, and the LIPM CoM that goes with them.

A :class:`FootstepPlan` is an ordered list of footprints and the phase
timing (docs/formulation.md, section 13 (Walking references)). Footprint ``f_0`` and ``f_1`` are the
two feet standing at ``t = 0``; ``f_{k+1}`` is where step ``k`` lands
(``k = 1..n``). The phases are::

    DSP_0   feet f_0, f_1   initial double support, initial_double_support_s
    SSP_k   stance f_k      single support, the swing foot goes f_{k-1} -> f_{k+1}
    DSP_k   feet f_k, f_k+1 double support between steps, double_support_s (the
                            paper's td is the DSP-to-SSP change time)
    DSP_n   feet f_n, f_n+1 final double support, final_double_support_s

The support polygon of a phase is the stance sole, or the convex hull of both
soles (yawed soles included): :class:`WalkingSchedule`.

FRI/CoP reference point of a foot: the centroid of its sole. For the NAO sole
(x in [-0.047, 0.110], y in [-0.038, 0.050] m about the ankle) it is
0.0315 m ahead of the ankle and 0.006 m outboard, 0.044 m from both long
edges; the ankle is only 0.038 m from the inner edge. The centroid is a
point of the sole farthest from its edges (all lie on its long axis), so it leaves
the most room for a disturbance: ``w2 * 0.044 = 1.35 m/s^2`` of constant push
instead of 1.17 m/s^2 (docs/formulation.md, section 9 (Capture bounds)). A segment between two
centroids keeps that 0.044 m from the edges of the hull of both soles (the
hull contains the discs of radius 0.044 m around both centroids), so the
reference is at least 0.044 m inside its polygon throughout.

FRI reference ``p(t)`` (:class:`WalkingReference`): piecewise linear through
knots ``(t_i, p_i)``: constant at the stance centroid in single support,
linear from one centroid to the next in double support, from the start point
``p_0`` (midpoint of the two initial centroids, where the CoM starts at
rest) to the first stance centroid in the initial DSP, and from the last
stance centroid to the midpoint of the last two in the final DSP; constant
before ``t_0 = 0`` and after the last knot ``t_K``.

CoM reference: the bounded solution of ``x'' = w2 (x - p(t))``. With the
divergent component of motion ``xi = x + x'/w``::

    xi' = w (xi - p),    x' = -w (x - xi)

Bounded: ``xi(t) = int_t^inf w e^{-w (s - t)} p(s) ds``, so ``xi = p_K``
after the last knot. On segment ``i`` (``h_i = t_{i+1} - t_i``, slope
``m_i = (p_{i+1} - p_i) / h_i``, ``tau = t - t_i``, ``sigma = t_{i+1} - t``)
the particular solution of ``xi' = w (xi - p)`` is ``p + m_i / w``, so::

    xi(t) - p(t) = m_i / w + E_i e^{-w sigma},   E_i = xi_{i+1} - p_{i+1} - m_i / w
    xi_i = p_i + m_i / w + E_i e^{-w h_i}                       (backward, from xi_K = p_K)

Then ``x' + w x = w xi`` has the particular solution ``p + (E_i / 2) e^{-w sigma}``::

    x(t) - p(t) = (E_i / 2) e^{-w sigma} + C_i e^{-w tau},   C_i = x_i - p_i - (E_i / 2) e^{-w h_i}
    x_{i+1} = p_{i+1} + E_i / 2 + C_i e^{-w h_i}                (forward, from x_0)

and ``x' = w (xi - x)``, ``x'' = w2 (x - p)``, so the eq.-(9) FRI
``x - x'' / w2`` is ``p`` to round-off. Every exponent is ``<= 0`` (``tau``,
``sigma`` in ``[0, h_i]``): nothing grows, whatever the walk's length. After
the last knot ``x - p_K = (x_K - p_K) e^{-w (t - t_K)}``.

Initial condition. Starting at rest at ``p_0`` requires ``xi(0) = p_0``, but
the bounded ``xi(0)`` is a weighted average of the future ``p``, which moves
to the stance foot: the CoM must already be moving. Holding ``p`` at
``p_0`` only shrinks the mismatch like ``e^{-w T}`` (NAO, 10 cm step width,
shift in the last 0.1 s: 0.26 mm, i.e. 1.4 mm/s of initial CoM velocity,
after a 1 s initial DSP; 1 um only after 2 s). Instead the initial DSP has
one extra knot at its midpoint, ``q``, chosen so that ``xi(0) = p_0``
exactly (``xi(0)`` is affine in ``q``): the CoP first moves towards the
swing foot, which pushes the CoM towards the stance foot, the anticipatory
postural adjustment of human gait initiation. With the NAO defaults (0.5 s
initial DSP) ``q`` is 0.017 m from ``p_0`` towards the swing foot, well inside
both soles' hull; the CoM then starts at rest at ``p_0`` to round-off and the
reference is at rest at ``p_0`` for ``t <= 0`` as well. A too short initial
DSP needs a ``q`` outside the feet and is refused.

The parts: :mod:`.plan` (footprints, phases, timing), :mod:`.schedule`
(the support polygon of each phase) and :mod:`.reference` (the CoM reference
derived above).
"""

from __future__ import annotations

from .plan import (
    MAX_PHASE_S,
    MAX_STEP_LENGTH_M,
    MAX_STEPS,
    MAX_TURN_PER_STEP_RAD,
    SIDES,
    STEP_WIDTH_RANGE_M,
    Footstep,
    FootstepPlan,
    WalkingPhase,
    polygon_centroid,
)
from .reference import WalkingReference
from .schedule import WalkingSchedule

__all__ = [
    "MAX_PHASE_S",
    "MAX_STEPS",
    "MAX_STEP_LENGTH_M",
    "MAX_TURN_PER_STEP_RAD",
    "SIDES",
    "STEP_WIDTH_RANGE_M",
    "Footstep",
    "FootstepPlan",
    "WalkingPhase",
    "WalkingReference",
    "WalkingSchedule",
    "polygon_centroid",
]
