"""The ``[stepping]`` section turned into a stepping support, with the checks made before anything runs."""

from __future__ import annotations

from typing import Any, Callable, Sequence

from ..errors import ConfigError
from ..support import SupportPolygon
from .region import ReachableRegion
from .support import SteppingSupport

#: single soles a robot can step from, and the foot each one is
SINGLE_SOLES = {"nao_left": "left", "nao_right": "right", "polygon": None}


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
    if cfg.plant.engine != "lipm":
        raise ConfigError("plant.engine", cfg.plant.engine, "'lipm' when stepping.enabled = true (a massless swing leg)")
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


def stepping_support(cfg: Any, sole: SupportPolygon) -> SteppingSupport:
    """The stepping schedule from ``sole`` (world), its ankle at ``support.origin_m`` (the origin for a polygon)."""
    st = cfg.stepping
    ankle = (0.0, 0.0) if cfg.support.kind == "polygon" else tuple(cfg.support.origin_m)
    if not sole.contains(ankle):
        raise ConfigError("support.vertices_m", sole.vertices_m.tolist(),
                          "a sole around its ankle at the origin when stepping.enabled = true")
    region = ReachableRegion(st.max_step_length_m, st.min_step_width_m, st.max_step_width_m)
    return SteppingSupport(sole, ankle, region, st.first_swing_foot, st.min_swing_time_s, st.max_steps)
