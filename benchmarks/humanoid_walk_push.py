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

from fri_mpc.bench.bisection import bisect_survival, force_table
from fri_mpc.bench.walking import PUSH_AFTER_S, push_run_s, walk_push_survives


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", nargs="+", default=["sfc_ude", "preview_ude", "mpc_ude"])
    ap.add_argument("--engines", nargs="+", default=["humanoid", "lipm"])
    ap.add_argument("--high", type=float, default=160.0, help="top of the bracket, in [N]")
    ap.add_argument("--tol", type=float, default=5.0, help="bisection tolerance, in [N]")
    ap.add_argument("--duration", type=float, default=push_run_s(),
                    help=f"simulated seconds per run (default: {PUSH_AFTER_S:g} s after the push, which ends at "
                         f"{push_run_s() - PUSH_AFTER_S:g} s)")
    args = ap.parse_args(argv)
    # the bench's own survival test (fri_mpc/bench/walking.py), on runs of --duration
    length = (f"simulation.duration_s={args.duration!r}",)
    return force_table("humanoid_walk_push.py", "controller", args.controllers, args.engines,
                       lambda c, engine: bisect_survival(lambda f: walk_push_survives(c, engine, f, length),
                                                         args.high, args.tol),
                       args.high, args.tol, args.duration, push_end_s=push_run_s() - PUSH_AFTER_S)


if __name__ == "__main__":
    sys.exit(main())
