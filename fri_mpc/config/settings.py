"""Typed settings: one frozen pydantic model per configurable part, defaults once.

Every section of a configuration file is one model below, and every key one
field whose name or description carries its unit. The same definitions drive

- validation of a TOML file, of ``--set`` overrides and of a dict given from
  Python (:func:`fri_mpc.config.validate`): pydantic checks types and ranges,
  and a refusal is turned into the project's one-line message
  ``section.key = value: expected ...`` (:class:`~fri_mpc.errors.ConfigError`,
  a ``ValueError``);
- ``fri-mpc config --explain`` (:func:`fri_mpc.config.explain`);
- the objects the blocks of the simulation are built from: the simulator takes
  :class:`SimulationSettings`, the estimator :class:`EstimatorSettings`, the
  MPC :class:`MPCSettings` and so on; no block keeps defaults of its own.

Field types are built by :func:`real`, :func:`integer`, :func:`pair`,
:func:`points` and :func:`choice`, which attach a :class:`Spec` (kind, unit,
range, choices) that both pydantic's constraints and the human-readable range
text are made from, so the two cannot disagree.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Annotated, Any, Callable, ClassVar, Sequence

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator

from ..errors import ConfigError

INF = math.inf


@dataclass(frozen=True)
class Spec:
    """What a key accepts, in words: kind, unit and range or choices."""

    kind: str  # float, int, bool, str, pair, points
    unit: str = "-"
    low: float = -INF
    high: float = INF
    low_open: bool = False
    choices: Sequence[str] | Callable[[], Sequence[str]] | None = None
    pair_meaning: str = "[x, y]"

    def allowed_choices(self) -> list[str] | None:
        if self.choices is None:
            return None
        return list(self.choices() if callable(self.choices) else self.choices)

    def range_text(self) -> str:
        choices = self.allowed_choices()
        if choices is not None:
            return "one of " + ", ".join(repr(c) for c in choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "a string"
        lo = "(" if self.low_open else "["
        lo_v = "-inf" if self.low == -INF else f"{self.low:g}"
        hi_v = "inf" if self.high == INF else f"{self.high:g}"
        what = {"float": "a number", "int": "an integer", "pair": f"{self.pair_meaning}, each",
                "points": "[[x, y], ...], each", "foot_points": "[] or [left, right], each [[x, y, z], ...] of "
                "at least 3 points, the same count on both feet, each coordinate",
                "table": "a table {name = number, ...}, each number"}[self.kind]
        return f"{what} in {lo}{lo_v}, {hi_v}]"

    def expected(self) -> str:
        """The ``expected ...`` part of a refusal."""
        text = self.range_text()
        if self.kind in ("float", "int", "pair", "points", "foot_points", "table"):
            text += f" [{self.unit}]"
        return text


# ---------------------------------------------------------------------------
# field types
# ---------------------------------------------------------------------------


def _number(v: Any) -> Any:
    """TOML numbers only: a bool or a string is not a number (pydantic would coerce them)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError("not a number")
    return float(v)


def _whole(v: Any) -> Any:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError("not an integer")
    return v


def _sequence(n: int | None) -> Callable[[Any], Any]:
    def check(v: Any) -> Any:
        if not isinstance(v, (list, tuple)) or (n is not None and len(v) != n):
            raise ValueError("wrong shape")
        return tuple(v)

    return check


def _bool(v: Any) -> Any:
    if not isinstance(v, bool):
        raise ValueError("not a bool")
    return v


def _string(v: Any) -> Any:
    if not isinstance(v, str):
        raise ValueError("not a string")
    return v


def _constraints(low: float, high: float, low_open: bool) -> dict[str, float]:
    out: dict[str, float] = {}
    if low != -INF:
        out["gt" if low_open else "ge"] = low
    if high != INF:
        out["le"] = high
    return out


