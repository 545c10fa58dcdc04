"""Long-run soak: ten minutes of simulated walking with random pushes at 1 kHz.

Prints, at regular intervals, the resident memory (it must stay flat), the
drift of the disturbance estimate (the mean of ``d - dhat`` over each
interval: the UDE integrates velocity and must not wander), and at the end
the controller's fault and solver counters, which must account for every
event. A benchmark script, not a test: ``python benchmarks/soak.py
[--controller NAME] [--minutes M] [--gc on|off|freeze] [--json PATH]``.

Where the tail comes from (an MPC controller): every step's MPC time is
recorded with what happened in it (fast path or backend solve, a new polygon
window, a new DAQP workspace, solver iterations) and every pause of CPython's
cyclic garbage collector (``gc.callbacks``) with the step it fell in; the
steps over 0.5 ms are then broken down by cause. ``--gc on`` (the default)
is the simulator's own policy: it moves what exists before its loop to the
permanent generation (``gc.freeze()``, see ``fri_mpc/simulation.py``), so a
full collection walks only what the loop made. ``--gc off`` runs the loop
with the collector disabled and ``--gc freeze`` also collects and freezes
once more after the loop's first step (from the progress callback, outside
any step's timing), for comparison. The
process's CPU time over the run against its wall time shows how much of the
run the OS gave to other processes.
"""

from __future__ import annotations

import gc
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


