"""The ``[stepping]`` section turned into a stepping support, with the checks made before anything runs."""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import ConfigError
from ..support import SupportPolygon
from .policy import StepPolicy
from .region import ReachableRegion, other
from .support import SteppingSupport

#: single soles a robot can step from, and the foot each one is
SINGLE_SOLES = {"nao_left": "left", "nao_right": "right", "polygon": None}
#: the smallest gap between the soles of a humanoid's feet side by side after a step, in [m]
SOLE_GAP_M = 0.02
#: how far inside a humanoid's sole (the hull of its contact points) the stepping schedule keeps the CoP, forward
#: and sideways, in [m]: a CoP demanded on the sole's edge in single support rolls the G1's foot about it (the
#: foot tilts past the fall test), and the stepping QP lands the capture point on the landed sole's edge, where
#: the whole-body controller's CoP error (about 1 cm) tips it (measured with benchmarks/humanoid_step_push.py)
SOLE_MARGIN_M = (0.015, 0.015)


def check_stepping(cfg: Any, controller_class: Any, steppers: Callable[[], Sequence[str]]) -> None:
    """Refuse a ``[stepping]`` section that cannot run: each refusal names one key (exit code 2 on the CLI).

    ``steppers()``: the registered controllers that can step, named in the refusal of one that cannot (asked
    only then: it imports every controller's module, the MPC's solver stack among them).
    """
    st = cfg.stepping
    if not st.enabled:
        return
    if not controller_class.can_step:
        raise ConfigError("stepping.enabled", True,
                          f"false with controller.name = '{cfg.controller.name}', which cannot step "
                          f"({', '.join(steppers())} can)")
    if on_humanoid_feet(cfg):
        _check_humanoid_step(cfg)
        return
    if cfg.plant.engine != "lipm":
        raise ConfigError("plant.engine", cfg.plant.engine,
                          "'lipm' when stepping.enabled = true, or support.kind = 'polygon' with reference.feet = "
                          "'humanoid' (the robot's two feet, the hull of their soles in [support])")
    if cfg.support.kind not in SINGLE_SOLES:
        raise ConfigError("support.kind", cfg.support.kind,
                          "a single sole to step from (" + ", ".join(repr(k) for k in SINGLE_SOLES)
                          + ") when stepping.enabled = true")
    stance = SINGLE_SOLES[cfg.support.kind]
    if stance is not None and stance == st.first_swing_foot:
        raise ConfigError("stepping.first_swing_foot", st.first_swing_foot,
                          f"the free foot: support.kind = '{cfg.support.kind}' stands on the {stance} one")
    if st.max_step_length_m > cfg.plant.com_height_m:
        raise ConfigError("stepping.max_step_length_m", st.max_step_length_m,
                          f"at most plant.com_height_m = {cfg.plant.com_height_m:g} m (a leg about Zc long)")
    if st.max_step_width_m > cfg.plant.com_height_m:
        raise ConfigError("stepping.max_step_width_m", st.max_step_width_m,
                          f"at most plant.com_height_m = {cfg.plant.com_height_m:g} m (a leg about Zc long)")


def on_humanoid_feet(cfg: Any) -> bool:
    """Whether the robot stands on the ``[humanoid]`` robot's two feet (``support.kind = 'polygon'`` with
    ``reference.feet = 'humanoid'``) and steps from one of them, on either engine."""
    return cfg.support.kind == "polygon" and cfg.reference.feet == "humanoid"


def _travel_m(st: Any, width_m: float) -> float:
    """The farthest a swing foot standing ``width_m`` beside the stance ankle travels to a landing of the region."""
    lateral = max(abs(st.max_step_width_m - width_m), abs(width_m - st.min_step_width_m))
    return math.hypot(st.max_step_length_m, lateral)