def real(low: float = -INF, high: float = INF, *, low_open: bool = False, unit: str = "-"):
    """A finite float in ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    spec = Spec("float", unit, low, high, low_open)
    return Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False, **_constraints(low, high, low_open)), spec]


def integer(low: float = -INF, high: float = INF, *, unit: str = "-"):
    spec = Spec("int", unit, low, high)
    return Annotated[int, BeforeValidator(_whole), Field(**_constraints(low, high, False)), spec]


def pair(low: float = -INF, high: float = INF, *, low_open: bool = False, unit: str = "-", meaning: str = "[x, y]"):
    """Two floats, one per horizontal axis ``[x, y]`` (or ``[min, max]`` where ``meaning`` says so)."""
    elem = Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False, **_constraints(low, high, low_open))]
    spec = Spec("pair", unit, low, high, low_open, pair_meaning=meaning)
    return Annotated[tuple[elem, elem], BeforeValidator(_sequence(2)), spec]


def triple(low: float = -INF, high: float = INF, *, unit: str = "-", meaning: str = "[x, y, z]"):
    """Three floats (a point in space)."""
    elem = Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False, **_constraints(low, high, False))]
    spec = Spec("pair", unit, low, high, pair_meaning=meaning)
    return Annotated[tuple[elem, elem, elem], BeforeValidator(_sequence(3)), spec]


def points(low: float = -INF, high: float = INF, *, unit: str = "-"):
    """A list of ``[x, y]`` pairs."""
    elem = Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False, **_constraints(low, high, False))]
    point = Annotated[tuple[elem, elem], BeforeValidator(_sequence(2))]
    spec = Spec("points", unit, low, high)
    return Annotated[tuple[point, ...], BeforeValidator(_sequence(None)), spec]


def choice(choices: Sequence[str] | Callable[[], Sequence[str]]):
    """A string among ``choices`` (a sequence, or a function for registries)."""
    spec = Spec("str", choices=choices)

    def check(v: str) -> str:
        allowed = spec.allowed_choices() or []
        if v not in allowed:
            raise ValueError("not a choice")
        return v

    return Annotated[str, BeforeValidator(_string), AfterValidator(check), spec]


Flag = Annotated[bool, BeforeValidator(_bool), Spec("bool")]
Text = Annotated[str, BeforeValidator(_string), Spec("str")]


def _controller_names() -> list[str]:
    from ..controllers.registry import controller_names

    return controller_names()


def _plant_names() -> list[str]:
    from ..plants.registry import plant_names

    return plant_names()


def _filter_names() -> list[str]:
    import ude

    return sorted(ude.FILTERS)


#: the built-in QP backends of the MPC (which have a solver installed is checked when an MPC is built);
#: a test keeps this list equal to the built-in backends of :mod:`fri_mpc.mpc.backends`
BACKEND_NAMES = ("casadi", "daqp", "osqp", "qpsolvers")


def _backend_names() -> list[str]:
    """The built-in backends, and any a plugin registered (``fri_mpc.mpc.backends.register_backend``).

    The backend registry is consulted only if something already imported it:
    validating a configuration never loads the MPC's solver stack.
    """
    registry = sys.modules.get("fri_mpc.mpc.backends")
    return sorted(set(BACKEND_NAMES) | set(getattr(registry, "BACKENDS", {})))


class Settings(BaseModel):
    """Base of every section: frozen, unknown keys refused.

    Built from keyword arguments (``PlantSettings(mass_kg=30.0)``) or by the
    configuration loader; either way a bad value raises
    :class:`~fri_mpc.errors.ConfigError` (a ``ValueError``) naming
    ``section.key``, the value and what was expected.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=False)

    #: the TOML section whose keys these are
    section: ClassVar[str] = ""

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise refusal(type(self), data, exc) from None


def refusal(model: type["Settings"], data: dict, exc: ValidationError) -> ConfigError:
    """The one-line :class:`ConfigError` for the first error pydantic found in ``data``."""
    err = exc.errors()[0]
    cause = (err.get("ctx") or {}).get("error")
    if isinstance(cause, ConfigError):  # a check across keys of the section, already in words
        return cause
    key = str(err["loc"][0]) if err["loc"] else "?"
    full = f"{model.section}.{key}"
    if err["type"] == "extra_forbidden":
        return ConfigError(full, data.get(key), f"a key of [{model.section}]: " + ", ".join(model.model_fields))
    return ConfigError(full, data.get(key, err.get("input")), field_spec(model, key).expected())


# ---------------------------------------------------------------------------
# the sections
# ---------------------------------------------------------------------------


class PlantSettings(Settings):
    """``[plant]``: the true robot and how its feet meet the ground."""

    section: ClassVar[str] = "plant"

    mass_kg: real(0.0, 1e4, low_open=True, unit="kg") = Field(5.18, description="total mass m of the robot (Table I)")
    com_height_m: real(0.0, 10.0, low_open=True, unit="m") = Field(0.32, description="constant CoM height Zc (Table I)")
    gravity_mps2: real(0.0, 100.0, low_open=True, unit="m/s^2") = Field(9.81, description="gravitational acceleration g")
    contact: choice(("ideal", "rigid_foot")) = Field(
        "ideal", description="'ideal' applies any demanded torque; 'rigid_foot' keeps the CoP on the sole")
    initial_com_m: pair(-10.0, 10.0, unit="m") = Field(
        (0.0, 0.0), description="initial CoM position (walks: offset from the walk's start)")
    initial_com_velocity_mps: pair(-10.0, 10.0, unit="m/s") = Field((0.0, 0.0), description="initial CoM velocity")
    engine: choice(_plant_names) = Field(
        "lipm", description="physics, from the plant registry: 'lipm' the exact pendulum; 'mujoco' the "
                            "telescopic-leg multibody ([mujoco]); 'humanoid' the G1 under a whole-body QP ([humanoid])")
    ankle_height_m: real(0.0, 1.0, unit="m") = Field(
        0.0, description="height of the ankle axis above the sole (0: the paper's LIPM; NAO about 0.045)")


class ModelErrorSettings(Settings):
    """``[model]``: how the controller's model differs from the plant."""

    section: ClassVar[str] = "model"

    mass_error_fraction: real(-0.9, 9.0) = Field(0.0, description="controller's mass = plant's mass x (1 + this)")
    com_height_error_fraction: real(-0.9, 9.0) = Field(
        0.0, description="controller's CoM height = plant's x (1 + this)")


class SensorSettings(Settings):
    """``[sensor]``: what the controller measures of the true state."""

    section: ClassVar[str] = "sensor"

    noise_com_m: real(0.0, 1.0, unit="m") = Field(
        0.0, description="standard deviation of white noise on the measured CoM position")
    noise_com_velocity_mps: real(0.0, 10.0, unit="m/s") = Field(
        0.0, description="standard deviation of white noise on the measured CoM velocity")
    delay_steps: integer(0, 1000, unit="control periods") = Field(0, description="measurement delay")
    seed: integer(0, 2**63 - 1) = Field(0, description="seed of the sensor noise")


