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

The public API is exactly what this module exports (``__all__``, the list
the README's "The Python API" section gives; a test keeps the two equal):
:func:`simulate` and what it returns (:class:`SimulationResult`,
:class:`SignalTable`); :func:`load_config`, :func:`validate`,
:func:`explain`, :func:`config_names`, :class:`Config` and one settings type
per section; the controller registry (:func:`controller_names`,
:func:`make_controller`, :func:`register`) and what a controller is written
against (:class:`Controller`, :class:`ControllerContext`,
:class:`Measurement`, :class:`LIPMParameters`); the :class:`Plant` protocol
and its records; the errors; ``__version__``. Everything else (the run
builder :mod:`fri_mpc.build`, the registry's entries, the MPC's blocks) is
reachable through its module and may change between versions. See the README
for a worked example.
"""

from .api import SignalTable, SimulationResult, simulate
from .config import (
    Config,
    ControllerSettings,
    DisturbanceSettings,
    EstimatorSettings,
    HumanoidSettings,
    ModelErrorSettings,
    MPCSettings,
    MujocoSettings,
    PlantSettings,
    PreviewSettings,
    ReferenceSettings,
    SensorSettings,
    SFCSettings,
    SimulationSettings,
    SteppingSettings,
    SupportSettings,
    explain,
    load_config,
    validate,
)
from .controllers import Controller, ControllerContext, Measurement, controller_names, make_controller, register
from .errors import ConfigError, FriMpcError, ParameterError
from .model import LIPMParameters
from .plants import Plant, PlantState, PlantStep, plant_names, register_plant
from .resources import config_names
from .version import package_version

#: the version in ``pyproject.toml`` (:mod:`fri_mpc.version`; ``"unknown"`` when no copy of it is found)
__version__ = package_version()

__all__ = [
    "Config", "ConfigError", "Controller", "ControllerContext", "ControllerSettings", "DisturbanceSettings",
    "EstimatorSettings", "FriMpcError", "HumanoidSettings", "LIPMParameters", "MPCSettings", "Measurement", "ModelErrorSettings",
    "MujocoSettings", "ParameterError", "Plant", "PlantSettings", "PlantState", "PlantStep", "PreviewSettings",
    "ReferenceSettings", "SFCSettings", "SensorSettings", "SignalTable", "SimulationResult", "SimulationSettings",
    "SteppingSettings", "SupportSettings", "__version__", "config_names", "controller_names", "explain", "load_config", "make_controller",
    "plant_names", "register", "register_plant", "simulate", "validate",
]
