"""Capability sweeps, ankle-only against stepping, for 0.1 s pushes on the LIPM engine (issue 21).

For the NAO (paper Table I) and the G1 (33.34 kg, Zc = 0.673 m), forward (+x) and sideways towards the free
foot (-y), this bisects on the push acceleration A [m/s^2] for: ``mpc_ude`` ankle-only
(``stepping.enabled = false``), ``mpc_ude`` and ``mpc`` stepping (one step), and ``oracle_step`` (one step, the
limit), and prints them beside the 0-, 1- and 2-step bounds of fri_mpc/stepping/bounds.py. A run survives when
it does not fall and its demanded CoP never leaves the polygon in force (fri_mpc/bench/capability.py's test).

    python benchmarks/stepping_capability.py [--jobs 2] [--tol-fraction 0.01] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from fri_mpc.bench.capability import bisect_capability
from fri_mpc.bench.runner import pool_map
from fri_mpc.bench.stepping import PUSH_S, oracle_guess_mps2, scenario_bounds_mps2

HERE = Path(__file__).resolve().parent / "scenarios" / "capability"
ROBOTS = {"nao": HERE / "nao_stepping.toml", "g1": HERE / "g1_stepping.toml"}
DIRECTIONS = {"forward": (1.0, 0.0), "sideways": (0.0, -1.0)}
#: (label, controller, overrides)
ENTRIES = (
    ("mpc_ude ankle-only", "mpc_ude", ("stepping.enabled=false",)),
    ("mpc_ude stepping", "mpc_ude", ()),
    ("mpc stepping", "mpc", ()),
    ("oracle_step", "oracle_step", ()),
)


def bounds_mps2(path: Path, direction) -> dict[int, float]:
    """The 0-, 1- and 2-step bounds of a 0.1 s push along ``direction``, in [m/s^2] (the bench's own routine)."""
    return scenario_bounds_mps2(path, direction)


def shape(direction):
    u = [v / math.hypot(*direction) for v in direction]

    def overrides(A: float) -> list[str]:
        return [f"disturbance.pulse_mps2=[{A * u[0]!r}, {A * u[1]!r}]", "disturbance.pulse_start_s=0.0",
                f"disturbance.pulse_duration_s={PUSH_S!r}"]

    return overrides


def _job(job):
    """One bisection (fri_mpc/bench/bisection.py, through bisect_capability) on [0, 2 x the 1-step bound], with the
    bench's guess for oracle_step (fri_mpc.bench.stepping.oracle_guess_mps2)."""
    robot, dname, label, controller, overrides, high, tol = job
    guess = oracle_guess_mps2(controller, 0.5 * high, tol)
    r = bisect_capability(ROBOTS[robot], controller, 0.0, high, tol, ["simulation.duration_s=2.5", *overrides],
                          shape=shape(DIRECTIONS[dname]), guess=guess)
    return robot, dname, label, r


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--tol-fraction", type=float, default=0.01, help="bisection tolerance, fraction of the 1-step bound")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    bounds = {(r, d): bounds_mps2(p, DIRECTIONS[d]) for r, p in ROBOTS.items() for d in DIRECTIONS}
    jobs = [(r, d, label, c, o, 2.0 * bounds[(r, d)][1], args.tol_fraction * bounds[(r, d)][1])
            for (r, d) in bounds for label, c, o in ENTRIES]
    results = {}
    for robot, dname, label, res in pool_map(_job, jobs, args.jobs):
        results[(robot, dname, label)] = res
        print(f"done {robot} {dname} {label}: {res.amplitude_mps2:.3f} m/s^2", file=sys.stderr, flush=True)
    records = []
    print(f"{'robot':5} {'push':9} {'0-step':>7} {'1-step':>7} {'2-step':>7}  " + "  ".join(f"{e[0]:>19}" for e in ENTRIES))
    for (r, d), b in bounds.items():
        cells = []
        for label, _, _ in ENTRIES:
            A = results[(r, d, label)].amplitude_mps2
            cells.append(f"{A:7.2f} ({A / b[1]:.3f})")
            records.append({"robot": r, "push": d, "controller": label, "amplitude_mps2": A,
                            "ratio_to_1_step_bound": A / b[1], "bounds_mps2": b})
        print(f"{r:5} {d:9} {b[0]:7.2f} {b[1]:7.2f} {b[2]:7.2f}  " + "  ".join(f"{c:>19}" for c in cells))
    if args.json is not None:
        args.json.write_text(json.dumps(records, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
