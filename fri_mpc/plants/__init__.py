"""Plants: the physics the controllers act on, behind one protocol (:mod:`.base`)."""

from .base import Plant, PlantState, PlantStep

__all__ = ["Plant", "PlantState", "PlantStep"]
