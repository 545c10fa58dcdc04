"""Where a swing foot may land: a reachable region relative to the stance ankle, and the sole it lands.

Feet alternate. A step of the right foot from the left stance lands its ankle
in ``[-L, L] x [-w_max, -w_min]`` relative to the left ankle (``L`` the
largest step length, ``w_min >= 0`` so that the legs never cross), a step of
the left foot from the right stance in the mirror image ``y -> -y``. The
landed sole is the stance sole mirrored about its ankle's x axis (a left and
a right sole), so a symmetric sole lands unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..support import SupportPolygon

SIDES = ("left", "right")


@dataclass(frozen=True)
class ReachableRegion:
    """Landing positions of the swing ankle relative to the stance ankle, in [m].

    ``max_step_length_m``: ``L``, forward and backward; ``min_step_width_m``,
    ``max_step_width_m``: the lateral distance from the stance ankle to the
    landed one (``0 <= w_min <= w_max``: the legs never cross).
    """

    max_step_length_m: float
    min_step_width_m: float
    max_step_width_m: float

    def __post_init__(self) -> None:
        for key in ("max_step_length_m", "min_step_width_m", "max_step_width_m"):
            v = getattr(self, key)
            floor_ok = v >= 0 if key == "min_step_width_m" else v > 0
            if not (isinstance(v, (int, float)) and math.isfinite(v) and floor_ok):
                raise ConfigError(f"stepping.{key}", v,
                                  f"a finite length {'>=' if key == 'min_step_width_m' else '>'} 0 [m]")
        if self.max_step_width_m < self.min_step_width_m:
            raise ConfigError("stepping.max_step_width_m", self.max_step_width_m,
                              f"at least min_step_width_m = {self.min_step_width_m:g} m (else no landing point exists)")

    def polygon(self, swing_side: str) -> SupportPolygon:
        """The region for a step of the ``swing_side`` foot (``"left"``: ``y > 0``), relative to the stance ankle."""
        sign = _sign(swing_side)
        lo, hi = sorted((sign * self.min_step_width_m, sign * self.max_step_width_m))
        if hi - lo < 1e-9:  # one lateral position: a thin box keeps it a polygon
            lo, hi = lo - 5e-10, hi + 5e-10
        L = self.max_step_length_m
        return SupportPolygon.box((-L, L), (lo, hi))


def _sign(side: str) -> float:
    if side not in SIDES:
        raise ConfigError("stepping.first_swing_foot", side, "'left' or 'right'")
    return 1.0 if side == "left" else -1.0


def other(side: str) -> str:
    """The other foot."""
    _sign(side)
    return "right" if side == "left" else "left"


#: mirrored soles by their vertices: a stance query mirrors every control period, and a hull costs 0.3 ms
_MIRRORED: dict[bytes, SupportPolygon] = {}


def mirrored(sole: SupportPolygon) -> SupportPolygon:
    """``sole`` mirrored ``y -> -y`` about its ankle (the other foot's sole); the same object for the same sole."""
    key = sole.vertices_m.tobytes()
    out = _MIRRORED.get(key)
    if out is None:
        if len(_MIRRORED) > 256:  # many soles (a caller's sweep): keep memory bounded
            _MIRRORED.clear()
        out = _MIRRORED[key] = SupportPolygon.from_vertices(sole.vertices_m * np.array([1.0, -1.0]))
    return out


def step_sequence(region: ReachableRegion, stance_sole: SupportPolygon, first_swing_foot: str,
                  n_steps: int) -> tuple[list[SupportPolygon], list[SupportPolygon]]:
    """``(soles, regions)`` of :func:`~fri_mpc.stepping.bounds.capture_region` for ``n_steps`` alternating steps.

    ``stance_sole`` relative to the stance ankle; ``soles[i]`` of the foot in
    stance after step ``i``, ``regions[i]`` of step ``i + 1``.
    """
    soles, regions, side = [stance_sole], [], first_swing_foot
    for _ in range(n_steps):
        regions.append(region.polygon(side))
        soles.append(mirrored(soles[-1]))
        side = other(side)
    return soles, regions
