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

``--split-probe`` measures, on the active case (``tight``), what solving the
two axes as separate QPs would give (not used by the controller): each axis
keeps its own slack, and the pair is the exact optimum of the joint QP when at
most one axis needs slack and the other's terminal rows are inactive (or,
with no slack on either, when ``e^{w N T}`` times the sum of the terminal
multipliers stays below ``rho_1``): KKT of the joint QP then holds with the
per-axis multipliers. It prints how often that holds, the largest CoP
difference to the joint solve, and DAQP's update + solve time of the pair
against the joint QP on the same recorded steps.
"""

from __future__ import annotations

import json
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: BLAS threads only add jitter here

from fri_mpc.arguments import OneLineParser, check_number, check_output_file  # noqa: E402
from fri_mpc.bench.speed import backend_pairs, speed_tables  # noqa: E402
from fri_mpc.errors import ConfigError  # noqa: E402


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
    timed(estimation.LIPMDisturbanceEstimator, "update_values", "UDE update")  # what Controller.step calls
    timed(estimation.LIPMDisturbanceEstimator, "hold_values", "UDE hold")
    daqp_.daqp = type("daqp", (), {"Model": Model})
    try:
        times, totals, _ = speed.closed_loop("daqp", "daqp", scenario, steps)
    finally:
        daqp_.daqp = real
    if totals["fallback_steps"]:
        raise RuntimeError(f"{totals['fallback_steps']} solver failures while timing: the timing wrappers broke a solve")
    n = len(times)
    lines = [f"# Where an MPC step's time goes: {scenario}, daqp, N = {speed.HORIZON}, T = {speed.PERIOD_S:g} s ({n} steps; {totals['backend_solves']} backend "
             f"solves, {totals['fast_path_steps']} fast path)", "",
             f"controller.step: median {np.median(times):.1f} us, mean {np.mean(times):.1f} us; "
             f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs", "",
             "| part | calls | median us | us per step |", "|---|---|---|---|"]
    for label, v in records.items():
        if v:
            v = np.asarray(v) / 1e3
            lines.append(f"| {label} | {len(v)} | {np.median(v):.1f} | {v.sum() / n:.1f} |")
    return "\n".join(lines)


def split_probe(steps: int) -> str:
    """Per-axis DAQP solves of the recorded ``tight`` steps against the joint solve (see the module docstring)."""
    import time

    import daqp
    import numpy as np

    from fri_mpc.bench import speed
    from fri_mpc.mpc.backends import daqp_

    recorded, inner = [], daqp_.DAQPBackend.solve

    def record(self, update, warm=None):
        res = inner(self, update, warm)
        recorded.append((update.g.copy(), update.h.copy(), self._lb.copy(), self._ub.copy(), res.z, self))
        return res

    daqp_.DAQPBackend.solve = record
    try:
        speed.closed_loop("daqp", "daqp", "tight", steps)
    finally:
        daqp_.DAQPBackend.solve = inner
    backend = recorded[0][5]
    st = backend.structure
    N, R, n, growth, cq, rho1 = st.horizon, st.rows, st.n, st.terminal_growth, st._cq, st._g_slack
    A_N = backend._cons.poly_A[N]
    term = np.flatnonzero(np.any(A_N != 0.0, axis=1))
    if np.any(np.all(A_N[term] != 0.0, axis=1)):
        return "split probe: the terminal polygon has a diagonal edge; the axes do not separate"
    inf = daqp_.DAQP_INF
    H_axis = np.zeros((N + 1, N + 1))
    H_axis[:N, :N], H_axis[N, N] = st.H[:N, :N], st.H[2 * N, 2 * N]
    rows = [np.array([r for r in term if A_N[r, 1 - a] == 0.0]) for a in (0, 1)]
    G_axis = []
    for a in (0, 1):
        Ga = np.zeros((len(rows[a]), N + 1))
        Ga[:, :N] = A_N[rows[a], a][:, None] * cq
        Ga[:, N] = -growth
        G_axis.append(Ga)
    G_joint = np.zeros((len(term), n))
    G_joint[:, :N] = A_N[term, 0][:, None] * cq
    G_joint[:, N : 2 * N] = A_N[term, 1][:, None] * cq
    G_joint[:, 2 * N] = -growth
    models, joint = [None, None], None
    exact = both = 0
    diffs, t_pair, t_joint = [], [], []
    for g, h, lb, ub, z, _ in recorded:
        if z is None:
            continue
        sol, dt = [], 0
        for a in (0, 1):
            ga = np.concatenate([g[a * N : (a + 1) * N], [g[2 * N]]])
            bu = np.concatenate([np.minimum(ub[a * N : (a + 1) * N], inf), [inf], h[N * R + rows[a]]])
            bl = np.concatenate([np.maximum(lb[a * N : (a + 1) * N], -inf), [0.0], np.full(len(rows[a]), -inf)])
            t = time.perf_counter_ns()
            if models[a] is None:
                models[a] = daqp.Model()
                models[a].setup(H_axis.copy(), ga, G_axis[a].copy(), bu, bl)
            else:
                models[a].update(f=ga, bupper=bu, blower=bl)
            x, _, _, info = models[a].solve()
            dt += time.perf_counter_ns() - t
            sol.append((np.array(x), np.array(info["lam"][N + 1 :])))
        t_pair.append(dt)
        bu = np.concatenate([np.minimum(ub, inf), h[N * R + term]])
        bl = np.concatenate([np.maximum(lb, -inf), np.full(len(term), -inf)])
        t = time.perf_counter_ns()
        if joint is None:
            joint = daqp.Model()
            joint.setup(np.array(st.H), g, G_joint.copy(), bu, bl)
        else:
            joint.update(f=g, bupper=bu, blower=bl)
        joint.solve()
        t_joint.append(time.perf_counter_ns() - t)
        (xx, lx), (xy, ly) = sol
        sx, sy = xx[N], xy[N]
        if sx > 0 and sy > 0:
            both += 1
            ok = False
        elif sx > 0 or sy > 0:
            ok = not np.any(ly if sx > 0 else lx)
        else:
            ok = growth * (np.abs(lx).sum() + np.abs(ly).sum()) <= rho1
        if ok:
            exact += 1
            diffs.append(max(np.abs(xx[:N] - z[:N]).max(), np.abs(xy[:N] - z[N : 2 * N]).max()))
    total = len(t_pair)
    return (f"split probe (tight, {total} recorded backend steps): the per-axis pair is the joint optimum on {exact} "
            f"({100 * exact / total:.0f} %); both axes needing slack on {both}; largest CoP difference to the joint "
            f"solve {max(diffs) if diffs else float('nan'):.1e} m; DAQP update + solve median: pair "
            f"{np.median(t_pair) / 1e3:.1f} us, joint {np.median(t_joint) / 1e3:.1f} us (same steps, same run)")


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="mpc_step.py", description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, help="steps of the long run (memory; default 100 000, --quick 20 000)")
    ap.add_argument("--case-steps", type=int, help="steps per backend and scenario (default 3000, --quick 1000)")
    ap.add_argument("--slow-case-steps", type=int, help="steps for backends slower than 1 ms a solve (600, --quick 300)")
    ap.add_argument("--case-budget-s", type=float, default=30.0, help="wall-time cap per backend and scenario")
    ap.add_argument("--backends", nargs="*", help="restrict to these backends (or backend/solver)")
    ap.add_argument("--quick", action="store_true", help="short pass")
    ap.add_argument("--json", metavar="PATH", help="write the numbers to PATH")
    ap.add_argument("--budget", metavar="SCENARIO", choices=("rare", "tight", "rare_no_fast_path"),
                    help="time the parts of the DAQP step in SCENARIO instead of the tables")
    ap.add_argument("--split-probe", action="store_true",
                    help="what per-axis QPs would give on the active case (how often exact, DAQP time)")
    args = ap.parse_args(argv)
    try:  # every refusal before any timing: one line, exit 2
        for key, value in (("--steps", args.steps), ("--case-steps", args.case_steps),
                           ("--slow-case-steps", args.slow_case_steps)):
            if value is not None:
                check_number(key, value, 1, 10_000_000, "an integer")
        check_number("--case-budget-s", args.case_budget_s, 0.01, 86_400.0, "seconds")
        installed = [f"{b}/{s}" for b, s in backend_pairs(None)]
        for name in args.backends or ():
            if not backend_pairs([name]):
                raise ConfigError("--backends", name, "an installed backend or backend/solver: " + ", ".join(installed))
        if args.json:
            check_output_file(args.json)
    except ConfigError as exc:
        print(f"mpc_step: {exc}", file=sys.stderr)
        return 2
    if args.split_probe:
        print(split_probe(args.case_steps or 2000))
        return 0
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
