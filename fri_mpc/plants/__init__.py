"""Plants: the physics the controllers act on, behind one protocol (:mod:`.base`), picked by name (:mod:`.registry`)."""

from .base import Plant, PlantContext, PlantState, PlantStep
from .registry import PlantEntry, plant_entry, plant_names, register_plant

__all__ = ["Plant", "PlantContext", "PlantEntry", "PlantState", "PlantStep", "plant_entry", "plant_names",
           "register_plant"]
