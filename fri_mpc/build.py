"""From a validated configuration to a ready-to-run simulation.

:func:`build_run` turns a :class:`~fri_mpc.config.Config` into the objects of
the block diagram (reference, disturbance, support, controller, plant,
simulator) and is the last check before anything runs: every
:class:`~fri_mpc.errors.ParameterError` raised while building is re-raised as
a :class:`~fri_mpc.errors.ConfigError` naming the key to change.

Each section's typed settings object goes to the block it configures: a key
passes TOML -> :mod:`fri_mpc.config.settings` (validated) -> this module
(which picks the block) -> the block's constructor, where it acts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .config import SCHEMA, Config
from .controllers import ControllerContext, make_controller
from .controllers.base import Controller
from .controllers.registry import controller_names, registry_entry
from .disturbance import Disturbance, Push, random_pushes
from .errors import ConfigError, ParameterError
from .metrics import compute_metrics
from .model import LIPMParameters
from .plants.base import Plant, PlantContext
from .plants.registry import PlantEntry, plant_entry, plant_names
from .reference import PaperReference, Reference, SampledReference
from .simulation import SimulationLog, Simulator
from .stepping.setup import check_stepping, stepping_support
from .support import SupportPolygon, SupportSchedule, nao_double_support, nao_sole
from .walking import FootstepPlan, WalkingReference, WalkingSchedule
from .walking.feet import walk_on_feet
from .walking.plan import walk_arguments


@dataclass
class Run:
    """Everything one closed-loop run needs, built and checked."""

    config: Config
    params: LIPMParameters
    reference: Reference
    disturbance: Disturbance
    support: SupportSchedule
    controller: Controller
    plant: Plant
    initial_com_m: tuple[float, float]

    @property
    def controller_name(self) -> str:
        return self.config.controller.name

    @property
    def settings(self):
        """The ``[simulation]`` settings of the run."""
        return self.config.simulation

    def simulator(self) -> Simulator:
        c = self.config
        return Simulator(self.plant, self.params, self.controller, self.reference, self.support, self.disturbance,
                         c.simulation, c.sensor, self.initial_com_m, c.plant.initial_com_velocity_mps)

    def simulate(self, progress: Callable[[float], None] | None = None) -> tuple[SimulationLog, dict]:
        """Run the closed loop; return the log and the ``metrics.json`` record."""
        log = self.simulator().run(progress)
        metrics = compute_metrics(log, self.controller_name, self.config.source.rsplit("/", 1)[-1])
        return log, metrics


def build_support(cfg: Config, reference: Reference) -> SupportSchedule:
    """The support schedule: a fixed polygon, or the walk's footsteps."""
    if cfg.support.kind == "footsteps":
        if not isinstance(reference, WalkingReference):
            raise ConfigError("support.kind", "footsteps", "a walking reference (reference.kind = 'walk' or 'walk_turn')")
        return WalkingSchedule(reference.plan)
    if cfg.stepping.enabled:
        return stepping_support(cfg, build_polygon(cfg))
    return SupportSchedule(build_polygon(cfg))


def build_polygon(cfg: Config) -> SupportPolygon:
    s = cfg.support
    origin = tuple(s.origin_m)
    if s.kind in ("unbounded", "footsteps") and any(origin):
        raise ConfigError("support.origin_m", list(origin),
                          f"[0, 0]: support.kind = '{s.kind}' has no sole to place (origin_m moves a NAO sole)")
    if s.kind != "polygon" and s.vertices_m:
        raise ConfigError("support.vertices_m", [list(v) for v in s.vertices_m],
                          f"no vertices unless support.kind = 'polygon' (it is '{s.kind}')")
    if s.kind == "nao_left":
        return nao_sole("left").transformed(origin)
    if s.kind == "nao_right":
        return nao_sole("right").transformed(origin)
    if s.kind == "nao_double":
        return nao_double_support(s.foot_separation_m, origin)
    if s.kind == "unbounded":
        return SupportPolygon.unbounded()
    if not s.vertices_m:
        raise ConfigError("support.vertices_m", [], "at least 3 [x, y] pairs when support.kind = 'polygon'")
    if any(origin):
        raise ConfigError("support.origin_m", list(origin),
                          "[0, 0] with support.kind = 'polygon': its vertices_m are already in world coordinates")
    return SupportPolygon.from_vertices([list(v) for v in s.vertices_m], name="support.vertices_m")


