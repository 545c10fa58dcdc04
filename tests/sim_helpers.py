"""A closed loop assembled by hand: a test controller on the exact LIPM plant."""

from __future__ import annotations

from fri_mpc.config import PlantSettings, SensorSettings, SimulationSettings
from fri_mpc.disturbance import Disturbance
from fri_mpc.model import LIPMParameters
from fri_mpc.plants.contact import make_contact
from fri_mpc.plants.lipm import LIPMPlant
from fri_mpc.reference import PaperReference
from fri_mpc.simulation import Simulator
from fri_mpc.support import SupportSchedule, nao_sole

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


