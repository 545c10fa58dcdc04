"""The paper's disturbance in double support: MPC against the paper's SFC (numbers from runs)."""

from __future__ import annotations

import pytest

from fri_mpc.bench.capability import push_bound_N
from fri_mpc.config import PlantSettings
from fri_mpc.model import LIPMParameters


@pytest.fixture(scope="module")
def double_support(run_config):
    """configs/paper_mpc_double_support.toml with mpc_ude and with sfc_ude (10 s each)."""
    return {name: run_config("paper_mpc_double_support.toml", f"controller.name={name}")[2] for name in ("mpc_ude", "sfc_ude")}


def test_mpc_ude_keeps_the_cop_inside_and_stands(double_support):
    """mpc_ude: the demanded CoP never leaves the hull (<= 1e-6 m) and the robot does not fall."""
    m = double_support["mpc_ude"]
    assert m["support"]["cop_outside_max_m"] <= 1e-6 and not m["fell"]
    assert m["mpc"]["fallback_steps"] == 0


def test_sfc_demands_a_cop_outside_the_same_hull(double_support):
    """sfc_ude never looks at the feet: d_x / w2 = 6.5 cm pushes its CoP beyond the 4.7 cm heel."""
    m = double_support["sfc_ude"]
    assert m["support"]["cop_outside_max_m"] > 5e-3 and m["support"]["cop_outside_fraction"] > 0.05


def test_push_well_inside_the_bound_is_survived_flat_footed(run_config):
    """A lateral push at half the closed-form bound: mpc_ude survives with the demanded CoP on the hull."""
    force = 0.5 * push_bound_N(LIPMParameters.from_settings(PlantSettings()), 0.100, 0.1)
    _, _, m = run_config(
        "push.toml", "controller.name=mpc_ude", "plant.contact=rigid_foot", "disturbance.random_push_count=0",
        f"disturbance.push_force_N={force}", "disturbance.push_duration_s=0.1", "disturbance.push_start_s=1.0",
        "simulation.duration_s=4.0",
    )
    assert not m["fell"] and m["support"]["cop_outside_max_m"] <= 1e-6
