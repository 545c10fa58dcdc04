"""Time of one stepping QP: assembled in Python and solved through qpsolvers, against the persistent DAQP workspace.

Replays the G1's 0.3 s swing at 1 kHz (a capture point at 0.9 of Koolen's 1-step distance forward, the stance
ankle fixed) several times and prints the median, p99 and max per solve of both routes, in wall time
(perf_counter_ns) and in the thread's CPU time (thread_time_ns: what the OS actually gave this thread, fair on
a loaded machine), with the load average. A benchmark script, not a test:
``python benchmarks/stepping_qp_speed.py [--swings N]``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def main(argv=None) -> int:
    from fri_mpc.mpc.stepping import solve_step
    from fri_mpc.mpc.stepping_workspace import SteppingQP
    from fri_mpc.stepping.bounds import koolen_distance_m
    from fri_mpc.stepping.region import ReachableRegion, mirrored
    from fri_mpc.support import SupportPolygon

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--swings", type=int, default=5)
    args = ap.parse_args(argv)
    w, first, swing = math.sqrt(9.81 / 0.673), 0.001, 0.3
    sole = SupportPolygon.box((-0.05, 0.12), (-0.03, 0.03))
    region = ReachableRegion(0.4, 0.06, 0.4).polygon("right")
    ankle = np.zeros(2)
    q0 = np.array([0.9 * koolen_distance_m(0.12, 0.4, w, swing, 1), -0.02])
    qp = SteppingQP(w, first)
    qp.prepare(swing, sole, mirrored(sole), region)
    routes = {
        "assembled + qpsolvers": lambda ttd: solve_step(w, first, ttd, q0, np.zeros(2), ankle, sole, mirrored(sole),
                                                        region),
        "DAQP workspace": lambda ttd: qp.solve(ttd, q0, np.zeros(2), ankle, sole, mirrored(sole), region),
    }
    print(f"stepping QP, G1 swing {swing} s at 1 kHz, {args.swings} swings; load average {os.getloadavg()[0]:.2f}, "
          f"{os.cpu_count()} CPUs")
    for name, route in routes.items():
        wall, cpu = [], []
        for _ in range(args.swings):
            for k in range(int(round(swing / first))):
                ttd = swing - k * first
                c0, t0 = time.thread_time_ns(), time.perf_counter_ns()
                plan = route(ttd)
                wall.append((time.perf_counter_ns() - t0) / 1e3)
                cpu.append((time.thread_time_ns() - c0) / 1e3)
                if plan.status != "optimal":
                    raise SystemExit(f"{name}: {plan.status} at {ttd:.3f} s before touchdown")
        for label, v in (("wall", np.array(wall)), ("CPU", np.array(cpu))):
            print(f"  {name:22s} {label:4s} us: median {np.median(v):7.1f}  p99 {np.percentile(v, 99):7.1f}  "
                  f"max {v.max():7.1f}  ({len(v)} solves)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
