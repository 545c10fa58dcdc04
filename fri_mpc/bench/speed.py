"""MPC step time per backend, per horizon, and memory over a long run.

Not a test: timings depend on the machine. :func:`speed_tables` returns the
records and the Markdown; ``fri-mpc bench`` and ``benchmarks/mpc_step.py``
(``--quick`` for a short pass, ``--json PATH`` to save the numbers) call it.

What is timed: the wall time of ``controller.step`` of ``mpc_ude`` (UDE
update, horizon window, QP update, fast path or backend solve, guard,
estimator hold), both axes, on the default grid (``controller.horizon`` = 40
samples of ``controller.mpc_period_s`` = 0.025 s), control period 1 ms, in a
closed loop on the exact zero-order-hold LIPM. The solve-only time that the
controller reports (``report()["mpc"]["solve_us"]``: window + QP + solve) is
printed next to it.

Scenarios:

- ``rare``: double support, ``d = 1.0 (sin t, cos t)``: the polygon is rarely
  active, the fast path answers most steps;
- ``tight``: one NAO foot, the paper's ``d = 2 (sin t, cos t)``: beyond what
  the foot can absorb (:mod:`fri_mpc.bench.capability`), the constraints are active
  nearly every step; the robot falls after about 0.4 s, so the run is a
  sequence of episodes restarted at rest when the DCM is 0.1 m outside the foot;
- ``rare, no fast path``: as ``rare`` with ``fast_path = false``: every step
  is a backend solve.

Then the grid sweep (the same 1 s horizon as N = 25, 40, 50, 100, 200 samples
of T = 1 / N s) and a long run
(``--steps``, 10 s episodes of ``rare``) with the fastest backend, printing
the resident set size at ten points to show that memory stays flat. A backend
and scenario stop after ``--case-budget-s`` of wall time (ProxQP needs seconds
per hard solve).

Run BLAS single-threaded (``OPENBLAS_NUM_THREADS=1`` in the environment
before numpy is imported; the script does it): for the small products of one
step, thread hand-offs only add jitter.

The step times are wall-clock; on a shared machine the load (printed with
the tables) shows in the tails, so compare ratios and percentiles within one
run. Every solve is timed to its end (the controller's deadline is set to
1 s here); deadline misses are counted by ``benchmarks/soak.py``.
"""

from __future__ import annotations

import os
import platform
import resource
import sys
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..config import PlantSettings, validate
from ..config.settings import HorizonSettings
from ..controllers import ControllerContext, Measurement, make_controller
from ..disturbance import Disturbance
from ..model import LIPMParameters, discretise
from ..mpc.backends import BACKENDS
from ..mpc.timing import LatencyHistogram
from ..reference import PaperReference
from ..support import SupportSchedule, nao_double_support, nao_sole

CONTROL_PERIOD_S = 1e-3
#: the MPC's default prediction grid (``controller.horizon`` samples of ``controller.mpc_period_s``)
HORIZON = HorizonSettings.model_fields["horizon"].default
PERIOD_S = HorizonSettings.model_fields["mpc_period_s"].default
#: the grid sweep cuts the default horizon into this many samples (each period a whole number of control periods)
GRID_SWEEP = (25, 40, 50, 100, 200)
#: the tables time every solve to its end: no step is abandoned at the 1 ms deadline here
#: (the soak, benchmarks/soak.py, runs with the default deadline and counts the misses)
TIMING_DEADLINE_S = 1.0
ESTIMATOR = {"filter": "first_order", "time_constant_s": [0.05, 0.05]}
SCENARIOS = {
    "rare": (nao_double_support, 1.0, True),
    "tight": (lambda: nao_sole("left"), 2.0, True),
    "rare_no_fast_path": (nao_double_support, 1.0, False),
}


