"""The plant registry (:mod:`fri_mpc.plants.registry`) and the Plant protocol every engine implements."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest
from pydantic import Field

import fri_mpc
from fri_mpc.build import build_run
from fri_mpc.config import Settings, load_config
from fri_mpc.config.settings import real
from fri_mpc.errors import ConfigError, ParameterError
from fri_mpc.plants import Plant, PlantContext, plant_entry, plant_names, register_plant
from fri_mpc.plants.lipm import LIPMPlant
from fri_mpc.plants.registry import PLANTS

SHORT = {"simulation.duration_s": 0.2, "simulation.transient_s": 0.0}


class ProbeSettings(Settings):
    section: ClassVar[str] = "probe"

    gain: real(0.0, 10.0) = Field(1.0, description="test key")


@pytest.fixture
def probe():
    """Registers a plant ``probe`` (the LIPM, recording the context its factory got); unregisters it after."""
    seen = []

    def factory(ctx: PlantContext):
        seen.append(ctx)
        return LIPMPlant.from_context(ctx)

    register_plant("probe", ProbeSettings, factory, summary="test plant")
    yield seen
    PLANTS.pop("probe", None)


def test_engine_choices_are_the_registry_names(probe):
    """``plant.engine`` accepts exactly the registry's names; a refusal lists them."""
    assert {"lipm", "mujoco", "probe"} <= set(plant_names())
    assert load_config({"plant": {"engine": "probe"}}).plant.engine == "probe"
    with pytest.raises(ConfigError) as e:
        load_config({"plant": {"engine": "nosuch"}})
    assert e.value.name == "plant.engine" and "'probe'" in str(e.value) and "'mujoco'" in str(e.value)


def test_a_registered_plants_section_reaches_its_factory(probe):
    """The section of a user plant is validated like a built-in one and handed to the factory."""
    res = fri_mpc.simulate({"plant": {"engine": "probe"}, "probe": {"gain": 2.5}}, SHORT)
    (ctx,) = probe
    assert isinstance(ctx.settings, ProbeSettings) and ctx.settings.gain == 2.5
    assert ctx.control_period_s == res.config.simulation.control_period_s and ctx.plant is res.config.plant
    assert res.config["probe"].gain == 2.5 and res.config.as_dict()["probe"] == {"gain": 2.5}
    assert res.metrics["engine"] == "lipm"  # the probe builds a LIPMPlant, whose engine says so
    with pytest.raises(ConfigError) as e:
        load_config({"plant": {"engine": "probe"}, "probe": {"gain": -1.0}})
    assert e.value.name == "probe.gain"
    # the engine's section with its defaults when the file has none; no section of a plant not asked for
    assert load_config({"plant": {"engine": "probe"}})["probe"].gain == 1.0
    with pytest.raises(KeyError):
        load_config({})["probe"]


def test_an_unregistered_section_is_refused():
    """A section no built-in and no registered plant owns is refused, naming the sections there are."""
    with pytest.raises(ConfigError) as e:
        load_config({"probe": {"gain": 1.0}})
    assert e.value.name == "probe" and "[mujoco]" in str(e.value)


def test_a_walk_on_a_plant_that_cannot_walk_is_refused_before_it_is_built():
    """The registry check: one line ending in 'cannot walk', and the factory is never called."""
    calls = []
    register_plant("stiff", None, lambda ctx: calls.append(ctx), can_walk=False,
                   cannot_walk_reason="it has no legs")
    try:
        with pytest.raises(ConfigError) as e:
            fri_mpc.simulate("walk", {"plant.engine": "stiff"})
    finally:
        PLANTS.pop("stiff", None)
    assert str(e.value).startswith("plant.engine = 'stiff': expected 'humanoid' or 'lipm' ")
    assert str(e.value).endswith("it has no legs, so it cannot walk") and "\n" not in str(e.value)
    assert calls == []


def test_mujoco_refuses_a_walk_with_its_reason():
    with pytest.raises(ConfigError) as e:
        fri_mpc.simulate("walk", {"plant.engine": "mujoco"})
    assert str(e.value) == ("plant.engine = 'mujoco': expected 'humanoid' or 'lipm' for a moving support (support.kind = "
                            "'footsteps'): the MuJoCo model has one foot body and no swing legs, so it cannot walk")


@pytest.mark.parametrize("kwargs,key", [
    ({"name": "no name"}, "register_plant.name"),
    ({"factory": 3}, "register_plant.factory"),
    ({"settings_cls": int}, "register_plant.settings_cls"),
    ({"can_walk": False}, "register_plant.cannot_walk_reason"),
])
def test_register_plant_refuses_a_bad_entry(kwargs, key):
    args = {"name": "bad", "settings_cls": None, "factory": LIPMPlant.from_context, **kwargs}
    with pytest.raises(ParameterError) as e:
        register_plant(args.pop("name"), args.pop("settings_cls"), args.pop("factory"), **args)
    assert e.value.name == key
    assert "bad" not in PLANTS


@pytest.mark.parametrize("engine", ["lipm", "mujoco"])
def test_every_builtin_plant_implements_the_whole_protocol(engine):
    """Each hook the simulator calls exists; the declared extra signals are the ones an advance reports."""
    cfg = load_config("paper", {"plant.engine": engine, "support.kind": "nao_double"})
    run = build_run(cfg)
    plant = run.plant
    assert isinstance(plant, Plant) and plant.engine == engine == plant_entry(engine).name
    assert plant.can_walk == plant_entry(engine).can_walk
    plant.reset(np.zeros(2), np.zeros(2))
    step = plant.advance(0.0, np.zeros(2))
    assert set(step.extra) == set(plant.extra_signals)
    for name, width in plant.extra_signals.items():
        assert np.size(step.extra[name]) == width
    assert plant.fall_reason() is None and isinstance(plant.report(), dict)
    assert isinstance(plant.contact_name, str) and plant.contact_name
