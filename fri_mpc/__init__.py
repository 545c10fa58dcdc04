"""fri-mpc: robust FRI tracking for humanoid balance on the linear inverted pendulum.

The package follows the block diagram of the controller:

- :mod:`fri_mpc.model`: the LIPM, its exact discretisation, the three "FRI"
  quantities and the DCM;
- :mod:`fri_mpc.reference`: desired CoM motion and FRI (paper eq. (10)), and
  :mod:`fri_mpc.walking` for footstep plans;
- :mod:`fri_mpc.disturbance`: external pushes and sinusoids;
- :mod:`fri_mpc.support`: support polygons (where the CoP may act);
- :mod:`fri_mpc.controllers`: SFC, SFC + UDE, MPC, preview control behind one
  interface, picked by name from a registry; the estimator itself is the
  standalone ``ude`` package, and :mod:`fri_mpc.mpc` holds the MPC's problem,
  QP and solver backends;
- :mod:`fri_mpc.plants`: the physics the controllers act on (the exact LIPM
  with its contact models);
- :mod:`fri_mpc.simulation`, :mod:`fri_mpc.sensing`, :mod:`fri_mpc.falls`
  and :mod:`fri_mpc.metrics`: the closed loop and what is measured of it;
- :mod:`fri_mpc.config` (typed settings, TOML, packaged configurations),
  :mod:`fri_mpc.build` and :mod:`fri_mpc.cli`: from a configuration to a run,
  and the ``fri-mpc`` command; :mod:`fri_mpc.bench`: the benchmark suite.

The public API is what this module exports: :func:`simulate` and its
:class:`SimulationResult`, :func:`load_config` and the settings types, the
controller registry and :class:`Controller` base, and the :class:`Plant`
protocol. See the README for a worked example.
"""

__version__ = "0.2.0"

from .api import SignalTable, SimulationResult, simulate
from .build import Run, build_run
from .config import (
    Config,
    ControllerSettings,
    DisturbanceSettings,
    EstimatorSettings,
    ModelErrorSettings,
    MPCSettings,
    PlantSettings,
    PreviewSettings,
    ReferenceSettings,
    SensorSettings,
    SFCSettings,
    SimulationSettings,
    SupportSettings,
    explain,
    load_config,
    validate,
)
from .controllers import (
    Controller,
    ControllerContext,
    Measurement,
    controller_names,
    make_controller,
    register,
    registry_entry,
)
from .errors import ConfigError, FriMpcError, ParameterError
from .model import LIPMParameters
from .plants import Plant, PlantState, PlantStep, plant_names, register_plant
from .resources import config_names

__all__ = [
    "Config", "ConfigError", "Controller", "ControllerContext", "ControllerSettings", "DisturbanceSettings",
    "EstimatorSettings", "FriMpcError", "LIPMParameters", "MPCSettings", "Measurement", "ModelErrorSettings",
    "ParameterError", "Plant", "PlantSettings", "PlantState", "PlantStep", "PreviewSettings", "ReferenceSettings",
    "Run", "SFCSettings", "SensorSettings", "SignalTable", "SimulationResult", "SimulationSettings", "SupportSettings",
    "__version__", "build_run", "config_names", "controller_names", "explain", "load_config", "make_controller",
    "register", "registry_entry", "simulate", "validate",
    "plant_names", "register_plant",
]