class SimulationSettings(Settings):
    """``[simulation]``: timing and termination of a run."""

    section: ClassVar[str] = "simulation"

    duration_s: real(0.0, 3600.0, low_open=True, unit="s") = Field(10.0, description="simulated time")
    plant_step_s: real(1e-6, 0.1, unit="s") = Field(1e-4, description="plant integration step")
    control_period_s: real(1e-5, 1.0, unit="s") = Field(
        1e-3, description="controller sample period (a multiple of plant_step_s)")
    transient_s: real(0.0, 3600.0, unit="s") = Field(0.5, description="start of the error window of the metrics")
    fall_dcm_distance_m: real(0.0, 10.0, low_open=True, unit="m") = Field(
        0.10, description="a fall: the DCM this far outside the support polygon")

    @model_validator(mode="after")
    def _timing(self) -> "SimulationSettings":
        if not self.transient_s < self.duration_s:
            raise ConfigError("simulation.transient_s", self.transient_s, f"a number in [0, duration_s = {self.duration_s}) [s]")
        if self.control_period_s > self.duration_s:
            raise ConfigError("simulation.control_period_s", self.control_period_s, f"at most duration_s = {self.duration_s} [s]")
        m = self.substeps_per_period
        if m < 1 or abs(m * self.plant_step_s - self.control_period_s) > 1e-9 * self.control_period_s:
            raise ConfigError("simulation.control_period_s", self.control_period_s,
                              f"an integer multiple of simulation.plant_step_s = {self.plant_step_s} [s]")
        return self

    @property
    def substeps_per_period(self) -> int:
        """Plant steps per control period."""
        return int(round(self.control_period_s / self.plant_step_s))

    @property
    def n_steps(self) -> int:
        """Control periods in the run."""
        return int(math.floor(self.duration_s / self.control_period_s + 1e-9))


#: the NAO's walks (reference.feet = "nao"): its longest step and its ankles' spacing, in [m]; fri_mpc.walking.plan
#: refuses beyond them (the NAO sole's inner edge is 0.038 m from the ankle: closer than 0.076 m the soles overlap)
NAO_MAX_STEP_LENGTH_M = 0.08
NAO_STEP_WIDTH_RANGE_M = (0.08, 0.20)


class ReferenceSettings(Settings):
    """``[reference]``: what the FRI should track."""

    section: ClassVar[str] = "reference"

    kind: choice(("paper", "walk", "walk_turn")) = Field(
        "paper", description="'paper': eq. (10) from rest; 'walk', 'walk_turn': footstep plans (LIPM CoM)")
    c1_m: pair(-1.0, 1.0, unit="m") = Field((3e-4, 3e-4), description="C_1 of eq. (10) per axis")
    c2_m: pair(-1.0, 1.0, unit="m") = Field(
        (-3e-4, -3e-4), description="C_2 of eq. (10) per axis (C_2 = -C_1 keeps the profile bounded)")
    switch_time_s: real(0.0, 100.0, unit="s") = Field(
        0.1, description="t_d of eq. (10), DSP-to-SSP change time (Table I)")
    max_com_m: real(0.0, 100.0, low_open=True, unit="m") = Field(
        1.0, description="refuse a reference whose CoM leaves this distance within the run")
    n_steps: integer(1, 10000) = Field(10, description="walk: number of steps")
    feet: choice(("nao", "humanoid")) = Field(
        "nao", description="walk: the soles of the plan: 'nao' (its limits), 'humanoid' (the [humanoid] robot's)")
    step_length_m: real(-0.5, 0.5, unit="m") = Field(
        0.04, description=f"walk: advance per step (NAO feet: at most {NAO_MAX_STEP_LENGTH_M:g} m; a humanoid's: its "
                          "legs' reach)")
    step_width_m: real(0.05, 0.5, unit="m") = Field(
        0.10, description="walk: lateral distance between the ankles (NAO: "
                          f"{NAO_STEP_WIDTH_RANGE_M[0]:g}-{NAO_STEP_WIDTH_RANGE_M[1]:g} m; a humanoid's: its stance)")
    turn_per_step_rad: real(-0.5, 0.5, unit="rad") = Field(
        0.15, description="walk_turn: yaw change per step (+: to the left)")
    single_support_s: real(0.0, 10.0, low_open=True, unit="s") = Field(0.4, description="walk: single-support duration")
    double_support_s: real(0.0, 10.0, low_open=True, unit="s") = Field(
        0.1, description="walk: double support between steps (the paper's t_d)")
    initial_double_support_s: real(0.0, 10.0, low_open=True, unit="s") = Field(
        0.5, description="walk: both feet down before the first step")
    final_double_support_s: real(0.0, 10.0, low_open=True, unit="s") = Field(
        0.5, description="walk: the FRI settles between the last two feet")
    first_swing: choice(("left", "right")) = Field("right", description="walk: the foot that steps first")


