"""Shared set-up of the MPC tests: the paper's model, windows, closed loops."""

from __future__ import annotations

import numpy as np

from fri_mpc.config import MPCSettings, PlantSettings, SensorSettings, SimulationSettings, validate
from fri_mpc.controllers import ControllerContext, make_controller
from fri_mpc.disturbance import Disturbance
from fri_mpc.model import LIPMParameters
from fri_mpc.mpc.polygons import PAD_OFFSET_M, padded_halfplanes, polygon_table
from fri_mpc.mpc.problem import MPCProblem
from fri_mpc.mpc.window import Window
from fri_mpc.plants.lipm import LIPMPlant
from fri_mpc.reference import PaperReference, Reference, ReferenceSample
from fri_mpc.simulation import Simulator
from fri_mpc.support import SupportPolygon, SupportSchedule

MODEL = LIPMParameters.from_settings(PlantSettings())
#: the paper's UDE: first-order filter, tau = 0.05 s (Table I)
ESTIMATOR = {"filter": "first_order", "time_constant_s": [0.05, 0.05]}
#: a problem small enough for fast unit tests
def make_problem(**controller_keys) -> MPCProblem:
    """An MPC problem on the paper's NAO from ``[controller]`` keys; the rest are the settings' defaults."""
    return MPCProblem.from_settings(MODEL, MPCSettings(**controller_keys))


SMALL = make_problem(horizon=30, mpc_period_s=0.02)


def constant_window(problem: MPCProblem, polygon: SupportPolygon, fri_ref=(0.0, 0.0), dcm_ref=(0.0, 0.0)) -> Window:
    """A window with one polygon and constant references."""
    N, R = problem.horizon, problem.max_polygon_edges
    A, b = padded_halfplanes(polygon, R)
    reserve = float(polygon_table(A[None], b[None], problem.cop_reserve_m)[0][0])
    return Window(
        np.tile(np.asarray(fri_ref, float), (N, 1)),
        np.tile(np.asarray(dcm_ref, float), (N, 1)),
        np.broadcast_to(A, (N + 1, R, 2)).copy(),
        np.broadcast_to(b, (N + 1, R)).copy(),
        polygon.vertices_m.tobytes(),
        True,
        polygon,
        np.full(N + 1, reserve),
    )


class StepReference(Reference):
    """FRI (and CoM) reference that steps by ``height_m`` at ``time_s``; zero velocity."""

    def __init__(self, time_s: float, height_m) -> None:
        self.time_s, self.height_m = float(time_s), np.asarray(height_m, float)

    def sample(self, time_s) -> ReferenceSample:
        t = np.asarray(time_s, float)[..., None]
        f = np.where(t >= self.time_s, 1.0, 0.0) * self.height_m
        zero = np.zeros_like(f)
        return ReferenceSample(f, zero, zero, f)


def controller(name: str, polygon: SupportPolygon, reference: Reference | None = None, **settings):
    """A controller on ``polygon``; ``settings`` are ``[controller]`` keys, validated as a config file's are.

    MPC tests must not depend on the machine's speed, so the step deadline is
    1 s unless a test sets it (the deadline itself is tested with a fake clock).
    """
    ref = reference or PaperReference(MODEL)
    settings.setdefault("deadline_s", 1.0)
    cfg = validate({"controller": {"name": name, **settings}, "estimator": ESTIMATOR})
    ctx = ControllerContext(MODEL, ref, SupportSchedule(polygon), 1e-3, cfg.controller, cfg.estimator)
    return make_controller(name, ctx)


def simulate(ctrl, polygon: SupportPolygon, disturbance: Disturbance, duration_s: float, reference: Reference | None = None):
    """Closed loop on the project's simulator (exact ZOH plant, ideal contact)."""
    ref = reference or ctrl.context.reference
    settings = SimulationSettings(duration_s=duration_s, transient_s=0.0)
    support = SupportSchedule(polygon)
    plant = LIPMPlant(MODEL, disturbance, support, settings.control_period_s, settings.plant_step_s)
    return Simulator(plant, MODEL, ctrl, ref, support, disturbance, settings, SensorSettings(), (0.0, 0.0), (0.0, 0.0)).run()


def fri_rms(log, t0_s: float, t1_s: float) -> np.ndarray:
    """RMS of the eq.-(9) FRI error over ``[t0, t1)`` per axis, in [m]."""
    t = log["time_s"]
    sel = (t >= t0_s) & (t < t1_s)
    e = log["fri_eq9_m"][sel] - log["reference_fri_m"][sel]
    return np.sqrt(np.mean(e**2, axis=0))


__all__ = ["ESTIMATOR", "MODEL", "PAD_OFFSET_M", "SMALL", "make_problem", "StepReference", "constant_window", "controller", "fri_rms", "simulate"]