class StepDiagnostics:
    """Per MPC step: its time and what happened in it; per GC pause: its length and step (preallocated)."""

    def __init__(self, controller, steps: int) -> None:
        self.solver = getattr(controller, "solver", None)
        self.n = 0
        self.step_us = np.full(steps, np.nan)
        self.flags = np.full(steps, 0, dtype=np.int8)  # 1 fast path, 2 new window, 4 new workspace
        self.iters = np.full(steps, -1, dtype=np.int32)
        self.gc = []  # (step, generation, pause in us): a few hundred over a soak
        self._gc_start = 0
        gc.callbacks.append(self._on_gc)
        if self.solver is not None and hasattr(self.solver, "solve_step"):
            self._wrap()

    def _wrap(self) -> None:
        solver, inner = self.solver, self.solver.solve_step

        def solve_step(*a, **k):
            version, model = solver.qp.G_version, getattr(solver.backend, "_model", None)
            t = time.perf_counter_ns()
            plan = inner(*a, **k)
            i = self.n
            if i < len(self.step_us):
                self.step_us[i] = (time.perf_counter_ns() - t) / 1e3
                self.flags[i] = (plan.fast_path * 1 + (solver.qp.G_version != version) * 2
                                 + (getattr(solver.backend, "_model", None) is not model) * 4)
                self.iters[i] = plan.iterations
            self.n = i + 1
            return plan

        solver.solve_step = solve_step

    def _on_gc(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._gc_start = time.perf_counter_ns()
        else:
            self.gc.append((self.n, info.get("generation", -1), (time.perf_counter_ns() - self._gc_start) / 1e3))

    def close(self) -> None:
        if self._on_gc in gc.callbacks:
            gc.callbacks.remove(self._on_gc)

    def summary(self) -> dict:
        n = min(self.n, len(self.step_us))
        t, f, it = self.step_us[:n], self.flags[:n], self.iters[:n]
        slow = np.flatnonzero(t > 500.0)
        gc_steps = {s for s, _, _ in self.gc}
        pauses = np.array([p for _, _, p in self.gc]) if self.gc else np.zeros(0)
        gens = {}
        for _, g, _ in self.gc:
            gens[g] = gens.get(g, 0) + 1
        back = slow[(f[slow] & 1) == 0]
        return {
            "steps": int(n),
            "over_500us": int(len(slow)),
            "with_gc": int(sum(1 for s in slow if s in gc_steps)),
            "window_change": int(np.count_nonzero(f[slow] & 2)),
            "new_workspace": int(np.count_nonzero(f[slow] & 4)),
            "fast_path": int(np.count_nonzero(f[slow] & 1)),
            "backend": int(len(back)),
            "iterations_median": float(np.median(it[back])) if len(back) else 0.0,
            "gc_pauses": len(self.gc),
            "gc_total_ms": float(pauses.sum() / 1e3),
            "gc_max_us": float(pauses.max()) if len(pauses) else 0.0,
            "gc_over_500us": int(np.count_nonzero(pauses > 500.0)),
            "gc_by_generation": gens,
            "gc_over_500us_at": [(int(st), int(g), round(float(p), 1)) for st, g, p in self.gc if p > 500.0][:20],
        }


def drift_line(drift, simulated_s: float) -> str:
    """The estimate-drift line: the largest per-window mean of ``d - dhat`` and the real span it covers.

    Windows are one minute long, the last one shorter: a 0.5 min run has one window of 30 s, not "1 minutes".
    """
    d = np.abs(np.array(drift))
    n = len(drift)
    return (f"estimate drift: |mean(d - dhat)| per window of up to 1 min, largest {d.max():.2e} m/s^2 "
            f"(x, y; {n} window{'' if n == 1 else 's'} over {simulated_s:.4g} s = {simulated_s / 60:.4g} min)")


def main(argv=None) -> int:
    from fri_mpc.arguments import OneLineParser, check_number, check_output_file
    from fri_mpc.build import build_run
    from fri_mpc.config import load_config
    from fri_mpc.controllers.registry import controller_names
    from fri_mpc.errors import ConfigError

    ap = OneLineParser(prog="soak.py", description=__doc__.splitlines()[0])
    default = "mpc_ude" if "mpc_ude" in controller_names() else "sfc_ude"  # the registry imports lazily
    ap.add_argument("--controller", default=default)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--gc", choices=("on", "off", "freeze"), default="on",
                    help="CPython's cyclic collector during the loop: on (default: the simulator freezes what exists "
                         "before its loop), off, or freeze (collect and freeze again after the first step)")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--stepping", action="store_true",
                    help="push recovery by stepping instead of walking: see stepping_soak()")
    ap.add_argument("--rebuild", action="store_true",
                    help="with --stepping: build a new controller for every push (default: one controller for the "
                         "whole soak, reset before each push, as a robot keeps its controller)")
    ap.add_argument("--no-deadline", action="store_true",
                    help="with --stepping: let every solve finish (controller.enforce_deadline = false); late "
                         "steps are then counted as deadline overruns instead of misses")
    args = ap.parse_args(argv)
    if args.stepping:
        return stepping_soak(args)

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
        "controller.enforce_deadline=true",  # the robot's timing: a late solve is abandoned and counted as a miss
    ]
    try:  # every refusal before the loop: one line, exit 2
        check_number("--minutes", args.minutes, 0.1, 60.0, "minutes")  # simulation.duration_s is at most 3600 s
        if args.json is not None:
            check_output_file(args.json)
        run = build_run(load_config(ROOT / "configs" / "walk.toml", overrides))
    except ConfigError as exc:
        print(f"soak: {exc}", file=sys.stderr)
        return 2
    diag = StepDiagnostics(run.controller, int(round(duration / 1e-3)) + 2)
    samples = []
    if args.gc == "off":
        gc.disable()
    frozen = []
    t0 = time.perf_counter()
    cpu0 = time.process_time()

    def progress(frac: float) -> None:
        if args.gc == "freeze" and not frozen:  # the loop's first step: everything the run built is set up
            gc.collect()
            gc.freeze()
            frozen.append(True)
        samples.append((frac, time.perf_counter() - t0, rss_mib()))
        if len(samples) % 10 == 0 or frac >= 1.0:
            print(f"  {100 * frac:5.1f} %  wall {samples[-1][1]:7.1f} s  RSS {samples[-1][2]:7.1f} MiB", flush=True)

    print(f"soak: {args.controller}, {duration:.0f} s simulated walking ({n_steps} steps), "
          f"{int(duration // 10)} random pushes, rigid feet, 1 kHz control")
    log, metrics = run.simulate(progress)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    gc.enable()
    if frozen:
        gc.unfreeze()
    diag.close()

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
        "gc_mode": args.gc,
        "cpu_share_of_wall": cpu / wall,
        "tail": diag.summary(),
    }
    print(f"simulated {out['simulated_s']:.0f} s in {wall:.0f} s wall (x{out['real_time_factor']:.1f} real time); "
          f"fell: {out['fell']}")
    if rss:
        print(f"RSS: {rss[0]:.1f} MiB after 1 %, {rss[-1]:.1f} MiB at the end, peak {max(rss):.1f} MiB "
              f"(growth {rss[-1] - rss[0]:+.1f} MiB over the run)")
    if drift:
        print(drift_line(drift, out["simulated_s"]))
    print(f"faults: {out['faults']}")
    if out["mpc"]:
        mp = out["mpc"]
        su = mp["solve_us"]
        steps = int(round(out["simulated_s"] / 1e-3)) + 1
        print(f"MPC: solver-failure fallbacks {mp['fallback_steps']}, deadline misses {mp['deadline_misses']} "
              f"({100 * mp['deadline_misses'] / steps:.4f} % of {steps} steps, deadline {1e3 * mp['deadline_s']:g} ms), "
              f"slack steps {mp['slack_steps']}")
        print(f"  solve wall us: median {su['median']:.1f}, p99 {su['p99']:.1f}, p99.9 {mp['solve_p99_9_us']:.1f}, "
              f"max {su['max']:.0f}; over 0.5 ms {100 * mp['solve_share_over_500us']:.3f} %, "
              f"over 1 ms {100 * mp['solve_share_over_1ms']:.3f} %")
        tail = out["tail"]
        print(f"  steps over 0.5 ms: {tail['over_500us']} ({tail['with_gc']} with a GC pause, {tail['window_change']} with a "
              f"new polygon window, {tail['new_workspace']} with a new DAQP workspace, {tail['backend']} backend solves, "
              f"{tail['fast_path']} fast path); iterations of their backend solves: median {tail['iterations_median']}")
        print(f"  GC (--gc {args.gc}): {tail['gc_pauses']} pauses, total {tail['gc_total_ms']:.1f} ms, "
              f"max {tail['gc_max_us']:.0f} us, {tail['gc_over_500us']} over 0.5 ms (by generation {tail['gc_by_generation']}; "
              f"(step, generation, us) of those: {tail['gc_over_500us_at']})")
        print(f"  process CPU time / wall time over the run: {out['cpu_share_of_wall']:.3f}")
        print(f"  load average during the run: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} CPUs")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return 0