def build_walk(cfg: Config, model: LIPMParameters) -> WalkingReference:
    r = cfg.reference
    args = walk_arguments(r)
    if r.feet == "humanoid":  # the [humanoid] robot's soles, foot spacing and reach, on whichever engine runs it
        from .plants.humanoid import walking_feet  # MuJoCo is loaded only for a humanoid's feet

        return WalkingReference(model, walk_on_feet(walking_feet(cfg["humanoid"]), **args))
    return WalkingReference(model, FootstepPlan.from_settings(r))


def build_reference(cfg: Config, model: LIPMParameters) -> Reference:
    r = cfg.reference
    if r.kind in ("walk", "walk_turn"):
        return build_walk(cfg, model)
    ref = PaperReference(model, tuple(r.c1_m), tuple(r.c2_m), r.switch_time_s)
    reach = ref.max_abs_com_m(cfg.simulation.duration_s)
    if not reach <= r.max_com_m and ref.is_bounded:
        # C2 = -C1: the desired CoM drifts linearly (x ~ C1 e^{w td} w t), so a long run goes far
        raise ConfigError(
            "reference.max_com_m",
            r.max_com_m,
            f"at least the {reach:.3g} m the desired CoM drifts within {cfg.simulation.duration_s} s "
            f"(c1_m = {list(r.c1_m)}, c2_m = -c1_m: a linear drift); raise it, or shorten the run or c1_m",
        )
    if not reach <= r.max_com_m:
        # only C1 + C2 != 0 makes the profile grow like e^{w t}
        raise ConfigError(
            "reference.c2_m",
            list(r.c2_m),
            f"a bounded profile: with c1_m = {list(r.c1_m)} the desired CoM reaches {reach:.3g} m within "
            f"{cfg.simulation.duration_s} s (> reference.max_com_m = {r.max_com_m}); use c2_m = -c1_m",
        )
    return ref


def build_disturbance(cfg: Config, plant: LIPMParameters) -> Disturbance:
    """The disturbance of ``[disturbance]``; forces act on the plant's true mass."""
    d = cfg.disturbance
    pushes = []
    if d.pulse_duration_s > 0 and any(d.pulse_mps2):
        pushes.append(Push(d.pulse_start_s, d.pulse_duration_s, tuple(d.pulse_mps2)))
    if d.push_force_N > 0:
        pushes.append(Push.from_force(d.push_force_N, d.push_direction_rad, d.push_start_s, d.push_duration_s, plant.mass_kg))
    if d.random_push_count > 0:
        lo, hi = d.random_push_force_N
        if hi < lo:
            raise ConfigError("disturbance.random_push_force_N", d.random_push_force_N, "[min, max] with max >= min")
        window = (cfg.simulation.transient_s, cfg.simulation.duration_s)
        pushes += random_pushes(d.random_push_count, (lo, hi), d.random_push_duration_s, window, plant.mass_kg, d.random_push_seed)
    return Disturbance(
        sine_amplitude_mps2=tuple(d.sine_amplitude_mps2),
        sine_frequency_radps=tuple(d.sine_frequency_radps),
        sine_phase_rad=tuple(d.sine_phase_rad),
        constant_mps2=tuple(d.constant_mps2),
        step_mps2=tuple(d.step_mps2),
        step_time_s=d.step_time_s,
        pushes=tuple(pushes),
    )


def build_run(cfg: Config) -> Run:
    """Build every block of the run; refuse with a ConfigError naming the key."""
    try:
        return _build(cfg)
    except ConfigError:
        raise
    except ParameterError as exc:
        name = exc.name if "." in exc.name else _qualify(exc.name)
        raise ConfigError(name, exc.value, exc.expected) from None


