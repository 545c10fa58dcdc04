"""Speed of the humanoid plant: the whole-body QP's build and solve, MuJoCo's steps, the controller.

For ``g1_stand`` and ``g1_push`` under ``sfc_ude`` and ``mpc_ude`` (1 kHz
control, the WBC at MuJoCo's 1 ms step), each run ``--duration`` simulated
seconds through the project's own build and simulator; printed per run:
medians and p99 of the QP build (``WholeBodyQP.update``: MuJoCo's Jacobians,
mass matrix and the task rows), the solve (the KKT system, or DAQP when an
inequality binds), the MuJoCo step (``mj_step2`` + ``mj_step1``) and the
controller's step, in [us], the share of solves DAQP took, and the
real-time factor (simulated time over wall time of the loop, building and
settling excluded). Targets on a 2-core machine: ``sfc_ude`` >= 3x and
``mpc_ude`` >= 2x real time. Timing the phases costs a few perf_counter
calls per step; ``--untimed`` runs the same loops without them for the
real-time factor alone.

Run: ``PYTHONPATH=$PWD python benchmarks/humanoid_speed.py [--duration S] [--untimed]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from fri_mpc.build import build_run
from fri_mpc.config import load_config

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _pct(a_ns) -> str:
    a = np.asarray(a_ns, dtype=float) / 1e3
    return f"{np.median(a):7.1f} / {np.percentile(a, 99):7.1f}"


def measure(config: str, controller: str, duration_s: float, timed: bool = True) -> dict:
    """One run: the phase timings and the real-time factor."""
    run = build_run(load_config(CONFIGS / config, [f"controller.name={controller}", f"simulation.duration_s={duration_s}"]))
    plant = run.plant
    # simulate() resets the plant, which settles it under the WBC before time 0: timed once alone, and
    # taken off the loop's wall time
    t0 = time.perf_counter()
    plant.reset(np.asarray(run.initial_com_m), np.zeros(2))
    reset_s = time.perf_counter() - t0
    plant.time_phases(timed)
    t0 = time.perf_counter()
    log, metrics = run.simulate()
    wall = time.perf_counter() - t0 - reset_s
    tim = np.array(plant.timings_ns[-round(metrics["simulated_time_s"] / run.config.humanoid.timestep_s):]
                   if timed else np.zeros((1, 3)))
    qp = plant.qp
    return {"config": config, "controller": controller, "simulated_s": metrics["simulated_time_s"],
            "wall_s": wall, "timings": tim, "controller_us": log.signals["controller_step_us"],
            "daqp_share": qp.daqp_solves / max(qp.solves, 1), "fell": metrics["fell"]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated seconds per run")
    ap.add_argument("--untimed", action="store_true", help="no per-phase timing (real-time factor only)")
    args = ap.parse_args(argv)
    print(f"{'run':26s} {'build med/p99':>17s} {'solve med/p99':>17s} {'mujoco med/p99':>17s} "
          f"{'controller med/p99':>19s} {'daqp':>6s} {'RTF':>6s}")
    for config in ("g1_stand.toml", "g1_push.toml"):
        for controller in ("sfc_ude", "mpc_ude"):
            r = measure(config, controller, args.duration, timed=not args.untimed)
            wall = r["wall_s"]
            rtf = r["simulated_s"] / wall if wall > 0 else float("nan")
            tim = r["timings"]
            cols = [_pct(tim[:, i]) for i in range(3)] if not args.untimed else ["-"] * 3
            ctrl = np.asarray(r["controller_us"], dtype=float)
            ctrl = ctrl[np.isfinite(ctrl)]
            print(f"{config[:-5] + ' ' + controller:26s} {cols[0]:>17s} {cols[1]:>17s} {cols[2]:>17s} "
                  f"{np.median(ctrl):8.1f} / {np.percentile(ctrl, 99):7.1f} {100 * r['daqp_share']:5.1f}% "
                  f"{rtf:6.2f}{'  FELL' if r['fell'] else ''}")


if __name__ == "__main__":
    main()