def stepping_soak(args) -> int:
    """``--stepping``: the stepping MPC step against the 1 ms deadline, on pushes that need a step.

    The stepping scenarios stand on one sole and take one step, so the soak is
    a sequence of 1.5 s runs of benchmarks/scenarios/capability/g1_stepping.toml
    (``--controller``: mpc_ude by default, or mpc), each from rest
    with one 0.1 s push 0.2 s in, forward or sideways at random, of a size drawn
    between 1.1 x the 0-step bound (the ankle alone cannot take it) and 0.85 x
    the 1-step bound (the stepping MPC reaches 0.93-0.97 of it), restarting after
    each recovery. One controller serves the whole soak (reset before each
    push, as a robot keeps its controller; ``--rebuild``: a new one per push,
    whose first solves then set up its workspaces inside the loop). The
    deadline is enforced as in the walking soak (``controller.enforce_deadline
    = true``: a late solve is abandoned, the last plan applied, the step
    counted as a miss; ``--no-deadline``: every solve finishes, a late one is
    an overrun). Every controller step is timed in wall time and in the
    thread's CPU time (what the OS gave this thread: the fair figure on a
    shared machine); the steps that solved a stepping QP, and the touchdown
    steps (the ankle-only MPC's first on the new double support: a new polygon
    window), are reported apart. ``--minutes`` is simulated time over all runs.
    """
    import dataclasses

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from stepping_capability import DIRECTIONS, ROBOTS, bounds_mps2

    from fri_mpc.build import build_disturbance, build_plant, build_run, check_plant
    from fri_mpc.config import load_config

    run_s, push_start_s, push_s = 1.5, 0.2, 0.1
    n_runs = max(1, int(round(60.0 * args.minutes / run_s)))
    rng = np.random.default_rng(2026)
    bounds = {d: bounds_mps2(ROBOTS["g1"], u) for d, u in DIRECTIONS.items()}
    wall, cpu, stepped, landed = [], [], [], []
    falls = steps_taken = qp_failures = 0
    counts = dict.fromkeys(("deadline_misses", "deadline_overruns", "fallback_steps"), 0)
    qp_counts = dict.fromkeys(("deadline_misses", "deadline_overruns"), 0)
    enforce = not args.no_deadline
    print(f"soak --stepping: {args.controller}, {n_runs} runs of {run_s} s (G1 on one sole, one step each), "
          f"pushes 1.1 x the 0-step to 0.85 x the 1-step bound; deadline {'enforced' if enforce else 'not enforced'}, "
          f"{'a new controller per push' if args.rebuild else 'one controller for the soak'}")
    if args.gc == "off":
        gc.disable()
    t_start = time.perf_counter()
    base = timed = None
    for i in range(n_runs):
        dname = "forward" if rng.random() < 0.5 else "sideways"
        b = bounds[dname]
        A = rng.uniform(1.1 * b[0], 0.85 * b[1])
        u = DIRECTIONS[dname]
        cfg = load_config(ROBOTS["g1"], [
            f"controller.name={args.controller}", f"simulation.duration_s={run_s}",
            f"controller.enforce_deadline={'true' if enforce else 'false'}",
            f"disturbance.pulse_mps2=[{A * u[0]!r}, {A * u[1]!r}]", f"disturbance.pulse_start_s={push_start_s}",
            f"disturbance.pulse_duration_s={push_s}"])
        if base is None or args.rebuild:
            run = base = build_run(cfg)
            timed = None
        else:  # the same support and controller; this push's disturbance, and a plant that feels it
            dist = build_disturbance(cfg, base.params)
            plant = build_plant(cfg, check_plant(cfg), base.params, dist, base.support)
            run = dataclasses.replace(base, config=cfg, disturbance=dist, plant=plant)
        ctrl = run.controller
        if timed is None:
            inner = ctrl.step

            def timed(meas, inner=inner, ctrl=ctrl):
                solves, swinging = ctrl.step_qp_solves, ctrl._touchdown_s is not None
                c0, t0 = time.thread_time_ns(), time.perf_counter_ns()
                out = inner(meas)
                wall.append((time.perf_counter_ns() - t0) / 1e3)
                cpu.append((time.thread_time_ns() - c0) / 1e3)
                stepped.append(ctrl.step_qp_solves != solves or (swinging and ctrl._touchdown_s is not None))
                landed.append(swinging and ctrl._touchdown_s is None)  # the ankle-only MPC's first on the new support
                return out

            ctrl.step = timed
        _, metrics = run.simulate()
        falls += bool(metrics["fell"])
        steps_taken += len(metrics["steps"]["taken"])
        mp = metrics["mpc"]
        qp_failures += mp["stepping_qp"]["failures"]
        for key in counts:
            counts[key] += mp[key]
        for key in qp_counts:
            qp_counts[key] += mp["stepping_qp"][key]
        if (i + 1) % 10 == 0 or i + 1 == n_runs:
            print(f"  {i + 1}/{n_runs} runs, wall {time.perf_counter() - t_start:.0f} s", flush=True)
    gc.enable()
    wall_a, cpu_a, on = np.array(wall), np.array(cpu), np.array(stepped)
    n_steps = len(wall_a)
    out = {"controller": args.controller, "runs": n_runs, "falls": falls, "steps_taken": steps_taken,
           "stepping_qp_failures": qp_failures, "deadline_enforced": enforce, "rebuild": bool(args.rebuild),
           "controller_steps": n_steps, **counts, "stepping_qp": qp_counts,
           "load_average_1min": os.getloadavg()[0]}
    print(f"{n_runs} runs: {falls} falls, {steps_taken} steps taken, {qp_failures} stepping-QP failures")
    print(f"deadline (1 ms, {'enforced' if enforce else 'not enforced'}): misses {counts['deadline_misses']} "
          f"({qp_counts['deadline_misses']} of them stepping QPs), overruns {counts['deadline_overruns']} "
          f"({qp_counts['deadline_overruns']} stepping QPs), solver-failure fallbacks {counts['fallback_steps']}; "
          f"of {n_steps} controller steps ({100 * (counts['deadline_misses'] + counts['deadline_overruns']) / n_steps:.4f} %)")
    touch = np.array(landed)
    for label, sel in (("steps with a stepping QP", on), ("touchdown steps", touch),
                       ("all other steps", ~on & ~touch), ("all controller steps", np.ones_like(on))):
        for clock, v in (("wall", wall_a[sel]), ("CPU", cpu_a[sel])):
            row = {"steps": int(len(v)), "median_us": float(np.median(v)), "p99_us": float(np.percentile(v, 99)),
                   "p99_9_us": float(np.percentile(v, 99.9)), "max_us": float(v.max()),
                   "over_1ms": int(np.count_nonzero(v > 1000.0))}
            out[f"{label}, {clock}"] = row
            print(f"  {label:25s} {clock:4s} us: median {row['median_us']:6.1f}, p99 {row['p99_us']:7.1f}, "
                  f"p99.9 {row['p99_9_us']:7.1f}, max {row['max_us']:7.0f}; over 1 ms "
                  f"{row['over_1ms']} of {row['steps']} ({100 * row['over_1ms'] / row['steps']:.3f} %)")
    print(f"  load average during the run: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} CPUs")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