def _qualify(name: str) -> str:
    """``mass_kg`` -> ``plant.mass_kg``: the section whose schema has that key."""
    return next((f"{sec}.{name}" for sec, keys in SCHEMA.items() if name in keys), name)


def check_initial_state(cfg: Config, params: LIPMParameters, support: SupportSchedule, com_m: np.ndarray) -> None:
    """Refuse a start the fall test would end at once: the initial DCM beyond the fall distance outside the polygon."""
    poly = support.polygon_at(0.0)
    if not poly.is_bounded:
        return
    xi = com_m + np.asarray(cfg.plant.initial_com_velocity_mps, dtype=float) / params.omega
    out = float(poly.distance_outside(xi))
    if out > cfg.simulation.fall_dcm_distance_m:
        raise ConfigError(
            "plant.initial_com_m", [round(float(v), 6) for v in com_m],
            f"an initial state whose DCM is inside the support polygon (it is {out:.3g} m outside, beyond "
            f"simulation.fall_dcm_distance_m = {cfg.simulation.fall_dcm_distance_m}: the run would end at 0 s)")


def check_plant(cfg: Config) -> PlantEntry:
    """The registry entry of ``plant.engine``; a walk on a plant that cannot walk is refused here, before anything is built."""
    entry = plant_entry(cfg.plant.engine)
    if not entry.can_walk and cfg.support.kind == "footsteps":
        walkers = " or ".join(repr(n) for n in plant_names() if plant_entry(n).can_walk)
        raise ConfigError("plant.engine", entry.name, f"{walkers} for a moving support (support.kind = "
                          f"'{cfg.support.kind}'): {entry.cannot_walk_reason}, so it cannot walk")
    return entry


def build_plant(cfg: Config, entry: PlantEntry, params: LIPMParameters, disturbance: Disturbance,
                support: SupportSchedule) -> Plant:
    """The plant of ``plant.engine``, from its registered factory; its own section (if any) goes with it."""
    sim = cfg.simulation
    own = None
    if entry.settings_cls is not None:
        try:
            own = cfg[entry.section]
        except KeyError:  # a Config made by hand, without the section of a plant registered since: its defaults
            own = entry.settings_cls()
    return entry.factory(PlantContext(params, disturbance, support, sim.control_period_s, cfg.plant, sim, own))


def _build(cfg: Config) -> Run:
    entry = check_plant(cfg)
    check_stepping(cfg, registry_entry(cfg.controller.name).factory,
                   lambda: [n for n in controller_names() if registry_entry(n).factory.can_step])
    p = cfg.plant
    params = LIPMParameters(p.mass_kg, p.com_height_m, p.gravity_mps2, p.ankle_height_m)
    sim = cfg.simulation
    mm = cfg.model
    model = LIPMParameters(  # what the controller believes; the plant may differ (the ankle height is known)
        p.mass_kg * (1.0 + mm.mass_error_fraction),
        p.com_height_m * (1.0 + mm.com_height_error_fraction),
        p.gravity_mps2,
        p.ankle_height_m,
    )
    reference = build_reference(cfg, model)
    start = np.zeros(2)
    if isinstance(reference, WalkingReference):
        start = np.asarray(reference.initial_com_m, dtype=float)
    initial_com = start + np.asarray(p.initial_com_m, dtype=float)
    disturbance = build_disturbance(cfg, params)
    support = build_support(cfg, reference)
    check_initial_state(cfg, params, support, initial_com)
    ctx = ControllerContext(
        model=model,
        reference=SampledReference(reference, sim.control_period_s, sim.n_steps + 1),
        support=support,
        control_period_s=sim.control_period_s,
        settings=cfg.controller,
        estimator=cfg.estimator,
    )
    controller = make_controller(cfg.controller.name, ctx, disturbance=disturbance)
    plant = build_plant(cfg, entry, params, disturbance, support)
    return Run(cfg, params, reference, disturbance, support, controller, plant, tuple(float(v) for v in initial_com))