class DisturbanceSettings(Settings):
    """``[disturbance]``: the unknown acceleration ``d(t)`` and pushes."""

    section: ClassVar[str] = "disturbance"

    sine_amplitude_mps2: pair(-1e3, 1e3, unit="m/s^2") = Field((0.0, 0.0), description="amplitude A of A sin(om t + phi)")
    sine_frequency_radps: pair(0.0, 1e4, unit="rad/s") = Field((1.0, 1.0), description="frequency om of the sinusoid")
    sine_phase_rad: pair(-100.0, 100.0, unit="rad") = Field(
        (0.0, 0.0), description="phase phi of the sinusoid (pi/2 makes a cosine)")
    constant_mps2: pair(-1e3, 1e3, unit="m/s^2") = Field((0.0, 0.0), description="constant offset")
    step_mps2: pair(-1e3, 1e3, unit="m/s^2") = Field((0.0, 0.0), description="height of a step")
    step_time_s: real(0.0, 3600.0, unit="s") = Field(0.0, description="time of the step")
    pulse_mps2: pair(-1e3, 1e3, unit="m/s^2") = Field(
        (0.0, 0.0), description="height of a rectangular pulse (a push: force / mass)")
    pulse_start_s: real(0.0, 3600.0, unit="s") = Field(0.0, description="start of the pulse")
    pulse_duration_s: real(0.0, 3600.0, unit="s") = Field(0.0, description="duration of the pulse (0: no pulse)")
    push_force_N: real(0.0, 1e4, unit="N") = Field(0.0, description="a push: horizontal force on the CoM (0: none)")
    push_direction_rad: real(-10.0, 10.0, unit="rad") = Field(
        0.0, description="direction of the push in the ground plane (0: +x)")
    push_start_s: real(0.0, 3600.0, unit="s") = Field(1.0, description="start of the push")
    push_duration_s: real(0.0, 10.0, low_open=True, unit="s") = Field(0.1, description="duration of the push")
    random_push_count: integer(0, 10000) = Field(
        0, description="number of random pushes (uniform direction and start time)")
    random_push_force_N: pair(0.0, 1e4, unit="N", meaning="[min, max]") = Field(
        (5.0, 10.0), description="[min, max] force of the random pushes")
    random_push_duration_s: real(0.0, 10.0, low_open=True, unit="s") = Field(
        0.1, description="duration of each random push")
    random_push_seed: integer(0, 2**63 - 1) = Field(0, description="seed of the random pushes")


class SupportSettings(Settings):
    """``[support]``: where the CoP may act."""

    section: ClassVar[str] = "support"

    kind: choice(("nao_left", "nao_right", "nao_double", "polygon", "unbounded", "footsteps")) = Field(
        "nao_left", description="a NAO sole, both soles' hull, any polygon, none, or the walk's footsteps")
    vertices_m: points(-10.0, 10.0, unit="m") = Field(
        (), description="vertices of a convex polygon (kind = 'polygon'), in world coordinates")
    origin_m: pair(-10.0, 10.0, unit="m") = Field(
        (0.0, 0.0), description="NAO soles: ankle of the single foot, or midpoint of both ankles (not with 'polygon')")
    foot_separation_m: real(0.0, 2.0, low_open=True, unit="m") = Field(
        0.10, description="distance between the ankles in double support")


class SFCSettings(Settings):
    """The paper's state feedback (``sfc``, ``sfc_ude``): gains from settling time and damping."""

    section: ClassVar[str] = "controller"

    settling_time_s: pair(0.0, 100.0, low_open=True, unit="s") = Field(
        (0.1, 0.1), description="SFC design settling time t_s (wn = 4 / (zeta t_s))")
    damping_ratio: pair(0.0, 100.0, low_open=True) = Field((1.0, 1.0), description="SFC damping ratio zeta")


class HorizonSettings(Settings):
    """The prediction grid shared by the MPC and preview control."""

    section: ClassVar[str] = "controller"

    horizon: integer(2, 1000, unit="samples") = Field(40, description="MPC / preview horizon N")
    mpc_period_s: real(0.0, 1.0, low_open=True, unit="s") = Field(
        0.025, description="sample period of the prediction grid (re-solved every control period)")


