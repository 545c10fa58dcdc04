"""Speed of the humanoid plant: the whole-body QP's build and solve, MuJoCo's steps, the controller.

For ``g1_stand``, ``g1_push`` and ``g1_walk`` (with the default 3 s: its
initial double support and two steps) under ``sfc_ude`` and ``mpc_ude`` (1 kHz
control, the WBC at MuJoCo's 1 ms step), each run ``--duration`` simulated
seconds through the project's own build and simulator; printed per run:
medians and p99 of the QP build (``WholeBodyQP.update``: MuJoCo's Jacobians,
mass matrix and the task rows), the solve (the KKT system, or DAQP when an
inequality binds), the MuJoCo step (``mj_step2`` + ``mj_step1``) and the
controller's step, in [us], the whole loop's period (``step (all in)``:
between the starts of successive control periods, the controller, sensors
and log included) and what is left of it beside the phases and the
controller (``rest``, medians), the share of solves DAQP took, and the
real-time factor (simulated time over the loop's wall time, and over its
CPU time, building and settling excluded). Each run prints two rows: wall
time (``perf_counter_ns``) and CPU time (the thread's ``thread_time_ns``,
the process's ``process_time`` for the real-time factor), since on a loaded
machine the wall figures include the waits for a core; the load average is
printed first. Targets on a 2-core machine: ``sfc_ude`` >= 3x and
``mpc_ude`` >= 2x real time. Timing the phases costs a few perf_counter
calls per step; ``--untimed`` runs the same loops without them for the
real-time factor alone.

Run: ``python benchmarks/humanoid_speed.py [--duration S] [--untimed]``
"""

from __future__ import annotations

import argparse
import os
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
    # taken off the loop's wall and CPU time
    t0, c0 = time.perf_counter(), time.process_time()
    plant.reset(np.asarray(run.initial_com_m), np.zeros(2))
    reset_s, reset_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    plant.time_phases(timed)
    t0, c0 = time.perf_counter(), time.process_time()
    log, metrics = run.simulate()
    wall = time.perf_counter() - t0 - reset_s
    cpu = time.process_time() - c0 - reset_cpu_s
    tim = np.array(plant.timings_ns[-round(metrics["simulated_time_s"] / run.config.humanoid.timestep_s):]
                   if timed else np.zeros((1, 6)))
    periods = np.array(plant.periods_ns if timed and plant.periods_ns else np.zeros((1, 2)))
    qp = plant.qp
    return {"config": config, "controller": controller, "simulated_s": metrics["simulated_time_s"],
            "wall_s": wall, "cpu_s": cpu, "timings": tim, "controller_us": log.signals["controller_step_us"],
            "periods": periods,
            "daqp_share": qp.daqp_solves / max(qp.solves, 1), "fell": metrics["fell"]}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated seconds per run")
    ap.add_argument("--untimed", action="store_true", help="no per-phase timing (real-time factor only)")
    ap.add_argument("--configs", nargs="+", default=["g1_stand.toml", "g1_push.toml", "g1_walk.toml"], help="configs/ files")
    ap.add_argument("--controllers", nargs="+", default=["sfc_ude", "mpc_ude"], help="controller names")
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; phases in [us], median / p99")
    print(f"{'run':26s} {'clock':5s} {'build':>17s} {'solve':>17s} {'mujoco':>17s} {'QP+MuJoCo':>9s} "
          f"{'controller':>17s} {'step (all in)':>17s} {'rest':>6s} {'daqp':>6s} {'RTF':>6s}")
    for config in args.configs:
        for controller in args.controllers:
            r = measure(config, controller, args.duration, timed=not args.untimed)
            ctrl = np.asarray(r["controller_us"], dtype=float)
            ctrl = ctrl[np.isfinite(ctrl)] * 1e3
            tim = r["timings"]
            for clock, offset, total in (("wall", 0, r["wall_s"]), ("cpu", 3, r["cpu_s"])):
                rtf = r["simulated_s"] / total if total > 0 else float("nan")
                if args.untimed:
                    cols, qp_mj, step, rest = ["-"] * 3, "-", "-", "-"
                else:
                    cols = [_pct(tim[:, offset + i]) for i in range(3)]
                    qp_mj_us = np.median(tim[:, offset : offset + 3].sum(axis=1)) / 1e3
                    qp_mj = f"{qp_mj_us:9.1f}"
                    period = r["periods"][:, offset // 3]
                    step = _pct(period)
                    # the rest of the loop: the period less the WBC step's phases and the controller (its wall
                    # time: the simulator times it so), medians
                    rest = f"{np.median(period) / 1e3 - qp_mj_us - (np.median(ctrl) / 1e3 if ctrl.size else 0.0):6.1f}"
                name = config[:-5] + " " + controller if clock == "wall" else ""
                ctl = _pct(ctrl) if clock == "wall" else "-"
                print(f"{name:26s} {clock:5s} {cols[0]:>17s} {cols[1]:>17s} {cols[2]:>17s} {qp_mj:>9s} {ctl:>17s} "
                      f"{step:>17s} {rest:>6s} {100 * r['daqp_share']:5.1f}% {rtf:6.2f}{'  FELL' if r['fell'] else ''}")

if __name__ == "__main__":
    main()
