"""Campaign throughput: tasks per second of the local process pool against Dask, at 1 and 2 workers.

All four engines run the same short tasks (the push scenario of
``configs/campaign_push.toml``, cut to ``--duration`` simulated seconds, the
``sfc`` controller) in one process, one after the other, ``--rounds`` times
interleaved; the best round of each is kept so that load from other
processes counts against no engine in particular. Two figures per engine:

- *warm*: the time to run ``--tasks`` tasks once the engine is up (Dask's
  workers have run one warm-up task each, so they have imported fri-mpc);
- *cold*: the same plus starting the engine and that warm-up.

The Dask overhead is ``local rate / dask rate - 1`` at equal worker counts,
printed as measured with the machine's load average over the run (on a
shared machine it moves with the load: from -23 % to +17.7 % warm at one
worker in the runs of docs/campaigns.md, +58 % at a load of 12-14 on 2
cores). A 100 000-task projection per worker count is
printed from the warm rate and the full-length task time of ``--project``
(if given). Run: ``python benchmarks/campaign_throughput.py [--tasks 200]
[--duration 0.5] [--rounds 2] [--json PATH]``.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CAMPAIGN = """
[campaign]
base = "{base}"
controllers = ["sfc"]
samples = {samples}
seed = 1

[campaign.fixed]
"plant.contact" = "rigid_foot"
"disturbance.random_push_count" = 0
"simulation.duration_s" = {duration!r}
"simulation.transient_s" = 0.1

[campaign.sample]
"disturbance.push_force_N" = {{ uniform = [0.0, 40.0] }}
"disturbance.push_direction_rad" = {{ uniform = [0.0, 6.283185307179586] }}
"disturbance.push_start_s" = {{ uniform = [0.1, {onset_hi!r}] }}
"disturbance.push_duration_s" = {{ uniform = [0.05, 0.1] }}
"model.mass_error_fraction" = {{ uniform = [-0.2, 0.2] }}
"sensor.noise_com_m" = {{ uniform = [0.0, 0.002] }}
"""


def run_engine(kind: str, workers: int, tasks: list[dict]) -> dict:
    from fri_mpc.campaign.engines import DaskEngine, LocalEngine
    from fri_mpc.campaign.task import run_task, validate_record

    t0 = time.perf_counter()
    if kind == "dask":
        eng = DaskEngine(workers=workers)
        eng.start()
        for _ in eng.map(run_task, tasks[:workers]):  # every worker imports fri-mpc once
            pass
    else:
        eng = LocalEngine(workers)
    t1 = time.perf_counter()
    failures = 0
    for i, ok, value in eng.map(run_task, tasks):
        if not ok or validate_record(value, tasks[i])["error"] is not None:
            failures += 1
    t2 = time.perf_counter()
    eng.close()
    return {"engine": kind, "workers": workers, "warm_s": t2 - t1, "cold_s": t2 - t0, "failures": failures,
            "warm_tasks_per_s": len(tasks) / (t2 - t1), "cold_tasks_per_s": len(tasks) / (t2 - t0)}


def main(argv=None) -> int:
    from fri_mpc.arguments import OneLineParser, check_number, check_output_file
    from fri_mpc.errors import ConfigError

    ap = OneLineParser(prog="campaign_throughput.py", description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", type=int, default=200)
    ap.add_argument("--duration", type=float, default=0.5, help="simulated seconds per task")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--json", type=Path, help="write the figures here")
    args = ap.parse_args(argv)

    from fri_mpc.campaign import load_spec, plan_tasks

    try:  # every refusal before an engine starts: one line, exit 2
        check_number("--tasks", args.tasks, 1, 100_000, "an integer")
        check_number("--duration", args.duration, 0.01, 3600.0, "simulated seconds")
        check_number("--rounds", args.rounds, 1, 100, "an integer")
        if args.json is not None:
            check_output_file(args.json)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "throughput.toml"
            path.write_text(CAMPAIGN.format(base=ROOT / "configs" / "push.toml", samples=args.tasks,
                                            duration=args.duration, onset_hi=max(0.11, args.duration / 2)))
            tasks = plan_tasks(load_spec(path))
    except ConfigError as exc:
        print(f"campaign_throughput: {exc}", file=sys.stderr)
        return 2
    best: dict[tuple[str, int], dict] = {}
    for r in range(args.rounds):
        for kind, workers in (("local", 1), ("dask", 1), ("local", 2), ("dask", 2)):
            res = run_engine(kind, workers, tasks)
            print(f"round {r + 1}: {kind:<5} x{workers}: warm {res['warm_tasks_per_s']:6.2f} tasks/s, "
                  f"cold {res['cold_tasks_per_s']:6.2f} tasks/s ({res['failures']} failed)", flush=True)
            key = (kind, workers)
            if key not in best or res["warm_s"] < best[key]["warm_s"]:
                best[key] = res
    print(f"\n{args.tasks} tasks of {args.duration:g} s simulated (sfc), best of {args.rounds} rounds")
    print("| engine | workers | warm tasks/s | cold tasks/s (with start-up) |")
    print("|---|---:|---:|---:|")
    for (kind, workers), res in sorted(best.items(), key=lambda kv: (kv[0][1], kv[0][0] != "local")):
        print(f"| {kind} | {workers} | {res['warm_tasks_per_s']:.2f} | {res['cold_tasks_per_s']:.2f} |")
    summary = {"tasks": args.tasks, "duration_s": args.duration, "rounds": args.rounds,
               "results": [best[k] for k in sorted(best)], "overhead": {}}
    for workers in (1, 2):
        warm = best[("local", workers)]["warm_tasks_per_s"] / best[("dask", workers)]["warm_tasks_per_s"] - 1
        cold = best[("local", workers)]["cold_tasks_per_s"] / best[("dask", workers)]["cold_tasks_per_s"] - 1
        summary["overhead"][workers] = {"warm": warm, "cold": cold}
        print(f"Dask overhead at {workers} worker(s): {100 * warm:+.1f} % warm, {100 * cold:+.1f} % cold")
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    if load is not None:  # the overhead moves with the load of a shared machine: say what it was
        summary["load_average"] = list(load)
        print(f"load average at the end (1, 5, 15 min): {load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f} "
              f"on {os.cpu_count()} cores")
    if args.json:
        args.json.write_text(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