class MPCSettings(HorizonSettings):
    """The constrained MPC (``mpc``, ``mpc_ude``): cost, constraints and QP backend."""

    backend: choice(_backend_names) = Field(
        "daqp", description="QP backend of the MPC (daqp: dual active set, fastest here)")
    solver: Text = Field("auto", description="solver of the backend ('auto': its default; checked against what is installed)")
    fri_weight: real(0.0, 1e12, low_open=True, unit="1/m^2") = Field(
        1.0e4, description="MPC weight of the predicted eq.-(9) FRI error")
    dcm_weight: real(0.0, 1e12, low_open=True, unit="1/m^2") = Field(
        1.0e8, description="MPC weight of the DCM error (the MPC's feedback: soft, it tracks loosely)")
    cop_rate_weight: real(0.0, 1e12, unit="1/m^2") = Field(
        1.0e3, description="MPC weight of the CoP change between samples")
    terminal_slack_weight: real(0.0, 1e16, low_open=True, unit="1/m^2") = Field(
        1.0e10, description="MPC quadratic penalty of the terminal slack")
    terminal_slack_linear_weight: real(0.0, 1e16, unit="1/m") = Field(
        1.0e10, description="MPC linear (exact) penalty of the terminal slack (above the largest terminal multiplier)")
    max_polygon_edges: integer(3, 64) = Field(8, description="rows reserved per predicted sample for the support polygon")
    cop_reserve_m: real(0.0, 0.1, unit="m") = Field(
        0.015, description="how far inside the polygon the planned (not the applied) CoPs stay")
    solver_time_limit_s: real(0.0, 10.0, unit="s") = Field(
        0.0, description="time limit of one QP solve (0: none); a time-out falls back")
    fast_path: Flag = Field(True, description="accept the unconstrained minimiser when it satisfies every constraint")
    deadline_s: real(0.0, 1.0, unit="s") = Field(
        0.0, description="MPC: a step whose solve is not done this long after the step began is abandoned, the "
        "previous plan applied and the step counted in mpc.deadline_misses (0: the control period)")
    enforce_deadline: Flag = Field(
        False, description="MPC: false (default): every solve finishes, so results depend on the configuration only, "
        "and late solves are counted in mpc.deadline_overruns; true: abandon a late solve as a robot must (results "
        "then depend on the machine's load; fri-mpc run --realtime)")
    mpc_first_period_s: real(0.0, 1.0, unit="s") = Field(
        0.0, description="MPC: duration of the first predicted sample, the one applied (0: the control period; "
        "= mpc_period_s for a uniform grid)")
    disturbance_model: choice(("held", "harmonic")) = Field(
        "held", description="MPC: the disturbance over the horizon: 'held' (the estimate now) or 'harmonic' (a "
        "sinusoid of disturbance_frequency_radps fitted to the estimate and its rate)")
    disturbance_frequency_radps: real(0.0, 1e3, low_open=True, unit="rad/s") = Field(
        1.0, description="MPC harmonic disturbance model: its frequency")
    disturbance_rate_time_constant_s: real(0.0, 10.0, unit="s") = Field(
        0.05, description="MPC harmonic disturbance model: time constant of the filter on the estimate's rate")


class PreviewSettings(HorizonSettings):
    """Kajita's preview control (``preview``, ``preview_ude``)."""

    preview_zmp_weight: real(0.0, 1e12, low_open=True, unit="1/m^2") = Field(
        1.0, description="preview control: weight of the ZMP error (Kajita 2003 Qe)")
    preview_jerk_weight: real(0.0, 1e12, low_open=True, unit="s^6/m^2") = Field(
        1.0e-6, description="preview control: weight of the CoM jerk (R)")
    preview_state_weight: real(0.0, 1e12) = Field(
        0.0, description="preview control: weight of the state increments (Qx)")


class ControllerSettings(SFCSettings, MPCSettings, PreviewSettings):
    """``[controller]``: which controller, and the settings of every family.

    One flat TOML section; each controller reads the family it belongs to
    (an object of this class is an :class:`SFCSettings`, an
    :class:`MPCSettings` and a :class:`PreviewSettings`).
    """

    name: choice(_controller_names) = Field("sfc_ude", description="controller, from the registry")


class EstimatorSettings(Settings):
    """``[estimator]``: the UDE filter of each axis."""

    section: ClassVar[str] = "estimator"

    filter: choice(_filter_names) = Field("first_order", description="UDE filter G_f(s)")
    time_constant_s: pair(0.0, 100.0, low_open=True, unit="s") = Field(
        (0.05, 0.05), description="filter time constant tau (Table I: 0.05 s)")
    natural_frequency_radps: pair(0.0, 1e5, low_open=True, unit="rad/s") = Field(
        (20.0, 20.0), description="second-order filter natural frequency wf")
    damping_ratio: pair(0.0, 100.0, low_open=True) = Field((1.0, 1.0), description="second-order filter damping zeta_f")
    estimate_bound_mps2: real(0.0, 1e6, low_open=True, unit="m/s^2") = Field(
        100.0, description="estimates beyond +/- this are clipped and counted")


#: physics steps of the MuJoCo plant per contact time constant, at least
STEPS_PER_CONTACT_TIMECONST = 8
#: largest leg-correction natural frequency times physics step (the light foot rocks beyond it)
LEG_WN_STEP_MAX = 0.01


