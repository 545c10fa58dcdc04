"""Shared humanoid fixtures: the G1 built once per session, and a DCM-law driver for plants."""

from __future__ import annotations

import numpy as np
import pytest

from fri_mpc.config.settings import HumanoidSettings

DCM_GAIN = 3.0  # [1/s]: the DCM's error decays at this rate under the driver's law


@pytest.fixture(scope="session")
def g1():
    """The G1 as the default [humanoid] settings build it (no payload)."""
    from fri_mpc.plants.humanoid import robot_from_settings

    return robot_from_settings(HumanoidSettings())


def dcm_drive(plant, steps: int, each=None):
    """Drive ``plant`` with the DCM law ``p = xi + k/w (xi - xi0)`` for ``steps`` periods; return the steps' outputs.

    A stand-in for the project's controllers, as the prototype used: it keeps
    these tests about the plant and its whole-body controller.
    """
    plant.reset(plant.posture.com_m[:2], np.zeros(2))
    p = plant.params
    w = p.omega
    x0 = plant.state().com_m.copy()
    outs = []
    for k in range(steps):
        s = plant.state()
        xi = s.com_m + s.com_velocity_mps / w
        out = plant.advance(k * plant.control_period_s, -p.weight_N * (xi + DCM_GAIN / w * (xi - x0)))
        outs.append(out)
        if each is not None:
            each(k, out)
        if plant.fall_reason() is not None:
            break
    return outs
