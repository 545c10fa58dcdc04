"""The largest sideways push the walking G1 survives, per controller, by bisection (``configs/g1_walk_push.toml``).

The push of ``g1_walk_push`` (0.1 s on the pelvis, to the left, in the middle
of step 5's single support on the left foot) is scaled by bisection on its
force in [0, ``--high``] N to within ``--tol`` N, per controller, on the
humanoid and, beside it, on the exact LIPM of the G1's mass and CoM height
(the same plan). A run survives when it does not fall (the plant's own falls:
pelvis low, a foot tilted, and the DCM test) within ``--duration`` s, which
leaves 1.5 s after the push by default: a push the walk does not survive has
felled it by then. Bisection assumes survival is monotone in the force; a
figure is the largest force the bisection saw survive.

Run: ``python benchmarks/humanoid_walk_push.py [--controllers ...] [--tol N] [--high N]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from fri_mpc.bench.bisection import bisect_survival
from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.errors import ConfigError

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "g1_walk_push.toml"


def survives(controller: str, engine: str, force_N: float, duration_s: float) -> bool:
    cfg = load_config(CONFIG, [f"controller.name={controller}", f"plant.engine=\"{engine}\"",
                               f"disturbance.push_force_N={force_N}", f"simulation.duration_s={duration_s}"])
    _, m = build_run(cfg).simulate()
    return not m["fell"]


def largest_push(controller: str, engine: str, high_N: float, tol_N: float, duration_s: float):
    """``(largest survived, smallest felled, runs)`` in [N] (``inf`` felled: it survived ``high_N``), by the
    benchmark's one bisection rule (fri_mpc.bench.bisection.bisect_survival)."""
    b = bisect_survival(lambda f: survives(controller, engine, f, duration_s), high_N, tol_N)
    return b.low, b.high, b.runs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", nargs="+", default=["sfc_ude", "preview_ude", "mpc_ude"])
    ap.add_argument("--engines", nargs="+", default=["humanoid", "lipm"])
    ap.add_argument("--high", type=float, default=160.0, help="top of the bracket, in [N]")
    ap.add_argument("--tol", type=float, default=5.0, help="bisection tolerance, in [N]")
    ap.add_argument("--duration", type=float, default=6.5, help="simulated seconds per run (the push ends at 5 s)")
    args = ap.parse_args(argv)
    if not (args.high > 0 and args.tol > 0 and args.duration > 5.0):
        print("humanoid_walk_push.py: --high and --tol must be > 0 N and --duration > 5 s (the push ends at 5 s)",
              file=sys.stderr)
        return 2
    print("| controller | engine | largest push survived [N] | felled at [N] | runs | wall [s] |")
    print("|---|---|---|---|---|---|")
    for controller in args.controllers:
        for engine in args.engines:
            t0 = time.perf_counter()
            try:
                lo, hi, runs = largest_push(controller, engine, args.high, args.tol, args.duration)
            except ConfigError as exc:
                print(f"humanoid_walk_push.py: {exc}", file=sys.stderr)
                return 2
            print(f"| {controller} | {engine} | {lo:.0f} | {hi:.0f} | {runs} | {time.perf_counter() - t0:.0f} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
