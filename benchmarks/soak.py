"""Long-run soak: ten minutes of simulated walking with random pushes at 1 kHz.

Prints, at regular intervals, the resident memory (it must stay flat), the
drift of the disturbance estimate (the mean of ``d - dhat`` over each
interval: the UDE integrates velocity and must not wander), and at the end
the controller's fault and solver counters, which must account for every
event. A benchmark script, not a test: ``python benchmarks/soak.py
[--controller NAME] [--minutes M] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small products: BLAS threads only add jitter

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def rss_mib() -> float:
    """Current resident set size in MiB (from /proc), or the peak where /proc is absent."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
        return pages * resource.getpagesize() / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main(argv=None) -> int:
    from fri_mpc.build import build_run
    from fri_mpc.config import load_config
    from fri_mpc.controllers import CONTROLLERS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = "mpc_ude" if "mpc_ude" in CONTROLLERS else "sfc_ude"
    ap.add_argument("--controller", default=default)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)

    duration = 60.0 * args.minutes
    step_period = 0.5  # single + double support of configs/walk.toml
    n_steps = int(math.ceil((duration - 1.5) / step_period))
    overrides = [
        f"controller.name={args.controller}",
        f"simulation.duration_s={duration}",
        f"reference.n_steps={n_steps}",
        "reference.step_length_m=0.04",
        f"disturbance.random_push_count={int(duration // 10)}",
        "disturbance.random_push_force_N=[2.0, 6.0]",
        "disturbance.random_push_duration_s=0.1",
        "disturbance.random_push_seed=2026",
    ]
    run = build_run(load_config(ROOT / "configs" / "walk.toml", overrides))
    samples = []
    t0 = time.perf_counter()

    def progress(frac: float) -> None:
        samples.append((frac, time.perf_counter() - t0, rss_mib()))
        if len(samples) % 10 == 0 or frac >= 1.0:
            print(f"  {100 * frac:5.1f} %  wall {samples[-1][1]:7.1f} s  RSS {samples[-1][2]:7.1f} MiB", flush=True)

    print(f"soak: {args.controller}, {duration:.0f} s simulated walking ({n_steps} steps), "
          f"{int(duration // 10)} random pushes, rigid feet, 1 kHz control")
    log, metrics = run.simulate(progress)
    wall = time.perf_counter() - t0

    t = log["time_s"]
    err = log["disturbance_mps2"] - log["disturbance_estimate_mps2"]
    drift = []
    for start in np.arange(0.0, t[-1], 60.0):
        sel = (t >= start) & (t < start + 60.0)
        if np.any(sel) and np.all(np.isfinite(err[sel])):
            drift.append(np.mean(err[sel], axis=0).tolist())
    rss = [s[2] for s in samples]
    out = {
        "controller": args.controller,
        "simulated_s": float(t[-1]),
        "wall_s": wall,
        "real_time_factor": float(t[-1]) / wall,
        "fell": metrics["fell"],
        "fall_time_s": metrics["fall_time_s"],
        "rss_mib_first_last_max": [rss[0], rss[-1], max(rss)] if rss else None,
        "estimate_drift_per_minute_mps2": drift,
        "faults": metrics.get("faults"),
        "mpc": metrics.get("mpc"),
        "cop_outside_max_m": metrics["support"]["cop_outside_max_m"],
        "controller_step_us": metrics["controller_step_us"],
    }
    print(f"simulated {out['simulated_s']:.0f} s in {wall:.0f} s wall (x{out['real_time_factor']:.1f} real time); "
          f"fell: {out['fell']}")
    if rss:
        print(f"RSS: {rss[0]:.1f} MiB after 1 %, {rss[-1]:.1f} MiB at the end, peak {max(rss):.1f} MiB "
              f"(growth {rss[-1] - rss[0]:+.1f} MiB over the run)")
    if drift:
        d = np.abs(np.array(drift))
        print(f"estimate drift: |mean(d - dhat)| per minute, largest {d.max():.2e} m/s^2 (x, y over {len(drift)} minutes)")
    print(f"faults: {out['faults']}")
    if out["mpc"]:
        mp = out["mpc"]
        su, cu = mp["solve_us"], mp["solve_cpu_us"]
        steps = int(round(out["simulated_s"] / 1e-3)) + 1
        print(f"MPC: solver-failure fallbacks {mp['fallback_steps']}, deadline misses {mp['deadline_misses']} "
              f"({100 * mp['deadline_misses'] / steps:.4f} % of {steps} steps, deadline {1e3 * mp['deadline_s']:g} ms), "
              f"slack steps {mp['slack_steps']}")
        print(f"  solve wall us: median {su['median']:.1f}, p99 {su['p99']:.1f}, p99.9 {mp['solve_p99_9_us']:.1f}, "
              f"max {su['max']:.0f}; over 0.5 ms {100 * mp['solve_share_over_500us']:.3f} %, "
              f"over 1 ms {100 * mp['solve_share_over_1ms']:.3f} %")
        print(f"  solve CPU us (this thread's CPU time: without the OS's preemption): median {cu['median']:.1f}, "
              f"p99 {cu['p99']:.1f}, p99.9 {cu['p99_9']:.1f}, max {cu['max']:.0f}")
        print(f"  load average during the run: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} CPUs")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
