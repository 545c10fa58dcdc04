"""Configuration: typed settings per section, TOML files, packaged names, ``--set`` overrides."""

from .loader import Config, load_config, parse_override, read_toml, resolve_config, to_toml, validate
from .schema import SCHEMA, Key, explain
from .settings import (
    SECTIONS,
    ControllerSettings,
    DisturbanceSettings,
    EstimatorSettings,
    HorizonSettings,
    HumanoidSettings,
    ModelErrorSettings,
    MPCSettings,
    MujocoSettings,
    PlantSettings,
    PreviewSettings,
    ReferenceSettings,
    SensorSettings,
    Settings,
    SFCSettings,
    SimulationSettings,
    SteppingSettings,
    SupportSettings,
)

__all__ = [
    "Config", "ControllerSettings", "DisturbanceSettings", "EstimatorSettings", "HorizonSettings", "HumanoidSettings",
    "Key", "MPCSettings", "ModelErrorSettings", "MujocoSettings", "PlantSettings", "PreviewSettings",
    "ReferenceSettings", "SCHEMA", "SECTIONS", "SFCSettings", "SensorSettings", "Settings", "SimulationSettings",
    "SteppingSettings", "SupportSettings", "explain",
    "load_config", "parse_override", "read_toml", "resolve_config", "to_toml", "validate",
]
