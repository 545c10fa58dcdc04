"""The configuration schema: every key of every section, in one place.

Each :class:`Key` has a type, a default, a unit, an allowed range or set of
choices and one line of meaning. Validation (:mod:`fri_mpc.config.loader`)
and ``fri-mpc config --explain`` are both generated from this table, so a
refusal and its documentation can never disagree.

Types: ``float``, ``int``, ``bool``, ``str``; ``pair`` is ``[x, y]`` (two
floats, one per horizontal axis, as Table I gives ``t_sx, t_sy``);
``points`` is a list of ``[x, y]`` pairs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

INF = math.inf


@dataclass(frozen=True)
class Key:
    """One configuration key."""

    name: str
    type: str
    default: Any
    unit: str
    doc: str
    low: float = -INF
    high: float = INF
    low_open: bool = False  # True: value must be > low (not >=)
    choices: Sequence[str] | Callable[[], Sequence[str]] | None = None

    def allowed_choices(self) -> list[str] | None:
        if self.choices is None:
            return None
        return list(self.choices() if callable(self.choices) else self.choices)

    def range_text(self) -> str:
        choices = self.allowed_choices()
        if choices is not None:
            return "one of " + ", ".join(repr(c) for c in choices)
        if self.type == "bool":
            return "true or false"
        if self.type == "str":
            return "a string"
        lo = "(" if self.low_open else "["
        lo_v = "-inf" if self.low == -INF else f"{self.low:g}"
        hi_v = "inf" if self.high == INF else f"{self.high:g}"
        what = {"float": "a number", "int": "an integer", "pair": "[x, y], each", "points": "[[x, y], ...], each"}[self.type]
        return f"{what} in {lo}{lo_v}, {hi_v}]"


def _controller_names() -> list[str]:
    from ..controllers import controller_names

    return controller_names()


def _backend_names() -> list[str]:
    from ..mpc.backends import backend_names

    return backend_names()


def _filter_names() -> list[str]:
    import ude

    return sorted(ude.FILTERS)


def _k(*args, **kw) -> Key:
    return Key(*args, **kw)


SCHEMA: dict[str, dict[str, Key]] = {}


def _section(name: str, keys: list[Key]) -> None:
    SCHEMA[name] = {k.name: k for k in keys}


_section(
    "plant",
    [
        _k("mass_kg", "float", 5.18, "kg", "total mass m of the robot (Table I)", 0.0, 1e4, low_open=True),
        _k("com_height_m", "float", 0.32, "m", "constant CoM height Zc (Table I)", 0.0, 10.0, low_open=True),
        _k("gravity_mps2", "float", 9.81, "m/s^2", "gravitational acceleration g", 0.0, 100.0, low_open=True),
        _k("contact", "str", "ideal", "-", "'ideal' applies any demanded torque; 'rigid_foot' keeps the CoP on the sole",
           choices=("ideal", "rigid_foot")),
        _k("initial_com_m", "pair", [0.0, 0.0], "m", "initial CoM position (walks: offset from the walk's start)", -10.0,
           10.0),
        _k("initial_com_velocity_mps", "pair", [0.0, 0.0], "m/s", "initial CoM velocity", -10.0, 10.0),
    ],
)

_section(
    "model",
    [
        _k("mass_error_fraction", "float", 0.0, "-", "controller's mass = plant's mass x (1 + this)", -0.9, 9.0),
        _k("com_height_error_fraction", "float", 0.0, "-", "controller's CoM height = plant's x (1 + this)", -0.9, 9.0),
    ],
)

_section(
    "sensor",
    [
        _k("noise_com_m", "float", 0.0, "m", "standard deviation of white noise on the measured CoM position", 0.0, 1.0),
        _k("noise_com_velocity_mps", "float", 0.0, "m/s", "standard deviation of white noise on the measured CoM velocity",
           0.0, 10.0),
        _k("delay_steps", "int", 0, "control periods", "measurement delay", 0, 1000),
        _k("seed", "int", 0, "-", "seed of the sensor noise", 0, 2**63 - 1),
    ],
)

_section(
    "simulation",
    [
        _k("duration_s", "float", 10.0, "s", "simulated time", 0.0, 3600.0, low_open=True),
        _k("plant_step_s", "float", 1e-4, "s", "plant integration step", 1e-6, 0.1),
        _k("control_period_s", "float", 1e-3, "s", "controller sample period (a multiple of plant_step_s)", 1e-5, 1.0),
        _k("transient_s", "float", 0.5, "s", "start of the error window of the metrics", 0.0, 3600.0),
        _k("fall_dcm_distance_m", "float", 0.10, "m", "a fall: the DCM this far outside the support polygon", 0.0, 10.0,
           low_open=True),
    ],
)

_section(
    "reference",
    [
        _k("kind", "str", "paper", "-", "'paper': eq. (10) from rest; 'walk', 'walk_turn': footstep plans (LIPM CoM)",
           choices=("paper", "walk", "walk_turn")),
        _k("c1_m", "pair", [3e-4, 3e-4], "m", "C_1 of eq. (10) per axis", -1.0, 1.0),
        _k("c2_m", "pair", [-3e-4, -3e-4], "m", "C_2 of eq. (10) per axis (C_2 = -C_1 keeps the profile bounded)", -1.0, 1.0),
        _k("switch_time_s", "float", 0.1, "s", "t_d of eq. (10), DSP-to-SSP change time (Table I)", 0.0, 100.0),
        _k("max_com_m", "float", 1.0, "m", "refuse a reference whose CoM leaves this distance within the run", 0.0, 100.0,
           low_open=True),
        _k("n_steps", "int", 10, "-", "walk: number of steps", 1, 10000),
        _k("step_length_m", "float", 0.04, "m", "walk: advance per step", -0.08, 0.08),
        _k("step_width_m", "float", 0.10, "m", "walk: lateral distance between the ankles", 0.08, 0.20),
        _k("turn_per_step_rad", "float", 0.15, "rad", "walk_turn: yaw change per step (+: to the left)", -0.5, 0.5),
        _k("single_support_s", "float", 0.4, "s", "walk: single-support duration", 0.0, 10.0, low_open=True),
        _k("double_support_s", "float", 0.1, "s", "walk: double support between steps (the paper's t_d)", 0.0, 10.0,
           low_open=True),
        _k("initial_double_support_s", "float", 0.5, "s", "walk: both feet down before the first step", 0.0, 10.0,
           low_open=True),
        _k("final_double_support_s", "float", 0.5, "s", "walk: the FRI settles between the last two feet", 0.0, 10.0,
           low_open=True),
        _k("first_swing", "str", "right", "-", "walk: the foot that steps first", choices=("left", "right")),
    ],
)

_section(
    "disturbance",
    [
        _k("sine_amplitude_mps2", "pair", [0.0, 0.0], "m/s^2", "amplitude A of A sin(om t + phi)", -1e3, 1e3),
        _k("sine_frequency_radps", "pair", [1.0, 1.0], "rad/s", "frequency om of the sinusoid", 0.0, 1e4),
        _k("sine_phase_rad", "pair", [0.0, 0.0], "rad", "phase phi of the sinusoid (pi/2 makes a cosine)", -100.0, 100.0),
        _k("constant_mps2", "pair", [0.0, 0.0], "m/s^2", "constant offset", -1e3, 1e3),
        _k("step_mps2", "pair", [0.0, 0.0], "m/s^2", "height of a step", -1e3, 1e3),
        _k("step_time_s", "float", 0.0, "s", "time of the step", 0.0, 3600.0),
        _k("pulse_mps2", "pair", [0.0, 0.0], "m/s^2", "height of a rectangular pulse (a push: force / mass)", -1e3, 1e3),
        _k("pulse_start_s", "float", 0.0, "s", "start of the pulse", 0.0, 3600.0),
        _k("pulse_duration_s", "float", 0.0, "s", "duration of the pulse (0: no pulse)", 0.0, 3600.0),
        _k("push_force_N", "float", 0.0, "N", "a push: horizontal force on the CoM (0: none)", 0.0, 1e4),
        _k("push_direction_rad", "float", 0.0, "rad", "direction of the push in the ground plane (0: +x)", -10.0, 10.0),
        _k("push_start_s", "float", 1.0, "s", "start of the push", 0.0, 3600.0),
        _k("push_duration_s", "float", 0.1, "s", "duration of the push", 0.0, 10.0, low_open=True),
        _k("random_push_count", "int", 0, "-", "number of random pushes (uniform direction and start time)", 0, 10000),
        _k("random_push_force_N", "pair", [5.0, 10.0], "N", "[min, max] force of the random pushes", 0.0, 1e4),
        _k("random_push_duration_s", "float", 0.1, "s", "duration of each random push", 0.0, 10.0, low_open=True),
        _k("random_push_seed", "int", 0, "-", "seed of the random pushes", 0, 2**63 - 1),
    ],
)

_section(
    "support",
    [
        _k("kind", "str", "nao_left", "-", "a NAO sole, both soles' hull, any polygon, none, or the walk's footsteps",
           choices=("nao_left", "nao_right", "nao_double", "polygon", "unbounded", "footsteps")),
        _k("vertices_m", "points", [], "m", "vertices of a convex polygon (kind = 'polygon')", -10.0, 10.0),
        _k("origin_m", "pair", [0.0, 0.0], "m", "ankle of the single foot, or midpoint of both ankles", -10.0, 10.0),
        _k("foot_separation_m", "float", 0.10, "m", "distance between the ankles in double support", 0.0, 2.0,
           low_open=True),
    ],
)

_section(
    "controller",
    [
        _k("name", "str", "sfc_ude", "-", "controller, from the registry", choices=_controller_names),
        _k("settling_time_s", "pair", [0.1, 0.1], "s", "SFC design settling time t_s (wn = 4 / (zeta t_s))", 0.0, 100.0,
           low_open=True),
        _k("damping_ratio", "pair", [1.0, 1.0], "-", "SFC damping ratio zeta", 0.0, 100.0, low_open=True),
        # MPC (mpc, mpc_ude) and preview control (preview, preview_ude)
        _k("horizon", "int", 100, "samples", "MPC / preview horizon N", 2, 1000),
        _k("mpc_period_s", "float", 0.01, "s", "sample period of the prediction grid (re-solved every control period)",
           0.0, 1.0, low_open=True),
        _k("backend", "str", "daqp", "-", "QP backend of the MPC (daqp: dual active set, fastest here)", choices=_backend_names),
        _k("solver", "str", "auto", "-", "solver of the backend ('auto': its default; checked against what is installed)"),
        _k("fri_weight", "float", 1.0e4, "1/m^2", "MPC weight of the predicted eq.-(9) FRI error", 0.0, 1e12,
           low_open=True),
        _k("dcm_weight", "float", 1.0e8, "1/m^2", "MPC weight of the DCM error", 0.0, 1e12, low_open=True),
        _k("cop_rate_weight", "float", 1.0e3, "1/m^2", "MPC weight of the CoP change between samples", 0.0, 1e12),
        _k("terminal_slack_weight", "float", 1.0e10, "1/m^2", "MPC quadratic penalty of the terminal slack", 0.0, 1e16,
           low_open=True),
        _k("terminal_slack_linear_weight", "float", 1.0e10, "1/m", "MPC linear (exact) penalty of the terminal slack",
           0.0, 1e16),
        _k("max_polygon_edges", "int", 8, "-", "rows reserved per predicted sample for the support polygon", 3, 64),
        _k("cop_reserve_m", "float", 0.015, "m", "how far inside the polygon the planned (not the applied) CoPs stay",
           0.0, 0.1),
        _k("solver_time_limit_s", "float", 0.0, "s", "time limit of one QP solve (0: none); a time-out falls back", 0.0,
           10.0),
        _k("fast_path", "bool", True, "-", "accept the unconstrained minimiser when it satisfies every constraint"),
        _k("deadline_s", "float", 0.0, "s", "MPC: a step whose solve is not done this long after the step began is "
           "abandoned, the previous plan applied and the step counted in mpc.deadline_misses (0: the control period)",
           0.0, 1.0),
        _k("mpc_first_period_s", "float", 0.0, "s", "MPC: duration of the first predicted sample, the one applied "
           "(0: the control period; = mpc_period_s for a uniform grid)", 0.0, 1.0),
        _k("disturbance_model", "str", "held", "-", "MPC: the disturbance over the horizon: 'held' (the estimate now) or "
           "'harmonic' (a sinusoid of disturbance_frequency_radps fitted to the estimate and its rate)",
           choices=("held", "harmonic")),
        _k("disturbance_frequency_radps", "float", 1.0, "rad/s", "MPC harmonic disturbance model: its frequency",
           0.0, 1e3, low_open=True),
        _k("disturbance_rate_time_constant_s", "float", 0.05, "s", "MPC harmonic disturbance model: time constant of "
           "the filter on the estimate's rate", 0.0, 10.0),
        _k("preview_zmp_weight", "float", 1.0, "1/m^2", "preview control: weight of the ZMP error (Kajita 2003 Qe)", 0.0,
           1e12, low_open=True),
        _k("preview_jerk_weight", "float", 1.0e-6, "s^6/m^2", "preview control: weight of the CoM jerk (R)", 0.0, 1e12,
           low_open=True),
        _k("preview_state_weight", "float", 0.0, "-", "preview control: weight of the state increments (Qx)", 0.0, 1e12),
    ],
)

_section(
    "estimator",
    [
        _k("filter", "str", "first_order", "-", "UDE filter G_f(s)", choices=_filter_names),
        _k("time_constant_s", "pair", [0.05, 0.05], "s", "filter time constant tau (Table I: 0.05 s)", 0.0, 100.0,
           low_open=True),
        _k("natural_frequency_radps", "pair", [20.0, 20.0], "rad/s", "second-order filter natural frequency wf", 0.0,
           1e5, low_open=True),
        _k("damping_ratio", "pair", [1.0, 1.0], "-", "second-order filter damping zeta_f", 0.0, 100.0, low_open=True),
        _k("estimate_bound_mps2", "float", 100.0, "m/s^2", "estimates beyond +/- this are clipped and counted", 0.0,
           1e6, low_open=True),
    ],
)


def explain() -> str:
    """Plain-text listing of every key: default, unit, range, meaning."""
    lines = []
    for sec, keys in SCHEMA.items():
        lines.append(f"[{sec}]")
        for k in keys.values():
            default = repr(k.default).replace("'", '"') if isinstance(k.default, str) else str(k.default).lower() if isinstance(k.default, bool) else str(k.default)
            lines.append(f"  {k.name} = {default}    # [{k.unit}] {k.range_text()}; {k.doc}")
        lines.append("")
    return "\n".join(lines)
