"""Foot contacts of the whole-body QP: point forces in a friction pyramid, the held foot, the contact state.

Each foot touches the floor at ``k`` points (its contact spheres). The force
at a point is written in the pyramid's edge basis, ``f = G beta`` with
``beta >= 0`` and the four edges ``(+-mu, 0, 1)``, ``(0, +-mu, 1)``
(:func:`pyramid_edges`): ``f_z = sum(beta) >= 0`` (unilateral) and
``|f_x| + |f_y| <= mu f_z``, the pyramid inscribed in the friction cone of
coefficient ``mu``. The QP's force variables are then plain bounds
``beta >= 0`` (no friction rows at all), and a point that is not touching
gets ``beta <= 0`` as well: no force.

A **held** foot contributes the stabilised zero-acceleration equality of
its 6-D motion, ``J a + Jdot qd = -K_d v`` (the foot's spatial velocity
``v`` decays at ``K_d``; a pure acceleration constraint would let the soft
contact's drift accumulate). :class:`ContactState` decides, every step from
the measured contact points, which points touch (within ``touch_height_m``
of the floor) and whether the foot is held (every point touching): a foot
that lifts or tilts onto an edge loses its equality, and its untouched
points carry no force, so an unloading foot never pulls on the floor. On a
walk the gait (:mod:`fri_mpc.wbc.gait`) also disables the swing foot: none
of its points touch, whatever their height, so its forces are fixed at zero
and the QP's structure (its variables and rows) stays the same.
"""

from __future__ import annotations

import numpy as np


def pyramid_edges(mu: float) -> np.ndarray:
    """The 3 x 4 matrix ``G`` of the pyramid's edges: ``f = G beta``, ``beta >= 0``."""
    return np.array([[mu, -mu, 0.0, 0.0], [0.0, 0.0, mu, -mu], [1.0, 1.0, 1.0, 1.0]])


class ContactState:
    """Which contact points touch and which feet are held, from the points' heights.

    ``points_per_foot``: k. :meth:`update` takes the world heights of the
    ``2 k`` points (feet in order) and the feet's tilts; it returns whether
    anything changed (the QP's sense vector and bounds are rebuilt only then).
    """

    def __init__(self, points_per_foot: int, touch_height_m: float) -> None:
        self.k = int(points_per_foot)
        self.touch_height_m = float(touch_height_m)
        self.touching = np.ones(2 * self.k, dtype=bool)
        self.held = np.ones(2, dtype=bool)
        self._all_touching = True
        self._touching_now = np.ones(2 * self.k, dtype=bool)
        #: control steps at which some foot was not held (a foot unloaded, lifted or tilted)
        self.unheld_steps = 0
        self.changes = 0

    def update(self, point_heights_m: np.ndarray, enabled: np.ndarray | None = None) -> bool:
        """``enabled``: per foot, whether it may carry force (a walk's swing foot may not: its points never touch)."""
        touching = self._touching_now
        np.less(point_heights_m, self.touch_height_m, out=touching)
        if enabled is not None and not (enabled[0] and enabled[1]):
            touching.reshape(2, self.k)[~enabled] = False
        if self._all_touching and touching.all():  # the common case, settled in two calls
            return False
        # held is a function of touching: the state changed exactly when touching did (compared as bytes: cheap)
        changed = touching.tobytes() != self.touching.tobytes()
        if changed:
            self.touching[:] = touching
            self.held[:] = touching.reshape(2, self.k).all(axis=1)
            self._all_touching = bool(touching.all())
            self.changes += 1
        if not (self.held[0] and self.held[1]):
            self.unheld_steps += 1
        return changed
