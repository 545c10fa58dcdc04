"""A closed loop assembled by hand: a test controller on the exact LIPM plant."""

from __future__ import annotations

import numpy as np

from fri_mpc.config import PlantSettings, ReferenceSettings, SensorSettings, SimulationSettings
from fri_mpc.controllers import Controller
from fri_mpc.disturbance import Disturbance
from fri_mpc.errors import ParameterError
from fri_mpc.model import LIPMParameters
from fri_mpc.plants.contact import make_contact
from fri_mpc.plants.lipm import LIPMPlant
from fri_mpc.reference import PaperReference
from fri_mpc.simulation import Simulator
from fri_mpc.support import SupportSchedule, nao_sole
from fri_mpc.walking import FootstepPlan
from fri_mpc.walking.plan import walk_arguments

NAO = LIPMParameters.from_settings(PlantSettings())


def simulate(ctrl, *, duration_s, support=None, disturbance=None, contact="ideal", initial_com_m=(0.0, 0.0),
             delay_steps=0, transient_s=0.0):
    """One closed loop of ``ctrl`` on the exact LIPM plant (what build_run assembles from a config)."""
    support = support or SupportSchedule(nao_sole())
    disturbance = disturbance or Disturbance()
    st = SimulationSettings(duration_s=duration_s, transient_s=transient_s)
    plant = LIPMPlant(NAO, disturbance, support, st.control_period_s, st.plant_step_s, make_contact(contact))
    return Simulator(plant, NAO, ctrl, PaperReference(NAO), support, disturbance, st,
                     SensorSettings(delay_steps=delay_steps), initial_com_m, (0.0, 0.0)).run()


class ConstantTorque(Controller):
    """Test controller: a fixed torque, optionally NaN every k-th step, or raising every k-th step."""

    def __init__(self, ctx, torque, nan_every=0, raise_every=0):
        super().__init__(ctx)
        self.torque = np.asarray(torque, float)
        self.nan_every = nan_every
        self.raise_every = raise_every
        self.k = 0

    def _reset(self, m):
        self.k = 0

    def _control(self, m, dhat):
        self.k += 1
        if self.raise_every and self.k % self.raise_every == 0:
            raise ParameterError("test", self.k, "a step that does not fail")
        if self.nan_every and self.k % self.nan_every == 0:
            return np.full(2, np.nan)
        return self.torque


def nao_walk(kind: str = "walk", **overrides) -> FootstepPlan:
    """The NAO walk of the [reference] defaults (``kind`` "walk" or "walk_turn"), with generator arguments
    overridden (unvalidated by the settings, so the plan's own refusals are reached)."""
    return FootstepPlan.turning(**{**walk_arguments(ReferenceSettings(kind=kind)), **overrides})
