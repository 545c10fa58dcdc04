"""The G1 walks beside the exact LIPM on the same plans: FRI error, slip, landings, the LIPM residual, speed.

For ``g1_walk`` and ``g1_walk_turn`` (configs/) under ``sfc_ude``,
``preview_ude`` and ``mpc_ude``, each configuration runs twice through the
project's build and simulator: on ``plant.engine = "humanoid"`` (the G1 on
MuJoCo under the whole-body QP) and on ``plant.engine = "lipm"`` (the exact
LIPM of the G1's mass and CoM height), the same footstep plan, support
polygons and controller. Printed per run (a markdown table): whether it fell,
the FRI tracking error's RMS over the error window (the norm of both axes,
in [mm]), the ratio of the G1's to the LIPM's, the largest stance slip and
landing error, early and late landings, the LIPM residual's and the UDE
error's RMS [m/s^2], and the real-time factor (simulated over wall time,
building included). Target: ``mpc_ude`` within 3x the LIPM's FRI RMS.

Run: ``python benchmarks/humanoid_walk.py [--configs ...] [--controllers ...] [--json PATH]``
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from fri_mpc.bench.walking import walk_record
from fri_mpc.config import load_config
from fri_mpc.errors import ConfigError
from fri_mpc.resources import find_config


def run_one(config: str, controller: str, engine: str, overrides=()) -> dict:
    """One run's record (fri_mpc.bench.walking.walk_record, without the paths) and its real-time factor,
    building included."""
    t0 = time.perf_counter()
    rec = walk_record(config.removesuffix(".toml"), controller, engine, overrides, paths=False)
    rec["rtf"] = rec["simulated_time_s"] / (time.perf_counter() - t0)
    return rec


def _f(v, scale=1.0, fmt="{:.2f}") -> str:
    return "-" if v is None else fmt.format(v * scale)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", nargs="+", default=["g1_walk.toml", "g1_walk_turn.toml"], help="configs/ files")
    ap.add_argument("--controllers", nargs="+", default=["sfc_ude", "preview_ude", "mpc_ude"], help="controllers")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an override for every run")
    ap.add_argument("--json", type=Path, help="also write the rows to this file")
    args = ap.parse_args(argv)
    for config in args.configs:  # refused before any run: a missing configuration, a bad override
        path = find_config(config.removesuffix(".toml"))
        if path is None:
            print(f"humanoid_walk.py: --configs {config!r}: expected a packaged configuration (configs/), e.g. "
                  "g1_walk.toml", file=sys.stderr)
            return 2
        try:
            for controller in args.controllers:
                load_config(path, [f"controller.name={controller}", *args.set])
        except ConfigError as exc:
            print(f"humanoid_walk.py: {exc}", file=sys.stderr)
            return 2
    rows = []
    print("| config | controller | G1 fell | FRI RMS G1 [mm] | FRI RMS LIPM [mm] | ratio | slip max [mm] | "
          "landing err max [mm] | early/late | steps | residual RMS [m/s^2] | UDE err RMS [m/s^2] | RTF G1 |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for config in args.configs:
        for controller in args.controllers:
            try:
                g1 = run_one(config, controller, "humanoid", args.set)
                lipm = run_one(config, controller, "lipm", args.set)
            except ConfigError as exc:
                print(f"humanoid_walk.py: {exc}", file=sys.stderr)
                return 2
            rows += [g1, lipm]
            ratio = g1["fri_rms_m"] / lipm["fri_rms_m"] if lipm["fri_rms_m"] > 0 else float("nan")
            w = g1.get("walking") or {}
            print(f"| {config[:-5]} | {controller} | {'yes' if g1['fell'] else 'no'}"
                  f"{'' if not lipm['fell'] else ' (LIPM fell)'} | {_f(g1['fri_rms_m'], 1e3)} | "
                  f"{_f(lipm['fri_rms_m'], 1e3)} | {ratio:.2f} | {_f(w.get('slip_max_m'), 1e3, '{:.3f}')} | "
                  f"{_f(w.get('landing_error_max_m'), 1e3, '{:.3f}')} | "
                  f"{w.get('early_landings', '-')}/{w.get('late_landings', '-')} | "
                  f"{w.get('steps_landed', '-')}/{w.get('steps_planned', '-')} | "
                  f"{_f(g1.get('lipm_residual_rms_mps2'), 1, '{:.3f}')} | "
                  f"{_f(g1.get('ude_error_rms_mps2'), 1, '{:.3f}')} | {g1['rtf']:.2f} |", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
