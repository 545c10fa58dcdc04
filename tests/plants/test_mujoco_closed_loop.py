"""The MuJoCo engine under the registered controllers: issue 13's cross-validation points 4 and 5.

Runs go through :func:`fri_mpc.simulate` with ``plant.engine = "mujoco"``, so
they exercise the whole wiring (config -> build_plant -> MujocoPlant ->
simulator -> metrics). Runs are short (2.5 s for the pushes, whose falls come
within 0.7 s; 10 s only for the double-support scenario, where a fall comes
after 4.6 s); the module takes about 25 s on this machine.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fri_mpc
from fri_mpc.config import PlantSettings
from fri_mpc.config.settings import MujocoSettings
from fri_mpc.errors import ConfigError
from fri_mpc.model import LIPMParameters
from fri_mpc.support import nao_sole

NAO = LIPMParameters.from_settings(PlantSettings())
TIP_RAD = math.radians(0.5)  # issue 13's rotation threshold
EDGE_M = float(nao_sole("left").vertices_m[:, 0].max())  # the toe, 0.110 m ahead of the ankle
#: constant push the sole can carry from rest (closed form): the bounded DCM needs the mean CoP at
#: d / w2, which must lie on the sole, so d_max = w2 x_edge (3.37 m/s^2, 17.5 N on the NAO)
PUSH_BOUND_MPS2 = NAO.omega2 * EDGE_M


def _push(fraction, controller):
    """A step push ``fraction * PUSH_BOUND_MPS2`` forward at 0.2 s, from rest on the left sole."""
    return fri_mpc.simulate({
        "plant": {"engine": "mujoco"},
        "simulation": {"duration_s": 2.5, "transient_s": 0.0},
        "reference": {"c1_m": [0.0, 0.0], "c2_m": [0.0, 0.0]},
        "disturbance": {"step_mps2": [fraction * PUSH_BOUND_MPS2, 0.0], "step_time_s": 0.2},
        "support": {"kind": "nao_left"},
        "controller": {"name": controller},
    }).metrics


def test_a_push_below_the_capture_bound_is_survived_flat_footed_by_mpc_ude():
    """(4a) 0.8 of the bound: mpc_ude stands, the foot never tilts past 0.5 deg.

    Why 0.8 and not just below 1: the controller learns the push through the UDE (first-order,
    tau = 50 ms). The unestimated part d e^{-t / tau} needs its own weighted-mean CoP
    w int e^{-w s} d e^{-s / tau} / w2 ds = (d / w2) w tau / (1 + w tau) = 0.22 d / w2, so a
    controller acting on the estimate keeps a margin of that size: d (1 + 0.22) / w2 <= edge,
    fraction <= 0.82. (Measured, both engines: survives 0.9, falls at 0.95.)
    """
    m = _push(0.8, "mpc_ude")
    assert m["engine"] == "mujoco"
    assert not m["fell"], m["fall_reason"]
    assert m["support"]["foot_rotation_time_s"] == 0.0
    assert m["support"]["foot_tilt_max_rad"] < TIP_RAD


@pytest.mark.parametrize("controller", fri_mpc.controllers.registry.benchmark_controller_names())
def test_a_push_beyond_the_capture_bound_fells_every_controller(controller):
    """(4b) 1.1 of the bound: no CoP on the sole can hold it, so every controller falls.

    On MuJoCo the foot's own weight lets the body's CoP go m_f (edge - x_f) / m = 1.5 mm past the
    edge before the foot tips (0.1 kg at the sole's centroid x_f = 0.0315 m): 1.4 % of the edge,
    well inside the 10 % beyond the bound. The fall is the tipped foot (> 0.3 rad) or the DCM test.
    """
    m = _push(1.1, controller)
    assert m["fell"]
    assert m["fall_reason"] == "dcm" or m["fall_reason"].startswith("foot tilt")


def _double_support(controller, ankle_height_m):
    return fri_mpc.simulate("benchmarks/scenarios/paper_double_support.toml", {
        "plant.engine": "mujoco", "plant.ankle_height_m": ankle_height_m, "controller.name": controller}).metrics


@pytest.mark.parametrize("ankle_height_m", [0.0, 0.045])
def test_paper_double_support_mpc_ude_keeps_the_foot_flat(ankle_height_m):
    """(5a) mpc_ude in the paper's double-support scenario: stands, tilt under 0.02 rad (issue 13).

    Its ground CoP never leaves the hull (the QP's constraint), so the only tilt is the soft
    contact's under an off-centre load: measured 3.6e-4 rad, both ankle heights.
    """
    m = _double_support("mpc_ude", ankle_height_m)
    assert not m["fell"], m["fall_reason"]
    assert m["support"]["foot_tilt_max_rad"] < 0.02
    assert m["support"]["foot_rotation_time_s"] == 0.0


@pytest.mark.parametrize("ankle_height_m", [0.0, 0.045])
def test_paper_double_support_sfc_tips_the_foot(ankle_height_m):
    """(5b) the plain SFC demands a CoP beyond the hull: the foot tips past 0.5 deg (and falls: tilt > 0.3 rad).

    Its demanded CoP leaves the hull by about 15 mm (the same scenario on the LIPM engine); a
    foot cannot carry it, so the rotation time is positive whatever the ankle height.
    """
    m = _double_support("sfc", ankle_height_m)
    assert m["support"]["foot_rotation_time_s"] > 0.0 or m["fell"]
    assert m["support"]["cop_outside_max_m"] > 1e-3


def test_walks_and_unknown_settings_are_refused_before_running():
    with pytest.raises(ConfigError) as e:
        fri_mpc.simulate("walk", {"plant.engine": "mujoco"})
    assert e.value.name == "plant.engine" and "\n" not in str(e.value)
    with pytest.raises(ConfigError) as e:  # 1.1 ms is not a whole number of 0.25 ms physics steps
        fri_mpc.simulate({"plant": {"engine": "mujoco"}, "simulation": {"control_period_s": 0.0011,
                                                                         "plant_step_s": 0.0001, "duration_s": 0.1,
                                                                         "transient_s": 0.0}})
    assert e.value.name == "mujoco.timestep_s"
    with pytest.raises(ConfigError) as e:
        fri_mpc.simulate({"plant": {"engine": "mujoco", "ankle_height_m": 0.32}})
    assert e.value.name == "plant.ankle_height_m"
    assert MujocoSettings().friction_coefficient > 0  # zero friction is refused by the settings (test_mujoco_plant)


def test_a_tilt_fall_names_the_tilt_the_log_holds():
    """The tilt fall test and the log read one quantity at one sample: the fall's tilt is the logged maximum.

    ``configs/push.toml`` on MuJoCo: sfc_ude tips the double-support foot over after the 20 N push at 2 s.
    The fall is declared at the first sample whose logged foot tilt exceeds 0.3 rad, so the log's last
    row holds that tilt, every earlier row is at most 0.3 rad, and metrics.json's ``foot_tilt_max_rad``
    is that same number (it is the maximum of the logged column).
    """
    res = fri_mpc.simulate("push", {"plant.engine": "mujoco", "simulation.duration_s": 2.5})
    tilt = res.log["foot_tilt_rad"]
    reason = res.metrics["fall_reason"]
    assert res.fell and reason.startswith("foot tilt "), reason
    assert tilt[-1] > 0.3 and np.all(tilt[:-1] <= 0.3)
    assert abs(res.metrics["support"]["foot_tilt_max_rad"] - tilt[-1]) <= 1e-12
    assert reason == f"foot tilt {tilt[-1]:.4g} rad > 0.3 rad"
    assert res.metrics["fall_time_s"] == pytest.approx(res.log["time_s"][-1], abs=1e-12)
