"""Cost of one simulated run: the real-time factor of ``simulate()`` per controller.

A campaign's cost is this cost times the number of runs, so it is measured
here, as a benchmark (never in a timed unit test). Each case is one full run
of the configuration (10 s simulated unless a fall ends it), repeated
``--repeats`` times, each repeat in a fresh process after one untimed warm-up
run (as a campaign worker runs task after task); the table gives the median and the best
wall time and the real-time factor ``simulated time / wall time``.

``--baseline DIR`` times the same cases, in the same run, with the package
found in DIR (another checkout, e.g. a ``git worktree`` of an older commit) in
a subprocess, and prints the speed-up ratio: both are measured on the same
machine under the same load.

    python benchmarks/sim_speed.py                   # this checkout
    python benchmarks/sim_speed.py --baseline ../old # and an older one beside it
    python benchmarks/sim_speed.py --json out.json   # the records, for a script

Exit code 2 with one line on a bad argument.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

#: (config, controller): the paper scenario with the paper's controller, and the MPC where it stands for 10 s
#: (on one sole, the ``paper`` config, the MPC falls at 0.43 s: the paper's disturbance is beyond that sole;
#: ``paper_unbounded`` is the paper's own setting, without a foot, and ``paper_double_support`` the same
#: disturbance on two rigid soles, where the MPC's constraints bind)
CASES = (
    ("paper", "sfc_ude"),
    ("paper", "sfc"),
    ("paper_unbounded", "mpc_ude"),
    ("paper_double_support", "sfc_ude"),
    ("paper_double_support", "mpc_ude"),
    ("walk", "mpc_ude"),
)

_CHILD = r"""
import json, sys, time
from pathlib import Path
from fri_mpc.config import load_config
from fri_mpc.build import build_run
ROOT = Path(sys.argv[1])
cases = json.loads(sys.argv[2]); repeats = int(sys.argv[3])
out = []
for cfg, ctrl in cases:
    path = ROOT / "configs" / f"{cfg}.toml"
    if not path.exists():
        path = ROOT / "benchmarks" / "scenarios" / f"{cfg}.toml"
    walls = []
    build_run(load_config(path, [f"controller.name={ctrl}"])).simulate()  # warm-up: imports, caches (untimed)
    for _ in range(repeats):
        run = build_run(load_config(path, [f"controller.name={ctrl}"]))
        t0 = time.perf_counter()
        log, m = run.simulate()
        walls.append(time.perf_counter() - t0)
    out.append({"config": cfg, "controller": ctrl, "walls_s": walls, "simulated_s": float(m["simulated_time_s"]),
                "fell": bool(m["fell"])})
print(json.dumps(out))
"""


def measure(root: Path, cases, repeats: int) -> list[dict]:
    """Time ``cases`` with the package of checkout ``root`` (in a subprocess, so two checkouts never mix)."""
    env = dict(os.environ, PYTHONPATH=str(root))
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(root), json.dumps(cases), str(repeats)],
                          capture_output=True, text=True, env=env, cwd=root)
    if proc.returncode != 0:
        raise RuntimeError(f"timing {root} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout)


def _merge(records) -> dict:
    """One case's records of several single-repeat measurements, as one record with all their wall times."""
    first = records[0]
    return dict(first, walls_s=[w for r in records for w in r["walls_s"]])


def _row(rec: dict) -> dict:
    med, best = statistics.median(rec["walls_s"]), min(rec["walls_s"])
    return dict(rec, median_s=med, best_s=best, realtime_factor=rec["simulated_s"] / med)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=3, help="runs per case (default 3)")
    p.add_argument("--baseline", metavar="DIR", help="a checkout of another version to time in the same run")
    p.add_argument("--json", metavar="FILE", help="write the records as JSON")
    args = p.parse_args(argv)
    if not 1 <= args.repeats <= 100:
        print(f"sim_speed: --repeats = {args.repeats}: expected an integer in [1, 100]", file=sys.stderr)
        return 2
    here = Path(__file__).resolve().parents[1]
    from fri_mpc.errors import ConfigError
    from fri_mpc.paths import path_kind

    base = Path(args.baseline).resolve() if args.baseline else None
    try:
        checkout = base is None or path_kind(base / "fri_mpc" / "__init__.py", "--baseline") == "file"
    except ConfigError as exc:
        print(f"sim_speed: {exc}", file=sys.stderr)
        return 2
    if not checkout:
        print(f"sim_speed: --baseline = {args.baseline!r}: expected a checkout of fri-mpc (a folder with fri_mpc/)",
              file=sys.stderr)
        return 2
    if args.json:
        from fri_mpc.arguments import check_output_file
        from fri_mpc.errors import ConfigError

        try:
            check_output_file(args.json)
        except ConfigError as exc:
            print(f"sim_speed: {exc}", file=sys.stderr)
            return 2
    t0 = time.perf_counter()
    print(f"timing {len(CASES)} cases x {args.repeats} runs{' on both checkouts' if base else ''} ...", file=sys.stderr)
    # the repeats of the two checkouts alternate, so that a change of the machine's load hits both alike
    now_runs, old_runs = [], []
    for _ in range(args.repeats):
        now_runs.append(measure(here, CASES, 1))
        if base is not None:
            old_runs.append(measure(base, CASES, 1))
    now = [_row(_merge(recs)) for recs in zip(*now_runs)]
    old = [_row(_merge(recs)) for recs in zip(*old_runs)] if base else None
    lines = ["| config | controller | simulated [s] | median wall [s] | best wall [s] | real-time factor |"
             + (" baseline factor | speed-up |" if old else ""),
             "|---|---|---|---|---|---|" + ("---|---|" if old else "")]
    for i, r in enumerate(now):
        line = (f"| {r['config']} | {r['controller']} | {r['simulated_s']:.2f}{' (fell)' if r['fell'] else ''} | "
                f"{r['median_s']:.3f} | {r['best_s']:.3f} | {r['realtime_factor']:.1f}x |")
        if old:
            o = old[i]
            line += f" {o['realtime_factor']:.1f}x | {o['median_s'] / r['median_s']:.2f}x |"
        lines.append(line)
    text = "\n".join(lines)
    print(text)
    print(f"({time.perf_counter() - t0:.0f} s; machine load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    if args.json:
        Path(args.json).write_text(json.dumps({"records": now, "baseline": old, "markdown": text}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