def _rss_mb() -> float:
    """Current resident set size, in [MB] (Linux /proc; peak RSS elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except OSError:  # pragma: no cover
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3  # Linux: kB


def closed_loop(backend: str, solver: str, scenario: str, steps: int, horizon: int = HORIZON, rss_every: int = 0,
                budget_s: float = float("inf"), episode_s: float = float("inf"), period_s: float = PERIOD_S):
    """Run ``steps`` control steps (fewer if ``budget_s`` of wall time runs out).

    An episode restarts at rest after a fall or after ``episode_s`` of
    simulated time (the paper's reference is a ramp that leaves the feet after
    some tens of seconds).

    Returns the step times (us), totals over the episodes and RSS samples.
    """
    model = LIPMParameters.from_settings(PlantSettings())
    make_polygon, amplitude, fast_path = SCENARIOS[scenario]
    polygon = make_polygon()
    reference = PaperReference(model)
    cfg = validate({
        "controller": {"name": "mpc_ude", "backend": backend, "solver": solver, "horizon": horizon, "mpc_period_s": period_s,
                       "fast_path": fast_path, "deadline_s": TIMING_DEADLINE_S},
        "estimator": ESTIMATOR,
    })
    ctx = ControllerContext(model, reference, SupportSchedule(polygon), CONTROL_PERIOD_S, cfg.controller, cfg.estimator)
    ctrl = make_controller("mpc_ude", ctx)
    dist = Disturbance.paper(amplitude)
    disc = discretise(model, CONTROL_PERIOD_S)
    Ad, Bd, Ed = disc.Ad, disc.Bd, disc.Ed
    times = np.empty(steps)
    rss = []
    solve_hist = LatencyHistogram()
    totals = {"episodes": 0, "fast_path_steps": 0, "backend_solves": 0, "fallback_steps": 0, "slack_steps": 0}

    def close_episode():
        mpc = ctrl.report()["mpc"]
        for key in ("fast_path_steps", "backend_solves", "fallback_steps", "slack_steps"):
            totals[key] += mpc[key]
        totals["episodes"] += 1
        solve_hist.merge(ctrl.timer)

    state = np.zeros((2, 2))  # rows: axes; columns: position, velocity
    ctrl.reset(Measurement(0.0, state[:, 0].copy(), state[:, 1].copy()))
    w, k_ep = model.omega, 0
    deadline = time.perf_counter() + budget_s
    for k in range(steps):
        if time.perf_counter() > deadline:
            times = times[:k]
            break
        t = k_ep * CONTROL_PERIOD_S
        meas = Measurement(t, state[:, 0].copy(), state[:, 1].copy())
        t0 = time.perf_counter_ns()
        cmd = ctrl.step(meas)
        times[k] = (time.perf_counter_ns() - t0) / 1e3
        d = dist.value(t)
        state = state @ Ad.T + np.outer(cmd.torque_Nm, Bd) + np.outer(d, Ed)  # exact ZOH, d held
        k_ep += 1
        xi = state[:, 0] + state[:, 1] / w
        if polygon.distance_outside(xi) > 0.10 or k_ep * CONTROL_PERIOD_S >= episode_s:  # fallen, or episode over
            close_episode()
            state, k_ep = np.zeros((2, 2)), 0
            ctrl.reset(Measurement(0.0, state[:, 0].copy(), state[:, 1].copy()))
        if rss_every and (k + 1) % rss_every == 0:
            rss.append((k + 1, _rss_mb(), _peak_rss_mb()))
    close_episode()
    totals["solve_us"] = solve_hist.summary()
    return times, totals, rss


def stats(times_us: np.ndarray) -> dict[str, float]:
    """Median, p95, p99, max of step times in [us], and the shares of steps over 0.5 ms and 1 ms."""
    return {
        "median": float(np.median(times_us)),
        "p95": float(np.percentile(times_us, 95)),
        "p99": float(np.percentile(times_us, 99)),
        "max": float(times_us.max()),
        "share_over_500us": float(np.mean(times_us > 500.0)),
        "share_over_1ms": float(np.mean(times_us > 1000.0)),
    }


def backend_pairs(only: list[str] | None) -> list[tuple[str, str]]:
    pairs = [(b, s) for b, cls in sorted(BACKENDS.items()) for s in cls.installed_solvers()]
    return [p for p in pairs if not only or p[0] in only or f"{p[0]}/{p[1]}" in only]


def _table(rows: list[list[str]], header: list[str]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)




@dataclass(frozen=True)
class SpeedResult:
    """What :func:`speed_tables` measured.

    Attributes
    ----------
    records:
        ``{"machine": {...}, "settings": {...}, "backends": {"backend/solver":
        {scenario: {"steps", "step_us": {"median", "p95", "p99", "max",
        "share_over_500us", "share_over_1ms"}, "solve_us", "fast_path_share",
        "fallback_steps", "slack_steps", "episodes"}}}, "fastest",
        "horizon_sweep": {...}, "long_run": {...}}``; times in [us].
    markdown:
        The tables, ready to print.
    """

    records: dict
    markdown: str


def speed_tables(
    quick: bool = False,
    backends: list[str] | None = None,
    steps: int | None = None,
    case_steps: int | None = None,
    slow_case_steps: int | None = None,
    case_budget_s: float = 30.0,
    progress: Callable[[float, str], None] | None = None,
) -> SpeedResult:
    """Time the MPC step per backend, scenario and horizon, and memory over a long run.

    ``quick``: 20 000 long-run steps and 1000 (300 for backends slower than
    1 ms a solve) per case, else 100 000 and 3000 (600); the explicit counts
    override. ``backends``: restrict to these (``"daqp"`` or
    ``"casadi/qpoases"``). ``progress(fraction, label)`` is called after each
    case.
    """
    steps = steps or (20_000 if quick else 100_000)
    case_steps = case_steps or (1000 if quick else 3000)
    slow_case_steps = slow_case_steps or (300 if quick else 600)
    out: list[str] = []
    result: dict = {
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(), "cpus": os.cpu_count()},
        "settings": {"horizon": HORIZON, "mpc_period_s": PERIOD_S, "control_period_s": CONTROL_PERIOD_S, "controller": "mpc_ude"},
        "backends": {},
    }
    cpu = platform.processor() or platform.machine()
    out.append(f"# MPC step time (mpc_ude, N = {HORIZON}, T = {PERIOD_S:g} s, both axes), {cpu}, {os.cpu_count()} CPUs\n")
    load0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    pairs = backend_pairs(backends)
    total = len(pairs) * len(SCENARIOS) + 2 * len(GRID_SWEEP) + 1  # backend cases, grid sweep, long run
    done = [0]

    def tick(label: str) -> None:
        done[0] += 1
        if progress is not None:
            progress(min(1.0, done[0] / total), label)


    # -- backend matrix ------------------------------------------------------
    for backend, solver in pairs:
        key = f"{backend}/{solver}"
        entry = {}
        for scenario in SCENARIOS:
            closed_loop(backend, solver, scenario, 20)  # build and warm up (QP build cached)
            probe, _, _ = closed_loop(backend, solver, "rare_no_fast_path", 20) if scenario == "rare" else (None, None, None)
            slow = probe is not None and np.median(probe) > 1000.0
            if scenario == "rare":
                entry["_slow"] = slow
            n = slow_case_steps if entry["_slow"] else case_steps
            times, tot, _ = closed_loop(backend, solver, scenario, n, budget_s=case_budget_s)
            entry[scenario] = {
                "steps": len(times),
                "step_us": stats(times[10:]),
                "solve_us": tot["solve_us"],
                "fast_path_share": tot["fast_path_steps"] / max(1, tot["fast_path_steps"] + tot["backend_solves"]),
                "fallback_steps": tot["fallback_steps"],
                "slack_steps": tot["slack_steps"],
                "episodes": tot["episodes"],
            }
            tick(f"{key} {scenario}")
        entry.pop("_slow")
        result["backends"][key] = entry

    names = list(result["backends"])
    fastest = min(names, key=lambda k: result["backends"][k]["tight"]["step_us"]["median"])
    result["fastest"] = fastest
    for scenario, title in (("rare", "polygon rarely active (double support, d = 1.0)"),
                            ("tight", "polygon active (one foot, paper's d = 2.0, episodes)"),
                            ("rare_no_fast_path", "every step a backend solve (double support, fast path off)")):
        best = result["backends"][fastest][scenario]["step_us"]["median"]
        rows = []
        for k in sorted(names, key=lambda k: result["backends"][k][scenario]["step_us"]["median"]):
            e = result["backends"][k][scenario]
            s, v = e["step_us"], e["solve_us"]
            rows.append([k, f"{s['median']:.1f}", f"{s['p95']:.1f}", f"{s['p99']:.1f}", f"{s['max']:.0f}",
                         f"{100 * s['share_over_500us']:.2f} %", f"{100 * s['share_over_1ms']:.2f} %",
                         f"{s['median'] / best:.2f}", f"{v['median']:.1f}", f"{100 * e['fast_path_share']:.0f} %",
                         str(e["fallback_steps"]), str(e["steps"])])
        out.append(f"## {title}\n")
        out.append(_table(rows, ["backend/solver", "median us", "p95 us", "p99 us", "max us", "> 0.5 ms", "> 1 ms",
                                 "x fastest", "solve median us", "fast path", "fallbacks", "steps"]))
        out.append("")

    # -- grid sweep: the default horizon cut into N samples -----------------------
    backend, solver = fastest.split("/")
    rows, sweep = [], {}
    horizon_s = HORIZON * PERIOD_S
    for N in GRID_SWEEP:
        sweep[N] = {}
        T = horizon_s / N
        for scenario in ("rare", "tight"):
            closed_loop(backend, solver, scenario, 20, horizon=N, period_s=T)
            times, rep, _ = closed_loop(backend, solver, scenario, case_steps, horizon=N, period_s=T)
            sweep[N][scenario] = stats(times[10:])
            tick(f"grid {N} {scenario}")
        rows.append([str(N), f"{T:g}"] + [f"{sweep[N][s][q]:.1f}" for s in ("rare", "tight") for q in ("median", "p99")])
    result["horizon_sweep"] = {"backend": fastest, "steps": case_steps, "horizon_s": horizon_s, "step_us": sweep}
    out.append(f"## grid sweep ({fastest}, the same {horizon_s:g} s horizon in N samples)\n")
    out.append(_table(rows, ["N", "T s", "rare median", "rare p99", "tight median", "tight p99"]))
    out.append("")

    # -- memory over a long run -------------------------------------------------
    every = max(1, steps // 10)
    times, rep, rss = closed_loop(backend, solver, "rare", steps, rss_every=every, episode_s=10.0)
    result["long_run"] = {"backend": fastest, "steps": steps, "step_us": stats(times[10:]),
                          "rss_mb": [{"step": s, "rss_mb": r, "peak_rss_mb": p} for s, r, p in rss]}
    tick("long run")
    out.append(f"## memory over {steps} steps ({fastest}, rare, 10 s episodes)\n")
    out.append(_table([[str(s), f"{r:.1f}", f"{p:.1f}"] for s, r, p in rss], ["step", "RSS MB", "peak RSS MB"]))
    growth = rss[-1][1] - rss[0][1] if len(rss) > 1 else 0.0
    out.append(f"\nRSS change from step {rss[0][0]} to {rss[-1][0]}: {growth:+.2f} MB; "
               f"long-run step median {result['long_run']['step_us']['median']:.1f} us, "
               f"p99 {result['long_run']['step_us']['p99']:.1f} us\n")
    load1 = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    result["machine"]["load_average_1min"] = [load0, load1]
    out.append(f"Machine load (1-min load average) at the start and the end: {load0:.2f}, {load1:.2f} on "
               f"{os.cpu_count()} CPUs; compare ratios within one run.\n")
    return SpeedResult(result, "\n".join(out))

