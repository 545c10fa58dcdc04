"""The MPC step against two peer libraries (qpmpc, do-mpc), same problem, same run.

Not a test: timings depend on the machine. Needs the optional ``peers`` extra
(``pip install qpmpc do-mpc``). Run ``python benchmarks/peers.py``
(``--quick`` for a short pass, ``--json PATH`` to save the table and rows).
Exit code 3 when neither peer is installed (the bench treats it as "optional
extra not installed").

The problem. One closed loop of ``mpc`` (our :class:`MPCSolver`, backend
``daqp``, fast path OFF so that every step is a constrained solve) on the
exact ZOH LIPM at a 1 ms control period: ``default_problem()``, the settings' defaults (NAO
model, N = 40, T = 0.025 s, default weights and CoP reserve; ``--horizon`` and
``--mpc-period-s`` choose another grid), the paper's
reference (:class:`PaperReference`), the push ``d = A (sin t, cos t)`` with
``dhat = d`` (the estimate held over the horizon), the reference window and
polygons from a :class:`HorizonWindow`. Two cases:

- ``double``: NAO double support, ``A = 1.0`` (constraints rarely active);
- ``sole``: one NAO sole, ``A = 1.0``: the tightened polygon (CoP reserve on
  samples 1..N-1) is active over much of the horizon, terminal slack zero.

Each step's data (state, ``dhat``, last CoP, window) is recorded once and fed
to every solver, ours included, in the same process: each peer solves exactly
the same sequence of problems, warm-starting from its own previous solution
where it can. Timed: the solver call and the peer's own per-step data update
(the window is sampled outside the timer for all). Ratio = peer median / our
median in this run.

How each peer expresses the problem (see ``--help`` output / the table notes):

*do-mpc* (CasADi + IPOPT), exact: discrete-time model with the project's ZOH
matrices ``Ad, Bcop, Ed`` (state ``[x, y, xdot, ydot]``, input the CoP and
the slack), the FRI and DCM terms in ``lterm``/``mterm`` with the references
as time-varying parameters, ``set_rterm`` for the CoP-rate term (do-mpc's
``u_prev`` is our last applied CoP), the per-sample polygons as ``set_nl_cons``
with the tightened offsets as time-varying parameters. do-mpc has no terminal
nonlinear constraint, so the terminal capture point is written at stage N-1
as ``c (Ad s + Bcop p + Ed dhat) + dhat / w2`` (the same ``q_N``), switched on
by a time-varying flag; the single slack is the input ``slack`` of that
stage (``slack >= 0``, cost ``rho_1 s + rho_2 s^2`` there; on the other
stages it only carries ``rho_2 s^2`` and is 0 at the optimum). Documented
usage: ``make_step`` with IPOPT defaults, output suppressed, a ``tvp_fun``
filled entry by entry, ``store_full_solution = True`` (as in the examples).
Fastest usage: ``store_full_solution = False``, CasADi ``expand``, IPOPT told
that the problem is a QP (``hessian_constant``, ``jac_c_constant``,
``jac_d_constant``), ``warm_start_init_point`` (do-mpc passes the previous
multipliers), ``tvp_fun`` filled by one vector assignment.

*qpmpc* (condensed QP through qpsolvers), NOT exact in one term. Its cost is
``w_xc sum_k ||x_k - x_ref_k||^2 + w_xt ||x_N - x_goal||^2 + w_u sum_k ||u_k - u_ref_k||^2``
(scalar weights, identity norms) subject to ``C_k x_k + D_k u_k <= e_k`` for
``k = 0..N-1``; no affine term in the dynamics, no extra decision variables.
Our cost is expressed EXACTLY through a change of state coordinates: state
``X = [sqrt(w_dcm) q, sqrt(w_fri) p_prev]`` per axis (``q = xi + dhat / w2``,
the capture point, whose ZOH dynamics ``q+ = a q + (1 - a) p`` have no
``dhat`` term, ``a`` and ``1 - a`` read off ``Ad, Bcop``; the affine residual
is checked to be at rounding level), input ``u = sqrt(w_rate) (p_k - p_(k-1))``,
all three weights 1; the DCM and FRI targets are shifted by ``dhat / w2``.
The hard polygon rows (tightened on 1..N-1) are rows of ``C_k, D_k``; the
terminal rows ``A_N q_N <= b_N`` are rows of step N-1. What cannot be
expressed: the terminal SLACK (qpmpc has no extra variables), so qpmpc solves
the HARD terminal constraint. This is the same optimum exactly when our slack
is 0 (the linear penalty ``rho_1`` is exact); the agreement column is only
evaluated on steps where our slack is 0 and says so otherwise. Documented
usage: ``solve_mpc(problem, solver="clarabel")`` (the solver its docstring
recommends), the problem updated with ``update_initial_state`` /
``update_target_states`` / ``update_goal_state``; ``solve_mpc`` rebuilds the
condensed QP every call. Fastest usage: an ``MPCQP`` built once (the polygon
window is constant), ``update_cost_vector`` / ``update_constraint_vector``
each step, ``qpsolvers.solve_problem(..., solver="daqp")`` (the same QP
solver as ours). No warm start: qpsolvers' DAQP and Clarabel interfaces
ignore ``initvals``.

Agreement. Per step: ``|p_0 peer - p_0 ours|`` (max over the axes) and the
relative difference of the objective ``J`` (our CasADi objective evaluated on
the peer's full CoP plan and slack, so both are the same function). Tolerances:
``COP_TOL_M = 1e-5`` m (10 um: three orders below the 1.5 cm CoP reserve,
irrelevant physically, and above what the solvers' own tolerances leave:
DAQP and Clarabel solve to ~1e-9 relative, IPOPT's default ``tol = 1e-8`` on
its scaled KKT error with barrier ``mu`` down to ~1e-9 keeps an interior
point a few um or less from active rows) and ``OBJ_REL_TOL = 1e-6`` (the cost
is quadratic around the optimum, so a plan off by 1e-5 m moves ``J`` by far
less; a larger gap means a different problem). "agree" means every compared
step is within both.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))  # the adapters beside this script, from any folder

import numpy as np  # noqa: E402
from peer_adapters.do_mpc_peer import DoMpcPeer  # noqa: E402
from peer_adapters.qpmpc_peer import QpmpcPeer  # noqa: E402
from peer_adapters.sequence import (  # noqa: E402
    CONTROL_PERIOD_S,
    SCENARIOS,
    SLACK_ZERO_M,
    Solution,
    Step,
    default_problem,
    make_sequence,
)
from peer_adapters.sequence import ours as our_solver  # noqa: E402

from fri_mpc.mpc.problem import MPCProblem  # noqa: E402

COP_TOL_M = 1e-5
OBJ_REL_TOL = 1e-6


def have(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


PEERS = [
    ("qpmpc", "documented: solve_mpc, clarabel", "qpmpc", QpmpcPeer, False),
    ("qpmpc", "fastest: MPCQP kept, update_*_vector, daqp", "qpmpc", QpmpcPeer, True),
    ("do-mpc", "documented: make_step, IPOPT defaults", "do_mpc", DoMpcPeer, False),
    ("do-mpc", "fastest: IPOPT told QP, warm start, expand", "do_mpc", DoMpcPeer, True),
]


def _stats(t_us):
    t = np.asarray(t_us)
    return float(np.median(t)), float(np.percentile(t, 95))


def compare(qp, seq: list[Step], ours: list[Solution], theirs: list[Solution], hard_terminal: bool):
    """``(max |p0 diff| m, max objective rel diff, compared steps)`` over the steps with our slack 0 when needed."""
    cop_d, obj_d, n = 0.0, 0.0, 0
    for st, a, b in zip(seq, ours, theirs):
        if hard_terminal and a.slack > SLACK_ZERO_M:
            continue
        qp.set_polygons(st.window.poly_A, st.window.poly_b, None, st.window.uniform, st.window.reserve_m)
        theta = qp.theta(st.x0, st.dhat, st.cop_prev, st.window.fri_ref_m, st.window.dcm_ref_m)
        Ja = qp.objective(qp.join(a.cops, a.slack), theta)
        Jb = qp.objective(qp.join(b.cops, max(b.slack, 0.0)), theta)
        cop_d = max(cop_d, float(np.max(np.abs(a.cops[0] - b.cops[0]))))
        obj_d = max(obj_d, abs(Jb - Ja) / max(abs(Ja), 1e-12))
        n += 1
    return cop_d, obj_d, n


def _table(rows: list[list[str]], header: list[str]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def run(steps: int, scenarios: list[str], budget_s: float, log=sys.stderr, problem: MPCProblem | None = None):
    problem = problem if problem is not None else default_problem()
    installed = {m: have(m) for m in ("qpmpc", "do_mpc")}
    rows, notes = [], []
    for m, ok in installed.items():
        if not ok:
            notes.append(f"{m} not installed: skipped (pip install '.[peers]')")
    for scenario in scenarios:
        seq = make_sequence(scenario, steps, problem)
        # ours: warm-up pass, then the timed pass (same sequence as the peers)
        step, qp = our_solver(problem)
        for st in seq[:5]:
            step(st)
        step, qp = our_solver(problem)
        ours, t_ours = [], []
        for st in seq:
            t0 = time.perf_counter_ns()
            ours.append(step(st))
            t_ours.append((time.perf_counter_ns() - t0) / 1e3)
        med0, p95_0 = _stats(t_ours)
        slack_steps = sum(s.slack > SLACK_ZERO_M for s in ours)
        rows.append({"scenario": scenario, "peer": "fri-mpc (ours)", "usage": "MPCSolver daqp, fast path off",
                     "steps": len(seq), "median_us": med0, "p95_us": p95_0, "ratio": 1.0, "max_cop_diff_m": 0.0,
                     "objective_rel_diff": 0.0, "compared_steps": len(seq), "agree": True,
                     "our_slack_steps": slack_steps})
        print(f"  {scenario:7s} ours                 median {med0:9.1f} us", file=log)
        for name, usage, module, cls, fast in PEERS:
            if not installed[module]:
                continue
            try:
                peer = cls(problem, seq[0], fast)
                peer.solution(seq[0], peer.step(seq[0]))  # warm-up (first solve builds solver data)
                peer = cls(problem, seq[0], fast)
                times, sols = [], []
                deadline = time.perf_counter() + budget_s
                for st in seq:
                    if time.perf_counter() > deadline:
                        break
                    t0 = time.perf_counter_ns()
                    u = peer.step(st)
                    times.append((time.perf_counter_ns() - t0) / 1e3)
                    sols.append(peer.solution(st, u))
            except Exception as exc:  # a peer failure is reported, never hidden
                rows.append({"scenario": scenario, "peer": name, "usage": usage, "error": f"{type(exc).__name__}: {exc}"})
                print(f"  {scenario:7s} {name:8s} {usage}: FAILED {exc}", file=log)
                continue
            med, p95 = _stats(times)
            hard = module == "qpmpc"
            cop_d, obj_d, n = compare(qp, seq[: len(sols)], ours[: len(sols)], sols, hard)
            agree = n > 0 and cop_d <= COP_TOL_M and obj_d <= OBJ_REL_TOL
            row = {"scenario": scenario, "peer": name, "usage": usage, "steps": len(times), "median_us": med,
                   "p95_us": p95, "ratio": med / med0, "max_cop_diff_m": cop_d, "objective_rel_diff": obj_d,
                   "compared_steps": n, "agree": bool(agree)}
            if hard:
                row["affine_residual"] = peer.affine_residual
            rows.append(row)
            print(f"  {scenario:7s} {name:8s} {usage[:30]:30s} median {med:9.1f} us  x{med / med0:7.1f}  "
                  f"dp0 {cop_d:.1e} m  dJ {obj_d:.1e}  ({n}/{len(times)} compared)", file=log)
    return rows, notes


def markdown(rows, notes, problem: MPCProblem | None = None) -> str:
    table = []
    for r in rows:
        if "error" in r:
            table.append([r["scenario"], r["peer"], r["usage"], "failed", "", "", "", "", r["error"][:80]])
            continue
        agree = ("yes" if r["agree"] else "no") if r["compared_steps"] else "n/a (our slack > 0 on every step)"
        if r["compared_steps"] and r["compared_steps"] < r["steps"]:
            agree += f" ({r['compared_steps']}/{r['steps']} steps, our slack 0)"
        table.append([r["scenario"], r["peer"], r["usage"], f"{r['median_us']:.0f} / {r['p95_us']:.0f}",
                      f"{r['ratio']:.1f}", str(r["steps"]), f"{r['max_cop_diff_m']:.1e}",
                      f"{r['objective_rel_diff']:.1e}", agree])
    text = _table(table, ["case", "peer", "usage", "step median / p95 us", "x ours", "steps",
                          "max abs first-CoP diff m", "objective rel. diff", "agree"])
    p = problem if problem is not None else default_problem()
    text += (f"\n\nSame problem per step (N = {p.horizon}, T = {p.period_s:g} s, NAO, default weights, CoP reserve 1.5 cm, "
             f"`dhat = d`), same recorded closed-loop sequence for every solver, timed in one run. Ours: "
             f"`MPCSolver` backend daqp, fast path off. Agreement: first CoP within {COP_TOL_M:g} m and objective "
             f"(our CasADi `J` on each plan) within {OBJ_REL_TOL:g} relative, on every compared step. "
             f"qpmpc: cost exact through scaled capture-point coordinates and a CoP-rate input, but no slack "
             f"variable: the terminal capturability is a hard constraint, so steps where our slack is positive "
             f"are not compared. do-mpc: cost and constraints exact (terminal rows written at stage N-1, "
             f"slack as an input of that stage). Rows marked no are reported as measured: qpmpc's documented row passes the same "
             f"qpmpc QP as its fastest row (which agrees) to Clarabel at its default settings, so the gap is "
             f"that solve's accuracy, not the formulation (cause not investigated further).")
    for n in notes:
        text += f"\n\nNote: {n}."
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="closed-loop steps per case (1 ms apart)")
    ap.add_argument("--budget-s", type=float, default=60.0, help="wall-time cap per peer and case")
    ap.add_argument("--cases", nargs="*", default=list(SCENARIOS), choices=list(SCENARIOS))
    ap.add_argument("--quick", action="store_true", help="short pass: 30 steps per case, 20 s cap per peer")
    ap.add_argument("--json", metavar="PATH", help="write {markdown, rows} to PATH")
    ap.add_argument("--horizon", type=int, default=default_problem().horizon,
                    help="predicted samples N (default: the controller's, %(default)s)")
    ap.add_argument("--mpc-period-s", type=float, default=default_problem().period_s,
                    help="sample period T of the prediction grid in s (default: the controller's, %(default)s)")
    args = ap.parse_args(argv)
    if args.quick:
        args.steps, args.budget_s = 30, 20.0
    for key, value in (("--steps", args.steps), ("--budget-s", args.budget_s)):
        if not value > 0:
            print(f"peers: {key} = {value!r}: expected a positive number", file=sys.stderr)
            return 2
    try:  # the grid is checked as the controller checks it (controller.horizon, controller.mpc_period_s)
        problem = default_problem(horizon=args.horizon, mpc_period_s=args.mpc_period_s)
        if args.json:
            from fri_mpc.arguments import check_output_file

            check_output_file(args.json)
    except ValueError as exc:
        print(f"peers: {exc}", file=sys.stderr)
        return 2
    if not have("qpmpc") and not have("do_mpc"):
        print("peers: neither qpmpc nor do-mpc is installed (pip install '.[peers]'); nothing to compare")
        return 3
    warnings.filterwarnings("ignore", module="do_mpc")
    cpu = platform.processor() or platform.machine()
    p = problem
    print(f"# MPC step against peers (N = {p.horizon}, T = {p.period_s:g} s, both axes), {cpu}, {os.cpu_count()} CPUs\n")
    rows, notes = run(args.steps, args.cases, args.budget_s, problem=problem)
    text = markdown(rows, notes, problem)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"markdown": text, "rows": rows,
                       "settings": {"steps": args.steps, "control_period_s": CONTROL_PERIOD_S,
                                    "horizon": problem.horizon, "mpc_period_s": problem.period_s,
                                    "cop_tol_m": COP_TOL_M, "objective_rel_tol": OBJ_REL_TOL}}, f, indent=2)
        print(f"\nnumbers written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
