"""The largest 0.1 s forward pelvis push the standing G1 survives under mpc_ude, ankle-only and stepping, by bisection.

The push of ``configs/g1_push_step.toml`` (0.1 s on the pelvis, forward, at
1 s) is scaled by bisection on its force in [0, ``--high``] N to within
``--tol`` N, with ``[stepping] enabled`` false (ankle-only) and true (one step
where the MPC says), on the humanoid and, beside it, on the LIPM engine with
the same parameters and the same stepping schedule (a massless swing). A run
survives when it does not fall (the plant's falls: pelvis low, a foot
tilted, and the DCM test on the schedule's reach) within ``--duration`` s.
Bisection assumes survival is monotone in the force; a figure is the largest
force the bisection saw survive. ``--set SECTION.KEY=VALUE`` overrides a key
of every run (e.g. ``stepping.max_step_length_m=0.3``). The stepping runs
take the configuration's step policy (``trigger_estimate_weight = 0.5``,
``estimate_in_landing = false``, ``landing_freeze_fraction = 0.6``;
docs/humanoid.md, "Stepping"): ``--set`` them to 1, true and 1 for the LIPM
engine's rule (the estimate everywhere), under which the G1 survives 35 N.

Run: ``python benchmarks/humanoid_step_push.py [--modes ankle step] [--engines humanoid lipm]``
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fri_mpc.bench.bisection import Bracket, bisect_survival, force_table
from fri_mpc.build import build_run
from fri_mpc.config import load_config

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "g1_push_step.toml"
MODES = {"ankle": "false", "step": "true"}


def push_end_s() -> float:
    """The end of the configuration's push, in [s]."""
    d = load_config(CONFIG).disturbance
    return d.push_start_s + d.push_duration_s


def outcome(mode: str, engine: str, force_N: float, duration_s: float, overrides=()) -> dict:
    """``metrics.json`` of one run."""
    cfg = load_config(CONFIG, [f"stepping.enabled={MODES[mode]}", f"plant.engine=\"{engine}\"",
                               f"disturbance.push_force_N={force_N}", f"simulation.duration_s={duration_s}",
                               *overrides])
    _, m = build_run(cfg).simulate()
    return m


def largest_push(mode: str, engine: str, high_N: float, tol_N: float, duration_s: float, overrides=()) -> Bracket:
    """The bracket of the largest push survived, in [N] (``high`` inf: it survived ``high_N``), by the benchmark's one
    bisection rule (fri_mpc.bench.bisection.bisect_survival)."""
    return bisect_survival(lambda f: not outcome(mode, engine, f, duration_s, overrides)["fell"], high_N, tol_N)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", nargs="+", choices=sorted(MODES), default=["ankle", "step"])
    ap.add_argument("--engines", nargs="+", default=["humanoid", "lipm"])
    ap.add_argument("--high", type=float, default=320.0, help="top of the bracket, in [N]")
    ap.add_argument("--tol", type=float, default=5.0, help="bisection tolerance, in [N]")
    end_s = push_end_s()
    ap.add_argument("--duration", type=float, default=3.0, help=f"simulated seconds per run (the push ends at {end_s:g} s)")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override a key")
    args = ap.parse_args(argv)
    return force_table("humanoid_step_push.py", "mode", args.modes, args.engines,
                       lambda mode, engine: largest_push(mode, engine, args.high, args.tol, args.duration, args.set),
                       args.high, args.tol, args.duration, push_end_s=end_s)


if __name__ == "__main__":
    sys.exit(main())