def _check_humanoid_step(cfg: Any) -> None:
    """The region and the swing within what the robot's legs allow (the limits a walk's plan is held to,
    fri_mpc/walking/feet.py): a landing within the legs' reach of the stance ankle, a swing no faster than the
    slowest leg joint lets the foot move on the swing's minimum-jerk profile."""
    from ..plants.humanoid import walking_feet

    st = cfg.stepping
    if cfg.plant.engine not in ("lipm", "humanoid"):
        raise ConfigError("plant.engine", cfg.plant.engine, "'lipm' or 'humanoid' when stepping on the humanoid's feet")
    feet = walking_feet(cfg.humanoid)
    if st.max_step_length_m > feet.max_step_length_m:
        raise ConfigError("stepping.max_step_length_m", st.max_step_length_m,
                          f"at most the legs' reach {feet.max_step_length_m:.3f} m (posture.reach_limit_m)")
    side_by_side_m = SOLE_GAP_M + 2 * float(np.max(np.abs(feet.left_sole.vertices_m[:, 1])))
    if st.min_step_width_m < side_by_side_m:
        raise ConfigError("stepping.min_step_width_m", st.min_step_width_m,
                          f"at least {side_by_side_m:.3f} m (the soles side by side, apart by a gap so the feet "
                          "never touch)")
    shortest = _travel_m(st, feet.width_m) * feet.swing_time_per_m_s
    if st.min_swing_time_s < shortest:
        raise ConfigError("stepping.min_swing_time_s", st.min_swing_time_s,
                          f"at least {shortest:.3f} s (the farthest landing at the foot speed the slowest leg joint "
                          "allows, posture.foot_speed_limit_mps)")


def inset(polygon: SupportPolygon, margin_m) -> SupportPolygon:
    """``polygon`` with every edge moved inwards by ``|n_x| mx + |n_y| my`` (``margin_m = (mx, my)``, ``n`` its
    outward normal; each vertex where its two shifted edges meet)."""
    A = polygon.A
    b = polygon.b - np.abs(A) @ np.asarray(margin_m, dtype=float)
    n = len(b)
    verts = [np.linalg.solve(A[[i - 1, i]], b[[i - 1, i]]) for i in range(n)]
    return SupportPolygon.from_vertices(np.array(verts), name="humanoid.contact_points")


def humanoid_stepping_support(cfg: Any, standing: SupportPolygon) -> SteppingSupport:
    """The stepping schedule of the ``[humanoid]`` robot standing on both feet (``standing``: the hull of its soles,
    world): the first swing foot lifts off, the other is the stance foot, the region relative to its ankle."""
    from ..plants.humanoid import walking_feet

    st = cfg.stepping
    feet = walking_feet(cfg.humanoid)
    stance = other(st.first_swing_foot)
    ankle = feet.left_ankle_m if stance == "left" else feet.right_ankle_m
    sole = inset((feet.left_sole if stance == "left" else feet.right_sole), SOLE_MARGIN_M).transformed(ankle)
    region = ReachableRegion(st.max_step_length_m, st.min_step_width_m, st.max_step_width_m)
    return SteppingSupport(sole, ankle, region, st.first_swing_foot, st.min_swing_time_s, st.max_steps,
                           standing=standing, policy=StepPolicy.from_settings(st))


def stepping_support(cfg: Any, sole: SupportPolygon) -> SteppingSupport:
    """The stepping schedule from ``sole`` (world), its ankle at ``support.origin_m`` (the origin for a polygon);
    on the humanoid's feet (:func:`on_humanoid_feet`) ``sole`` is the hull of both, and the robot steps from one."""
    st = cfg.stepping
    if on_humanoid_feet(cfg):
        return humanoid_stepping_support(cfg, sole)
    ankle = (0.0, 0.0) if cfg.support.kind == "polygon" else tuple(cfg.support.origin_m)
    if not sole.contains(ankle):
        raise ConfigError("support.vertices_m", sole.vertices_m.tolist(),
                          "a sole around its ankle at the origin when stepping.enabled = true")
    region = ReachableRegion(st.max_step_length_m, st.min_step_width_m, st.max_step_width_m)
    return SteppingSupport(sole, ankle, region, st.first_swing_foot, st.min_swing_time_s, st.max_steps,
                           policy=StepPolicy.from_settings(st))
