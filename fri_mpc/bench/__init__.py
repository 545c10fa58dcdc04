"""The benchmark suite: every controller on every scenario, side by side, in one command.

``fri-mpc bench`` runs the matrix (:mod:`.runner`), the disturbance capability
sweep (:mod:`.capability`), the UDE frequency sweep
(:mod:`fri_mpc.ude_response`), the MPC step-time table
(``benchmarks/mpc_step.py``) and, when the ``peers`` extra is installed,
``benchmarks/peers.py``; then writes ``results.json``, ``results.md`` and the
figures (:mod:`.report`).
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
import sys
from functools import partial
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from ..controllers import benchmark_controller_names, controller_names
from ..errors import ConfigError, UnknownNameError
from ..io import write_json
from ..resources import capability_path
from . import report
from .capability import bisect_capability, closed_form_bound_mps2, model_and_sole
from .runner import (
    QUICK_DURATION_S,
    Cell,
    check_cells,
    default_jobs,
    discover_scenarios,
    pool_map,
    run_matrix,
    versions,
)


@dataclass(frozen=True)
class BenchOptions:
    out: Path
    quick: bool = False
    controllers: Sequence[str] | None = None
    scenarios: Sequence[str] | None = None
    jobs: int = 1
    scenario_dir: Path | None = None
    capability: bool = True
    ude_sweep: bool = True
    speed: bool = True
    progress: bool | None = None


def machine_description() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores, {cpu}, Python {platform.python_version()}"


def _bar(label: str, enabled: bool | None):
    from ..cli import Progress

    return Progress(label, enabled=enabled)


def _benchmarks_dir(opts: BenchOptions) -> Path:
    if opts.scenario_dir is not None:
        return Path(opts.scenario_dir).resolve().parent
    from .runner import default_scenario_dir

    return default_scenario_dir().resolve().parent


def run_bench(opts: BenchOptions) -> int:
    """Run the whole suite; returns the process exit code."""
    ctrls = list(opts.controllers) if opts.controllers else benchmark_controller_names()
    for c in ctrls:
        if c not in controller_names():
            raise UnknownNameError("--controllers", c, controller_names())
    scenarios = discover_scenarios(opts.scenario_dir, opts.scenarios)
    overrides: tuple[str, ...] = ()
    if opts.quick:
        overrides = (f"simulation.duration_s={QUICK_DURATION_S}",)
    cells = [Cell(s, c, overrides) for s in scenarios for c in ctrls]
    check_cells(cells)  # every refusal before anything runs
    out = Path(opts.out)
    out.mkdir(parents=True, exist_ok=True)
    header = {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": machine_description(),
        "versions": versions(),
        "quick": opts.quick,
        "controllers": ctrls,
        "scenarios": [s.name for s in scenarios],
    }
    bar = _bar(f"bench: {len(scenarios)} scenarios x {len(ctrls)} controllers", opts.progress)

    finished: list[dict] = []

    def collect(rec, done, total):
        finished.append(rec)
        write_json(out / "results.json", {"header": header, "records": [dict(r, plot=None) for r in finished]})
        bar(done / total)
        if not bar.enabled and opts.progress is None:
            m = rec["metrics"]
            status = f"fell at {m['fall_time_s']:.2f} s" if m["fell"] else "ok"
            print(f"  [{done}/{total}] {rec['scenario']} / {rec['controller']}: {status} ({m['wall_time_s']:.1f} s)",
                  file=sys.stderr, flush=True)

    print(f"bench: {len(cells)} runs ({len(scenarios)} scenarios x {len(ctrls)} controllers), {opts.jobs} job(s)"
          f"{', quick' if opts.quick else ''}; results in {out}/", flush=True)
    result = run_matrix(cells, jobs=opts.jobs, on_record=collect)
    records = result.records
    header["interrupted"] = result.interrupted

    capability = ude_sweep = None
    speed_md = peers_md = None
    if not result.interrupted:
        try:
            if opts.capability:
                capability = _capability(opts, ctrls, out)
            if opts.ude_sweep:
                ude_sweep = _ude_sweep(opts, out)
            if opts.speed and not opts.quick:
                speed_md = _script_table(opts, "mpc_step.py", out)
                peers_md = _script_table(opts, "peers.py", out, optional=True)
            elif opts.speed:
                speed_md = ("The MPC step-time table (`benchmarks/mpc_step.py`) and the peers table are left out of "
                            "`--quick`; run `fri-mpc bench` without it, or the scripts themselves.")
        except KeyboardInterrupt:
            header["interrupted"] = True
    payload = {"header": header, "records": [dict(r, plot=None) for r in records]}
    if capability:
        payload["capability"] = capability
    if ude_sweep:
        payload["ude_sweep"] = ude_sweep
    write_json(out / "results.json", payload)

    for s in scenarios:
        recs = [r for r in records if r["scenario"] == s.name]
        if recs:
            report.plot_fri_overlay(recs, s.name, out / f"{s.name}_fri.png")
            report.plot_cop_grid(recs, s.name, out / f"{s.name}_cop.png")
            if any(r["metrics"]["axes"]["x"]["ude_error_rms_mps2"] is not None for r in recs):
                report.plot_ude_overlay(recs, s.name, out / f"{s.name}_ude.png")
    if records:
        report.plot_step_times(records, ctrls, out / "step_time.png")
    text = report.write_markdown(out / "results.md", records, scenarios, ctrls, header, capability, ude_sweep, speed_md, peers_md)
    summary_start = text.index("## Summary")
    summary_end = text.index("\n## ", summary_start + 5) if "\n## " in text[summary_start + 5:] else len(text)
    print(text[summary_start:summary_end].rstrip())
    print(f"\nwritten {out}/results.md, results.json and the figures")
    if header["interrupted"]:
        print("bench: interrupted; the records already complete are kept", file=sys.stderr)
        return 130
    return 0


def _capability(opts: BenchOptions, ctrls: Sequence[str], out: Path) -> dict:
    path = capability_path()
    params, sole = model_and_sole(path)
    bound = closed_form_bound_mps2(params, sole)
    # quick: the binding instant of d_y = A cos t is t = 0, so 3 s runs see it
    tol = 0.1 if opts.quick else 0.01
    extra = [f"simulation.duration_s={QUICK_DURATION_S}"] if opts.quick else []
    names = list(ctrls) + (["oracle_dcm"] if "oracle_dcm" not in ctrls else [])
    bar = _bar("capability sweep", opts.progress)
    results = {}
    job = partial(bisect_capability, path, low=0.0, high=4.0, tol=tol, overrides=tuple(extra))
    for i, r in enumerate(pool_map(job, names, opts.jobs)):
        results[r.controller] = r
        bar((i + 1) / len(names))
    rows = []
    for c in names:
        r = results[c]
        rows.append({"controller": c, "amplitude_mps2": r.amplitude_mps2, "upper_mps2": r.upper_mps2, "runs": r.runs,
                     "saturated": r.saturated})
    cap = {
        "description": (f"Largest A of d = A (sin t, cos t) survived with the foot flat (no fall, demanded CoP never "
                        f"outside the NAO left sole), rigid foot, from rest at the origin; bisection to {tol} m/s^2. "
                        f"Closed-form bound A_max = y_edge (w2 + 1) = {bound:.4f} m/s^2 (formulation section 7); "
                        f"oracle_dcm knows d exactly and realises it."),
        "bound_mps2": bound,
        "tolerance_mps2": tol,
        "controllers": rows,
    }
    report.plot_capability(cap, out / "capability.png")
    return cap


def _ude_sweep(opts: BenchOptions, out: Path) -> dict:
    import numpy as np

    from ..ude_response import DEFAULT_FILTERS, plot_sweep, simulated_error_amplitude, sweep

    omegas = np.geomspace(0.1, 50.0, 4 if opts.quick else 10)
    res = sweep(DEFAULT_FILTERS, omegas, progress=_bar("UDE frequency sweep", opts.progress))
    plot_sweep(res, out / "ude_sweep.png")
    data = res.as_dict()
    noise_cfg = _benchmarks_dir(opts) / "scenarios" / "sensor_noise.toml"
    rows = []
    for f in DEFAULT_FILTERS:
        row = {"filter": f,
               "error_1": simulated_error_amplitude(f, 1.0)["error_amplitude_mps2"],
               "error_10": simulated_error_amplitude(f, 10.0)["error_amplitude_mps2"],
               "noise": None}
        if noise_cfg.exists():
            from ..build import build_run
            from ..config import load_config
            from ..ude_response import estimator_overrides

            ov = ["controller.name=sfc_ude", *estimator_overrides(f)]
            if opts.quick:
                ov.append(f"simulation.duration_s={QUICK_DURATION_S}")
            _, m = build_run(load_config(noise_cfg, ov)).simulate()
            row["noise"] = max(m["axes"]["x"]["ude_noise_rms_mps2"], m["axes"]["y"]["ude_noise_rms_mps2"])
        rows.append(row)
    data["filter_table"] = rows
    return data


def _script_table(opts: BenchOptions, script: str, out: Path, optional: bool = False) -> str | None:
    """Run ``benchmarks/<script> --json`` and return its Markdown table (None when absent)."""
    path = _benchmarks_dir(opts) / script
    if not path.exists():
        return None
    json_path = out / (Path(script).stem + ".json")
    cmd = [sys.executable, str(path), "--json", str(json_path)]
    if opts.quick:
        cmd.append("--quick")
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        if optional and proc.returncode == 3:  # the optional extra is not installed
            return None
        return f"`{script}` failed (exit {proc.returncode}):\n\n```\n{proc.stderr.strip()[-2000:]}\n```"
    try:
        text = json.loads(json_path.read_text()).get("markdown") or proc.stdout
    except (OSError, ValueError):
        text = proc.stdout
    # the script's own headings sit below results.md's "## Speed" / "## Peers"
    return "\n".join("##" + line if line.startswith("#") else line for line in text.splitlines())


def add_parser(sub) -> None:
    b = sub.add_parser("bench", help="run every controller on every scenario and write results.md")
    b.add_argument("--quick", action="store_true", help=f"shorter runs ({QUICK_DURATION_S:g} s) and coarser sweeps, for smoke use")
    b.add_argument("--out", default="results/bench", metavar="DIR", help="output folder (default results/bench)")
    b.add_argument("--controllers", help="comma-separated controller names (default: all registered)")
    b.add_argument("--scenarios", help="comma-separated scenario names (default: every file in benchmarks/scenarios)")
    b.add_argument("--scenario-dir", help="folder of scenario .toml files")
    b.add_argument("--jobs", type=int, default=default_jobs(), help="worker processes (default: up to 2)")
    b.add_argument("--no-capability", action="store_true", help="skip the disturbance capability sweep")
    b.add_argument("--no-ude-sweep", action="store_true", help="skip the UDE frequency sweep")
    b.add_argument("--no-speed", action="store_true", help="skip the MPC step-time and peers tables")
    b.add_argument("--quiet", action="store_true", help="no progress bars")
    b.set_defaults(func=cmd_bench)


def cmd_bench(args) -> int:
    if args.jobs < 1 or args.jobs > 64:
        raise ConfigError("--jobs", args.jobs, "an integer in [1, 64]")
    split = lambda s: [x.strip() for x in s.split(",") if x.strip()] if s else None  # noqa: E731
    opts = BenchOptions(
        out=Path(args.out),
        quick=args.quick,
        controllers=split(args.controllers),
        scenarios=split(args.scenarios),
        jobs=args.jobs,
        scenario_dir=Path(args.scenario_dir) if args.scenario_dir else None,
        capability=not args.no_capability,
        ude_sweep=not args.no_ude_sweep,
        speed=not args.no_speed,
        progress=False if args.quiet else None,
    )
    return run_bench(opts)
