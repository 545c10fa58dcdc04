"""MPC step time per backend, per horizon, and memory over a long run (a thin wrapper).

The measurement lives in :mod:`fri_mpc.bench.speed` (so that ``fri-mpc bench``
runs it from an installed package); this script prints its tables.
``python benchmarks/mpc_step.py [--quick] [--backends daqp casadi/qpoases] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: BLAS threads only add jitter here

from fri_mpc.bench.speed import speed_tables  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, help="steps of the long run (memory; default 100 000, --quick 20 000)")
    ap.add_argument("--case-steps", type=int, help="steps per backend and scenario (default 3000, --quick 1000)")
    ap.add_argument("--slow-case-steps", type=int, help="steps for backends slower than 1 ms a solve (600, --quick 300)")
    ap.add_argument("--case-budget-s", type=float, default=30.0, help="wall-time cap per backend and scenario")
    ap.add_argument("--backends", nargs="*", help="restrict to these backends (or backend/solver)")
    ap.add_argument("--quick", action="store_true", help="short pass")
    ap.add_argument("--json", metavar="PATH", help="write the numbers to PATH")
    args = ap.parse_args(argv)

    def progress(fraction: float, label: str) -> None:
        print(f"  {100 * fraction:5.1f} %  {label}", file=sys.stderr, flush=True)

    res = speed_tables(args.quick, args.backends, args.steps, args.case_steps, args.slow_case_steps,
                       args.case_budget_s, progress)
    print(res.markdown)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res.records, f, indent=2)
        print(f"numbers written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