class MujocoSettings(Settings):
    """``[mujoco]``: the multibody plant of ``plant.engine = "mujoco"`` (ignored by the LIPM engine)."""

    section: ClassVar[str] = "mujoco"

    timestep_s: real(1e-6, 0.01, unit="s") = Field(
        0.00025, description="physics step (at most contact_timeconst_s / 8; divides the control period)")
    foot_mass_kg: real(0.0, 100.0, low_open=True, unit="kg") = Field(0.1, description="mass of the foot body")
    sole_thickness_m: real(0.0, 0.2, low_open=True, unit="m") = Field(0.01, description="thickness of the sole prism")
    friction_coefficient: real(0.0, 10.0, low_open=True) = Field(1.0, description="sliding friction of sole and ground")
    contact_timeconst_s: real(0.0, 1.0, low_open=True, unit="s") = Field(
        0.002, description="MuJoCo solref time constant of the sole contact")
    contact_dampratio: real(0.0, 100.0, low_open=True) = Field(2.0, description="MuJoCo solref damping ratio")
    contact_impedance: real(0.0, 0.9999, low_open=True) = Field(
        0.99, description="MuJoCo solimp d0 = dwidth of the sole contact, in (0, 1)")
    contact_sphere_radius_m: real(0.0, 0.05, low_open=True, unit="m") = Field(
        0.001, description="radius of the contact sphere at each sole vertex")
    leg_natural_frequency_radps: real(0.0, 1e4, low_open=True, unit="rad/s") = Field(
        40.0, description="height correction of the leg (at most 0.01 / timestep_s)")
    leg_damping_ratio: real(0.0, 100.0, low_open=True) = Field(1.0, description="damping of the leg's height correction")
    friction_impratio: real(1.0, 1e4) = Field(
        1000.0, description="MuJoCo impratio: the sole's friction constraints this many times harder than the "
                            "normal one (a held 5.6 N push creeps the NAO sole 141 um/s at 1, 0.14 um/s at 1000)")
    noslip_iterations: integer(0, 100) = Field(
        0, description="MuJoCo's no-slip post-solver passes (0: off, the hard friction holds the sole; "
                       "each pass costs about a tenth of an mj_step)")

    @model_validator(mode="after")
    def _steps(self) -> "MujocoSettings":
        limit = self.contact_timeconst_s / STEPS_PER_CONTACT_TIMECONST
        if self.timestep_s > limit * (1 + 1e-9):
            raise ConfigError("mujoco.timestep_s", self.timestep_s,
                              f"at most contact_timeconst_s / {STEPS_PER_CONTACT_TIMECONST} = {limit:g} s "
                              "(the contact is too stiff for the step)")
        if self.leg_natural_frequency_radps * self.timestep_s > LEG_WN_STEP_MAX * (1 + 1e-9):
            raise ConfigError("mujoco.leg_natural_frequency_radps", self.leg_natural_frequency_radps,
                              f"at most {LEG_WN_STEP_MAX} / timestep_s = {LEG_WN_STEP_MAX / self.timestep_s:g} rad/s")
        return self


#: H.264 in yuv420p codes 16 x 16 pixel blocks: a frame size that is not a multiple would be resized by the encoder
VIDEO_BLOCK_PX = 16


class VideoSettings(Settings):
    """How ``run.mp4`` is drawn (``fri-mpc run --video``, ``fri_mpc.simulate(..., video=True)``).

    Not a section of the configuration file: the video is an output of a run,
    not part of the experiment. Built from Python to change the defaults.
    """

    section: ClassVar[str] = "video"

    fps: real(1.0, 240.0, unit="1/s") = Field(
        30.0, description="frames per simulated second, played back at the same rate (real time)")
    width_px: integer(VIDEO_BLOCK_PX, 3840, unit="px") = Field(640, description="frame width (a multiple of 16)")
    height_px: integer(VIDEO_BLOCK_PX, 2160, unit="px") = Field(480, description="frame height (a multiple of 16)")
    camera_distance_heights: real(0.5, 100.0, unit="-") = Field(
        2.8, description="camera distance from the followed body, in robot heights (its highest body origin at time 0)")
    camera_elevation_deg: real(-89.0, 0.0, unit="deg") = Field(
        -15.0, description="camera elevation (negative: looking down)")
    camera_azimuth_deg: real(-360.0, 360.0, unit="deg") = Field(
        135.0, description="camera azimuth about the vertical (MuJoCo's convention: 90 looks along +y)")
    multisamples: integer(0, 16) = Field(
        4, description="multisample anti-aliasing of the offscreen buffer (0: off, about twice as fast in software GL)")
    arrow_heights_per_weight: real(0.0, 100.0, low_open=True, unit="-") = Field(
        1.5, description="push arrow length per body weight of force, in robot heights")

    @model_validator(mode="after")
    def _blocks(self) -> "VideoSettings":
        for key in ("width_px", "height_px"):
            value = getattr(self, key)
            if value % VIDEO_BLOCK_PX:
                raise ConfigError(f"video.{key}", value, f"a multiple of {VIDEO_BLOCK_PX} px (H.264 blocks)")
        return self


def foot_points(low: float = -INF, high: float = INF, *, unit: str = "-"):
    """``[]`` or ``[left, right]``: each foot's points ``[[x, y, z], ...]`` (in its link frame)."""
    elem = Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False, **_constraints(low, high, False))]
    point = Annotated[tuple[elem, elem, elem], BeforeValidator(_sequence(3))]
    foot = Annotated[tuple[point, ...], BeforeValidator(_sequence(None))]
    spec = Spec("foot_points", unit, low, high)
    return Annotated[tuple[foot, ...], BeforeValidator(_sequence(None)), spec]


def _name_table(v: Any) -> Any:
    if not isinstance(v, dict) or not all(isinstance(k, str) for k in v):
        raise ValueError("not a table of names")
    return dict(v)


def number_table(low: float = -INF, high: float = INF, *, unit: str = "-"):
    """A TOML table ``{name = number, ...}`` (names checked where they are known: the robot's joints)."""
    elem = Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False, **_constraints(low, high, False))]
    spec = Spec("table", unit, low, high)
    return Annotated[dict[str, elem], BeforeValidator(_name_table), spec]


