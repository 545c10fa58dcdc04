"""Scenario inputs: model mismatch, pushes, sensor noise and delay, reproducibility."""

from __future__ import annotations

import numpy as np
import pytest
from sim_helpers import simulate

from fri_mpc.config import PlantSettings
from fri_mpc.controllers import Controller, ControllerContext
from fri_mpc.model import LIPMParameters
from fri_mpc.reference import PaperReference
from fri_mpc.support import SupportSchedule, nao_sole

NAO = LIPMParameters.from_settings(PlantSettings())


def _fri_rms(metrics):
    return max(metrics["axes"][a]["fri_error_rms_m"] for a in "xy")


@pytest.mark.parametrize("error", [-0.2, 0.2])
def test_ude_absorbs_a_mass_mismatch(run_config, paper_runs, error):
    """+/-20 % mass in the controller's model: sfc_ude stays within 2x of its nominal FRI error."""
    _, _, m = run_config("paper.toml", f"model.mass_error_fraction={error}")
    assert _fri_rms(m) <= 2.0 * _fri_rms(paper_runs["sfc_ude"][1])


def test_sfc_degrades_with_an_underestimated_mass(run_config, paper_runs):
    """-20 % mass: plain sfc under-cancels w2 x and under-drives its PD; its FRI error grows (from the runs)."""
    _, _, m = run_config("paper.toml", "controller.name=sfc", "model.mass_error_fraction=-0.2")
    assert _fri_rms(m) > 1.15 * _fri_rms(paper_runs["sfc"][1])


def test_seeded_runs_are_identical_and_seeds_matter(run_config):
    """Same config, same seeds: identical logs bit for bit; another noise seed: a different run."""
    args = ("simulation.duration_s=1.0", "disturbance.random_push_count=3", "sensor.noise_com_m=1e-4")
    _, log1, m1 = run_config("paper.toml", *args)
    _, log2, m2 = run_config("paper.toml", *args)
    _, log3, _ = run_config("paper.toml", *args, "sensor.seed=1")
    for name in ("com_m", "disturbance_estimate_mps2", "torque_demanded_Nm"):
        np.testing.assert_array_equal(log1[name], log2[name])
    strip = lambda m: {k: v for k, v in m.items() if k != "controller_step_us"}  # noqa: E731
    assert strip(m1) == strip(m2)
    assert not np.array_equal(log1["com_m"], log3["com_m"])


def test_sensor_noise_shows_in_the_estimate(run_config, paper_runs):
    """Velocity noise sigma = 1 mm/s reaches dhat as (1 - a) / T * sigma * sqrt(2 / (1 + a)), a = e^{-T/tau}.

    dhat[k+1] = a dhat[k] + (1 - a) (v[k+1] - v[k]) / T + ...: the noise part is
    (1 - a) / T * (n[k+1] - (1 - a) sum_j a^(j-1) n[k+1-j]), of variance
    sigma^2 (1 + (1 - a) / (1 + a)); about 0.0199 m/s^2 here, mostly white.
    """
    _, _, m = run_config("paper.toml", "sensor.noise_com_velocity_mps=1e-3")
    clean = paper_runs["sfc_ude"][1]["axes"]["x"]["ude_noise_rms_mps2"]
    noisy = m["axes"]["x"]["ude_noise_rms_mps2"]
    a = np.exp(-1e-3 / 0.05)
    expected = (1 - a) / 1e-3 * 1e-3 * np.sqrt(2 / (1 + a))
    assert noisy > 10 * clean
    assert noisy == pytest.approx(expected, rel=0.1)


class _Recorder(Controller):
    def __init__(self, ctx):
        super().__init__(ctx)
        self.seen = []

    def _reset(self, m):
        self.seen = []

    def _control(self, m, dhat):
        self.seen.append(m.com_m[0])
        return np.zeros(2)


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_measurement_delay_in_control_periods(delay):
    """With delay k the controller at step n sees the true state of step n - k (the initial state before that)."""
    ctx = ControllerContext(NAO, PaperReference(NAO), SupportSchedule(nao_sole()), 1e-3, None, None)
    ctrl = _Recorder(ctx)
    log = simulate(ctrl, duration_s=0.02, initial_com_m=(0.01, 0.0), delay_steps=delay)
    true_x = log["com_m"][:, 0]
    expected = np.concatenate([np.full(delay, true_x[0]), true_x[: len(true_x) - delay]])
    np.testing.assert_array_equal(ctrl.seen, expected)


def test_push_bound_closed_form():
    """a_max = w2 edge / (1 - e^{-w D}): 0.1 m lateral edge, 0.1 s push -> 37.4 N on NAO."""
    from fri_mpc.bench.capability import push_bound_N

    w2 = 9.81 / 0.32
    expected = 5.18 * w2 * 0.1 / (1 - np.exp(-np.sqrt(w2) * 0.1))
    assert push_bound_N(NAO, 0.1, 0.1) == pytest.approx(expected, rel=1e-12)
    assert 37.0 < expected < 38.0
    # a very long push tends to the constant-disturbance limit m w2 edge
    assert push_bound_N(NAO, 0.1, 100.0) == pytest.approx(5.18 * w2 * 0.1, rel=1e-9)


@pytest.mark.parametrize("controller", ["sfc", "sfc_ude", "preview", "preview_ude", "mpc", "mpc_ude"])
def test_push_beyond_the_capture_bound_fells_every_controller(run_config, controller):
    """A lateral push 1.3x the closed-form bound (double support, rigid feet) makes every realisable controller fall.

    The bound assumes the push is not seen coming. ``oracle_dcm`` knows d(t) for the whole run and leans into
    the push before it starts, which can beat that bound, so it is not among the controllers here.
    """
    from fri_mpc.bench.capability import push_bound_N

    force = 1.3 * push_bound_N(NAO, 0.100, 0.1)  # the hull's +y edge is 0.100 m from the CoM
    _, _, m = run_config(
        "push.toml", f"controller.name={controller}", "plant.contact=rigid_foot", "disturbance.random_push_count=0",
        f"disturbance.push_force_N={force}", "disturbance.push_duration_s=0.1", "disturbance.push_start_s=1.0",
        "simulation.duration_s=4.0", "disturbance.sine_amplitude_mps2=[0.0, 0.0]",
    )
    assert m["fell"] and m["fall_time_s"] > 1.0


def test_estimate_beyond_its_bound_is_clipped_and_counted(run_config):
    """estimator.estimate_bound_mps2 = 1: |dhat| never exceeds 1 m/s^2 and the clipped steps are counted."""
    _, log, m = run_config("paper.toml", "estimator.estimate_bound_mps2=1.0", "simulation.duration_s=3.0")
    dhat = log["disturbance_estimate_mps2"]
    assert np.max(np.abs(dhat)) <= 1.0
    # d = 2 sin t exceeds 1 for t in (pi/6, 5 pi/6) on x: about 2.1 s of 3 s on one axis or the other
    assert m["faults"]["estimate_clipped_steps"] > 1000
