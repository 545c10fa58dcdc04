"""The fall test: when no CoP under the foot can bring the robot back.

The run stops at the first sample where the divergent component of motion
``xi = x + xdot / w`` is farther than ``fall_dcm_distance_m`` outside the
support polygon (from the reference's DCM when the support is unbounded), or
the state is not finite. With ankle torque alone ``xi' = w (xi - p) + d / w``:
once ``xi`` is outside the polygon by more than ``|d| / w2``, no CoP on the
sole can turn it back and it diverges exponentially. The default 0.10 m is
beyond that offset for disturbances up to 3 m/s^2 (NAO) and is two thirds of
the NAO foot length (docs/formulation.md, section 8).
"""

from __future__ import annotations

import math

import numpy as np

from .support import SupportSchedule


class DCMFallTest:
    """``check(k, time_s, com_m, com_velocity_mps)`` is True at a fall."""

    def __init__(self, omega: float, support: SupportSchedule, reference_dcm_m: np.ndarray, distance_m: float) -> None:
        self.omega = omega
        self.support = support
        self.reference_dcm_m = reference_dcm_m
        self.distance_m = distance_m
        self._rows: dict[int, list[tuple[float, float, float]]] = {}

    def _halfplanes(self, poly) -> list[tuple[float, float, float]]:
        rows = self._rows.get(id(poly))
        if rows is None:
            rows = self._rows[id(poly)] = [(float(a[0]), float(a[1]), float(b)) for a, b in zip(poly.A, poly.b)]
        return rows

    def check(self, k: int, time_s: float, com_m, com_velocity_mps) -> bool:
        xi0 = float(com_m[0]) + float(com_velocity_mps[0]) / self.omega
        xi1 = float(com_m[1]) + float(com_velocity_mps[1]) / self.omega
        if not (math.isfinite(xi0) and math.isfinite(xi1)):
            return True
        poly = self.support.polygon_at(time_s)
        if poly.is_bounded:
            # inside every edge line: inside the polygon. Outside, the edge-line margin is a lower bound of the
            # Euclidean distance, so the exact distance is computed only then
            if all(a0 * xi0 + a1 * xi1 <= b for a0, a1, b in self._halfplanes(poly)):
                return False
            return float(poly.distance_outside(np.array([xi0, xi1]))) > self.distance_m
        ref = self.reference_dcm_m[k]
        return math.hypot(xi0 - ref[0], xi1 - ref[1]) > self.distance_m
