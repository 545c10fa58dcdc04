"""The shared problem sequence: one closed loop of our MPC, each step's data recorded for every solver."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fri_mpc.config import MPCSettings, PlantSettings
from fri_mpc.disturbance import Disturbance
from fri_mpc.model import LIPMParameters, discretise
from fri_mpc.mpc.problem import MPCProblem
from fri_mpc.mpc.solver import MPCSolver
from fri_mpc.mpc.window import HorizonWindow, Window
from fri_mpc.reference import PaperReference
from fri_mpc.support import SupportSchedule, nao_double_support, nao_sole

CONTROL_PERIOD_S = 1e-3
SLACK_ZERO_M = 1e-9
SCENARIOS = {
    "double": (nao_double_support, 1.0),
    "sole": (lambda: nao_sole("left"), 1.0),
}


@dataclass
class Step:
    time_s: float
    x0: np.ndarray  # [x, y, xdot, ydot]
    dhat: np.ndarray
    cop_prev: np.ndarray
    window: Window


def _frozen(win: Window) -> Window:
    return Window(np.array(win.fri_ref_m), np.array(win.dcm_ref_m), np.array(win.poly_A), np.array(win.poly_b),
                  win.poly_token, win.uniform, win.current_polygon, np.array(win.reserve_m))


def default_problem(**controller_keys) -> MPCProblem:
    """The controller's problem on the NAO: the [plant] and [controller] defaults, ``controller_keys`` on top."""
    return MPCProblem.from_settings(LIPMParameters.from_settings(PlantSettings()), MPCSettings(**controller_keys))


def make_sequence(scenario: str, steps: int, problem: MPCProblem, start_s: float = 0.5) -> list[Step]:
    """Closed loop of our solver (daqp, no fast path); record each step's data after ``start_s``."""
    model = problem.model
    make_polygon, amplitude = SCENARIOS[scenario]
    window = HorizonWindow(PaperReference(model), SupportSchedule(make_polygon()), model.omega, problem.horizon,
                           problem.period_s, CONTROL_PERIOD_S, problem.max_polygon_edges, problem.cop_reserve_m)
    solver = MPCSolver(problem, "daqp", solver="auto", time_limit_s=0.0, fast_path=False)
    dist = Disturbance.paper(amplitude)
    disc = discretise(model, CONTROL_PERIOD_S, form="cop")
    state = np.zeros((2, 2))
    cop = np.zeros(2)
    out = []
    k0 = int(round(start_s / CONTROL_PERIOD_S))
    for k in range(k0 + steps):
        t = k * CONTROL_PERIOD_S
        x0 = np.r_[state[:, 0], state[:, 1]]
        d = dist.value(t)
        win = window.at(t)
        if k >= k0:
            out.append(Step(t, x0, d.copy(), cop.copy(), _frozen(win)))
        plan = solver.solve(t, x0, d, cop, win)
        if not plan.ok:
            raise RuntimeError(f"our solver failed at t = {t}: {plan.status}")
        cop = plan.cops_m[0].copy()
        state = state @ disc.Ad.T + np.outer(cop, disc.Bcop) + np.outer(d, disc.Ed)
    return out


@dataclass
class Solution:
    cops: np.ndarray  # (N, 2)
    slack: float


def ours(problem: MPCProblem):
    """Our solver on the recorded steps: ``(step(Step) -> Solution, its condensed QP)``."""
    solver = MPCSolver(problem, "daqp", solver="auto", time_limit_s=0.0, fast_path=False)

    def step(s: Step) -> Solution:
        plan = solver.solve(s.time_s, s.x0, s.dhat, s.cop_prev, s.window)
        if not plan.ok:
            raise RuntimeError(plan.status)
        return Solution(plan.cops_m, plan.slack_m)

    return step, solver.qp