class HumanoidSettings(Settings):
    """``[humanoid]``: the robot of ``plant.engine = "humanoid"`` and its whole-body controller (docs/humanoid.md)."""

    section: ClassVar[str] = "humanoid"

    model: choice(("g1",)) = Field("g1", description="shipped robot: 'g1' the Unitree G1 of example-robot-data")
    urdf: Text = Field("", description="path of a user's URDF (empty: the shipped model); its feet and torso below")
    left_foot_link: Text = Field("left_ankle_roll_link", description="link of the left foot (its collision spheres touch)")
    right_foot_link: Text = Field("right_ankle_roll_link", description="link of the right foot")
    torso_link: Text = Field("torso_link", description="link that carries the payload and whose orientation is held")
    push_body: Text = Field("pelvis", description="body on which [disturbance] pushes act as a force")
    knee_angle_rad: real(0.0, 2.0, unit="rad") = Field(0.6, description="knee bend of the solved standing posture")
    payload_kg: real(0.0, 100.0, unit="kg") = Field(0.0, description="unmodelled point mass fixed to the torso")
    payload_offset_m: triple(-2.0, 2.0, unit="m", meaning="[x, y, z] in the torso frame") = Field(
        (0.0, 0.0, 0.0), description="payload position in the torso frame")
    timestep_s: real(1e-4, 0.005, unit="s") = Field(0.001, description="MuJoCo step = whole-body control period")
    contact_timeconst_s: real(0.0, 1.0, low_open=True, unit="s") = Field(0.004, description="solref time constant")
    contact_dampratio: real(0.0, 100.0, low_open=True) = Field(1.0, description="solref damping ratio")
    friction_coefficient: real(0.0, 10.0, low_open=True) = Field(1.0, description="friction of the feet on the floor")
    wbc_friction_coefficient: real(0.0, 10.0, low_open=True) = Field(
        0.7, description="friction of the whole-body QP's pyramids (below the floor's: a margin)")
    settle_s: real(0.0, 10.0, unit="s") = Field(0.5, description="standing under the WBC before time 0")
    touch_height_m: real(0.0, 0.05, low_open=True, unit="m") = Field(
        0.002, description="a contact point this close to the floor touches")
    foot_damping_radps: real(0.0, 1000.0, unit="1/s") = Field(20.0, description="held foot: v decays at this rate")
    min_point_force_N: real(0.0, 1000.0, unit="N") = Field(
        4.0, description="standing: the least normal force at each touching point of a held foot (every pyramid "
        "coefficient >= this / 4), so a foot that unloads stays pressed at every corner instead of rocking on the "
        "soft contact; 0: none. Not applied on a walk or a step, where a foot unloads before it lifts")
    cop_weight: real(0.0, 1e9, unit="1/m^2") = Field(1e4, description="CoP task weight")
    com_weight: real(0.0, 1e9, unit="s^4/m^2") = Field(10.0, description="CoM horizontal force task weight")
    height_weight: real(0.0, 1e9, unit="s^4/m^2") = Field(100.0, description="CoM height task weight")
    height_gains: pair(0.0, 1e6, unit="1/s^2, 1/s", meaning="[kp, kd]") = Field((100.0, 20.0), description="CoM height PD")
    orientation_weight: real(0.0, 1e9, unit="s^4/rad^2") = Field(10.0, description="pelvis and torso orientation weight")
    orientation_gains: pair(0.0, 1e6, unit="1/s^2, 1/s", meaning="[kp, kd]") = Field(
        (100.0, 20.0), description="pelvis and torso orientation PD")
    posture_weight_legs: real(0.0, 1e9, unit="s^4/rad^2") = Field(0.1, description="posture weight of the leg joints")
    posture_weight_upper: real(0.0, 1e9, unit="s^4/rad^2") = Field(1.0, description="posture weight of waist and arms")
    posture_gains: pair(0.0, 1e6, unit="1/s^2, 1/s", meaning="[kp, kd]") = Field((100.0, 20.0), description="posture PD")
    regularisation_qdd: real(0.0, 1e3, low_open=True) = Field(1e-4, description="weight on joint accelerations")
    regularisation_force: real(0.0, 1e3, low_open=True) = Field(1e-5, description="weight on the pyramid coefficients")
    # walking (reference.kind = 'walk' / 'walk_turn' on reference.feet = 'humanoid'; docs/humanoid.md, "Walking")
    step_height_m: real(0.0, 0.2, low_open=True, unit="m") = Field(
        0.04, description="walk: the swing foot's highest lift above the floor (mid-swing)")
    noslip_iterations: integer(0, 100) = Field(
        0, description="MuJoCo's no-slip solver passes (0: off; soft friction then creeps ~1 mm per stance)")
    swing_weight: real(0.0, 1e9, unit="s^4/m^2") = Field(1e3, description="walk: swing-foot task weight")
    swing_gains: pair(0.0, 1e6, unit="1/s^2, 1/s", meaning="[kp, kd]") = Field(
        (400.0, 40.0), description="walk: swing-foot PD around its reference")
    # -- a user's own robot: its soles and its standing posture (issue 19, section 2) --
    sole_points_m: foot_points(-2.0, 2.0, unit="m") = Field(
        (), description="[left, right] sole contact points [[x, y, z], ...] in each foot link's frame, the same count "
                        "on both (empty: the bottoms of the feet's collision spheres)")
    joint_angles_rad: number_table(-6.3, 6.3, unit="rad") = Field(
        {}, description="standing angles of named hinge joints {name = angle}; they override the solved posture "
                        "(names: the robot's hinges)")

    @model_validator(mode="after")
    def _soles(self) -> "HumanoidSettings":
        pts = self.sole_points_m
        if not pts:
            return self
        listed = [[list(p) for p in foot] for foot in pts]
        if len(pts) != 2:
            raise ConfigError("humanoid.sole_points_m", listed, f"[left, right]: two feet (got {len(pts)})")
        if len(pts[0]) != len(pts[1]) or len(pts[0]) < 3:
            raise ConfigError("humanoid.sole_points_m", listed, "at least 3 points per foot, the same count on both "
                              f"(got {len(pts[0])} and {len(pts[1])})")
        for side, foot in zip(("left", "right"), pts):
            xy = [(p[0] - foot[0][0], p[1] - foot[0][1]) for p in foot]
            area2 = max(abs(a[0] * b[1] - a[1] * b[0]) for a in xy for b in xy)
            if area2 < 1e-8:  # every pair of offsets (nearly) parallel: no sole area to hold a CoP
                raise ConfigError("humanoid.sole_points_m", listed,
                                  f"points that span an area on the {side} foot (these lie on one line)")
        return self

    @model_validator(mode="after")
    def _contact(self) -> "HumanoidSettings":
        if self.contact_timeconst_s < 2.0 * self.timestep_s:
            raise ConfigError("humanoid.contact_timeconst_s", self.contact_timeconst_s,
                              f"at least 2 timestep_s = {2 * self.timestep_s:g} s (MuJoCo clamps it there)")
        return self


