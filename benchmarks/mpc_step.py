"""MPC step time per backend, per horizon, and memory over a long run (a thin wrapper).

The measurement lives in :mod:`fri_mpc.bench.speed` (so that ``fri-mpc bench``
runs it from an installed package); this script prints its tables.
``python benchmarks/mpc_step.py [--quick] [--backends daqp casadi/qpoases] [--json PATH]``.

``--budget SCENARIO`` (``rare``, ``tight``, ``rare_no_fast_path``) instead
times the parts of each step with DAQP in the same closed loop (each part
wrapped by a timer, which adds well under a microsecond per call): DAQP's own
``update`` and ``solve`` (C), the rest of the backend, the QP's vectors, the
window, the estimator and the controller around them, as medians and as
microseconds per step.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: BLAS threads only add jitter here

from fri_mpc.bench.speed import speed_tables  # noqa: E402


def budget(scenario: str, steps: int) -> str:
    """Per-part times of the DAQP MPC step in the closed loop of :mod:`fri_mpc.bench.speed` (a Markdown table)."""
    import time

    import numpy as np

    from fri_mpc.bench import speed
    from fri_mpc.controllers import estimation, mpc
    from fri_mpc.mpc import qp, solver, window
    from fri_mpc.mpc.backends import daqp_

    records: dict[str, list[int]] = {}
    clock = time.perf_counter_ns

    def timed(owner, name: str, label: str) -> None:
        inner, out = getattr(owner, name), records.setdefault(label, [])

        def call(*a, **k):
            t = clock()
            r = inner(*a, **k)
            out.append(clock() - t)
            return r

        setattr(owner, name, call)

    real = daqp_.daqp

    class Model:  # daqp.Model with its update and solve timed (the extension type cannot be patched)
        def __init__(self):
            self.m = real.Model()

        def setup(self, *a):
            return self.m.setup(*a)

        def update(self, **k):
            return self.m.update(**k)

        def solve(self):
            return self.m.solve()

        settings = property(lambda self: self.m.settings, lambda self, v: setattr(self.m, "settings", v))

    timed(Model, "update", "DAQP update (C)")
    timed(Model, "solve", "DAQP solve (C)")
    timed(daqp_.DAQPBackend, "solve", "DAQP backend, all")
    timed(qp.CondensedQP, "update", "QP vectors g, h")
    timed(qp.CondensedQP, "prepare_window", "QP parameters")
    timed(qp.CondensedQP, "unconstrained", "fast path (product and check)")
    timed(qp.CondensedQP, "set_window", "QP polygon window")
    timed(window.HorizonWindow, "at", "horizon window")
    timed(solver.MPCSolver, "solve_step", "MPC solve_step, all")
    timed(mpc._MPCController, "_control", "MPC controller step, all")
    timed(estimation.LIPMDisturbanceEstimator, "update", "UDE update")
    timed(estimation.LIPMDisturbanceEstimator, "hold", "UDE hold")
    daqp_.daqp = type("daqp", (), {"Model": Model})
    try:
        times, totals, _ = speed.closed_loop("daqp", "daqp", scenario, steps)
    finally:
        daqp_.daqp = real
    if totals["fallback_steps"]:
        raise RuntimeError(f"{totals['fallback_steps']} solver failures while timing: the timing wrappers broke a solve")
    n = len(times)
    lines = [f"# Where an MPC step's time goes: {scenario}, daqp, N = 100 ({n} steps; {totals['backend_solves']} backend "
             f"solves, {totals['fast_path_steps']} fast path)", "",
             f"controller.step: median {np.median(times):.1f} us, mean {np.mean(times):.1f} us; "
             f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs", "",
             "| part | calls | median us | us per step |", "|---|---|---|---|"]
    for label, v in records.items():
        if v:
            v = np.asarray(v) / 1e3
            lines.append(f"| {label} | {len(v)} | {np.median(v):.1f} | {v.sum() / n:.1f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, help="steps of the long run (memory; default 100 000, --quick 20 000)")
    ap.add_argument("--case-steps", type=int, help="steps per backend and scenario (default 3000, --quick 1000)")
    ap.add_argument("--slow-case-steps", type=int, help="steps for backends slower than 1 ms a solve (600, --quick 300)")
    ap.add_argument("--case-budget-s", type=float, default=30.0, help="wall-time cap per backend and scenario")
    ap.add_argument("--backends", nargs="*", help="restrict to these backends (or backend/solver)")
    ap.add_argument("--quick", action="store_true", help="short pass")
    ap.add_argument("--json", metavar="PATH", help="write the numbers to PATH")
    ap.add_argument("--budget", metavar="SCENARIO", choices=("rare", "tight", "rare_no_fast_path"),
                    help="time the parts of the DAQP step in SCENARIO instead of the tables")
    args = ap.parse_args(argv)
    if args.budget:
        print(budget(args.budget, args.case_steps or 3000))
        return 0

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
