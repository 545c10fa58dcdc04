"""The stepping MPC (fri_mpc/mpc/stepping.py): its capture matrices, and pushes that need a step survived."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.mpc.stepping import capture_matrices, solve_step
from fri_mpc.stepping.bounds import koolen_distance_m, pulse_bound_mps2
from fri_mpc.support import SupportPolygon

SCENARIOS = Path(__file__).resolve().parents[2] / "benchmarks" / "scenarios" / "capability"
G1_W = math.sqrt(9.81 / 0.673)


def test_capture_matrices_keep_a_capture_point_under_a_constant_cop():
    """q' = w (q - p): with p = q_0 held, q stays at q_0 (E_k + sum_j M[k, j] = 1), and p = 0 gives q_0 e^{w t}."""
    durations = np.array([0.001, 0.02, 0.02, 0.05])
    E, M = capture_matrices(G1_W, durations)
    np.testing.assert_allclose(E + M.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(E, np.exp(G1_W * np.concatenate([[0.0], np.cumsum(durations)])), rtol=1e-12)


def test_stepping_qp_lands_where_koolen_says_the_capture_point_goes():
    """q_0 = 0.9 d_1 forward: the step lands ahead, within the 0.4 m reach, and the plan ends captured (slack 0)."""
    sole = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03))
    region = SupportPolygon.box((-0.4, 0.4), (-0.4, -0.06))
    q0 = np.array([0.9 * koolen_distance_m(0.12, 0.4, G1_W, 0.3, 1), 0.0])
    plan = solve_step(G1_W, 0.001, 0.3, q0, np.zeros(2), np.zeros(2), sole, sole, region)
    assert plan.status == "optimal" and plan.slack_m <= 1e-6
    assert region.contains(plan.landing_m, tol_m=1e-9) and plan.landing_m[0] > 0.2
    assert sole.contains(plan.cop_m, tol_m=1e-9)


def _pulse(path, fraction, *overrides):
    cfg = load_config(path, ["controller.name=oracle_step"])
    run = build_run(cfg)
    A = pulse_bound_mps2(run.params.omega, koolen_distance_m(0.12, 0.4, run.params.omega, 0.3, 1), 0.1)
    return load_config(path, [f"disturbance.pulse_mps2=[{fraction * A!r}, 0.0]", "disturbance.pulse_start_s=0.0",
                              "disturbance.pulse_duration_s=0.1", "simulation.duration_s=1.5", *overrides])


@pytest.mark.parametrize("controller", ["mpc_ude", "mpc"])
def test_stepping_mpc_survives_a_push_the_ankle_cannot(controller):
    """G1, 0.1 s forward push at 0.85 of the 1-step bound (1.75 x the 0-step one): ankle-only falls, stepping does not.

    The 1-step bound forward is Koolen's d_1 = 0.12 + 0.4 e^{-w 0.3} (docs/formulation.md, section 16).
    """
    path = SCENARIOS / "g1_stepping.toml"
    _, ankle = build_run(_pulse(path, 0.85, f"controller.name={controller}", "stepping.enabled=false")).simulate()
    assert ankle["fell"]
    _, m = build_run(_pulse(path, 0.85, f"controller.name={controller}")).simulate()
    assert not m["fell"] and m["support"]["cop_outside_max_m"] <= 1e-6
    (step,) = m["steps"]["taken"]
    assert step["landing_m"][0] > 0.2 and m["mpc"]["stepping_qp"]["failures"] == 0