class SteppingSettings(Settings):
    """``[stepping]``: push recovery by stepping on the LIPM engine (docs/formulation.md, section 16) and on the
    humanoid's own feet (docs/humanoid.md, "Stepping", whose step policy the last three keys set).

    The defaults are the NAO's (paper Table I, ``Zc = 0.32 m``): a step of
    0.6 ``Zc``, landings 0.09-0.19 m to the side (the NAO sole is 0.088 m wide)
    and a swing of 0.2 s (the G1's 0.3 s scaled by the pendulum's time
    constant, ``1 / w``).
    """

    section: ClassVar[str] = "stepping"

    enabled: Flag = Field(
        False, description="the controller may step (oracle_step, mpc, mpc_ude; a single sole on the LIPM engine, or "
                           "the [humanoid] robot's two feet with reference.feet = 'humanoid')")
    max_step_length_m: real(0.0, 2.0, low_open=True, unit="m") = Field(
        0.19, description="largest forward or backward ankle displacement of a step (at most plant.com_height_m)")
    min_step_width_m: real(0.0, 2.0, unit="m") = Field(
        0.09, description="smallest lateral distance from the stance ankle to the landed one (the legs never cross)")
    max_step_width_m: real(0.0, 2.0, low_open=True, unit="m") = Field(
        0.19, description="largest lateral distance from the stance ankle to the landed one")
    min_swing_time_s: real(0.05, 2.0, unit="s") = Field(0.2, description="shortest lift-off to touchdown")
    max_steps: integer(1, 2) = Field(1, description="steps a run may take")
    first_swing_foot: choice(("left", "right")) = Field(
        "right", description="the foot that takes the first step (the other stands on the support polygon)")
    # how mpc / mpc_ude use the disturbance estimate in a step (docs/humanoid.md, "Stepping"); the defaults are the
    # LIPM engine's rule: the estimate everywhere, the landing free until LANDING_COMMIT_S before touchdown
    trigger_estimate_weight: real(0.0, 1.0) = Field(
        1.0, description="share of the estimate's capture-point offset dhat / w2 in the step trigger (1: the "
                         "estimate held as if it lasted; 0: the measured DCM; 0.5: an estimate lasting ln 2 / w)")
    estimate_in_landing: Flag = Field(
        True, description="the stepping QP (the swing's CoP and the landing) and the hold of a capture point the feet "
                          "no longer bring to the reference read the estimate (false: the measured DCM; the trigger "
                          "and the ankle-only MPC still read it)")
    landing_freeze_fraction: real(0.0, 1.0, low_open=True) = Field(
        1.0, description="share of the swing after which the landing is fixed and the stepping QP plans the CoPs for "
                         "it (1: fixed only in the swing's last 8 ms, LANDING_COMMIT_S)")

    @model_validator(mode="after")
    def _region(self) -> "SteppingSettings":
        if self.max_step_width_m < self.min_step_width_m:
            raise ConfigError("stepping.max_step_width_m", self.max_step_width_m,
                              f"at least min_step_width_m = {self.min_step_width_m:g} m (else the reachable region "
                              "has no point)")
        return self


#: TOML section name -> its settings model, in the order ``--explain`` lists them
SECTIONS: dict[str, type[Settings]] = {
    "plant": PlantSettings,
    "model": ModelErrorSettings,
    "sensor": SensorSettings,
    "simulation": SimulationSettings,
    "reference": ReferenceSettings,
    "disturbance": DisturbanceSettings,
    "support": SupportSettings,
    "controller": ControllerSettings,
    "estimator": EstimatorSettings,
    "mujoco": MujocoSettings,
    "humanoid": HumanoidSettings,
    "stepping": SteppingSettings,
}


def field_spec(model: type[Settings], name: str) -> Spec:
    """The :class:`Spec` attached to field ``name`` of ``model``."""
    info = model.model_fields[name]
    for meta in info.metadata:
        if isinstance(meta, Spec):
            return meta
    raise KeyError(f"{model.__name__}.{name} has no Spec")  # a definition bug: every field is built with one
