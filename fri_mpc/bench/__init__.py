"""The benchmark suite: every controller on every scenario, side by side, in one command.

``fri-mpc bench`` runs the matrix (:mod:`.runner`, on a process pool or Dask),
the capability sweeps of every disturbance shape (:mod:`.capability`), the UDE
frequency sweep (:mod:`fri_mpc.ude_response`), the LIPM-vs-MuJoCo section
(:mod:`.engines`), the speed stage (the MPC step-time tables of
:mod:`.speed`, and when the ``peers`` extra is installed
``benchmarks/peers.py``); then writes ``results.json``, ``results.md`` and the
figures (:mod:`.report`).

Every stage shows its progress (:mod:`fri_mpc.progress`: a bar on a terminal,
plain lines otherwise). The output folder is checked before any work. A
benchmark narrowed with ``--controllers`` runs the speed stage only when an
MPC controller is among them (the tables time ``mpc_ude``'s backends) and says
so; ``--no-speed`` skips it.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

from ..controllers import benchmark_controller_names, controller_names
from ..errors import ConfigError, UnknownNameError
from ..io import check_output_dir, prepare_output_dir, write_json
from ..progress import fraction_callback, progress_bar
from . import report
from .capability import closed_form_bound_mps2, model_and_sole
from .runner import (
    QUICK_DURATION_S,
    Cell,
    benchmarks_dir,
    capability_file,
    check_cells,
    default_jobs,
    discover_scenarios,
    run_matrix,
    versions,
)

#: ``progress(done, total, text)`` of the speed stage; ``total`` is None while unknown
StageProgress = Callable[[int, "int | None", str], None]

#: the speed stage: ``stage(out_dir, quick, progress) -> (speed_markdown, peers_markdown)``
SpeedStage = Callable[[Path, bool, StageProgress], "tuple[str | None, str | None]"]

#: the backends the benchmark's speed section times (benchmarks/mpc_step.py times every installed one)
BENCH_SPEED_BACKENDS = ("daqp", "osqp", "qpsolvers", "casadi/qpoases", "casadi/daqp")

#: controllers whose cost the speed tables measure (the MPC step-time table times ``mpc_ude``)
SPEED_CONTROLLERS = ("mpc", "mpc_ude")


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
    engines: bool = True
    progress: bool | None = None
    #: where the scenario matrix runs: "local" (process pool) or "dask" (a loopback LocalCluster)
    engine: str = "local"
    #: the speed stage; None: :func:`package_speed_stage` (the package's tables, then peers if present)
    speed_stage: SpeedStage | None = None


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


def _stage_progress(desc: str, enabled: bool | None, unit: str = "case") -> tuple[StageProgress, Callable[[], None]]:
    """A ``progress(done, total, text)`` for a stage, and its ``close``.

    With a known total it is :func:`fri_mpc.progress.progress_bar`; while the
    total is unknown, a counter: tqdm without a total on a terminal, one plain
    line per report otherwise.
    """
    state: dict = {"bar": None, "t0": time.perf_counter()}
    tty = sys.stderr.isatty() if enabled is None else enabled

    def progress(done: int, total: int | None, text: str) -> None:
        if enabled is False:
            return
        bar = state["bar"]
        if bar is None:
            if total is not None:
                bar = progress_bar(total, desc, enabled=enabled, unit=unit)
            elif tty:
                from tqdm import tqdm

                bar = tqdm(total=None, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True)
            state["bar"] = bar
        if bar is None:  # plain lines, total unknown
            print(f"{desc}: {done} done after {time.perf_counter() - state['t0']:.0f} s; {text}",
                  file=sys.stderr, flush=True)
            return
        if text:
            bar.set_postfix_str(text[:60])
        if done > bar.n:
            bar.update(done - bar.n)

    def close() -> None:
        if state["bar"] is not None:
            state["bar"].close()

    return progress, close


def _speed_applies(opts: BenchOptions, ctrls: Sequence[str]) -> str | None:
    """Why the speed stage is left out of this benchmark, or None when it runs."""
    if not opts.speed:
        return "The speed tables were skipped (`--no-speed`)."
    if opts.quick:
        return ("The MPC step-time table (`benchmarks/mpc_step.py`) and the peers table are left out of "
                "`--quick`; run `fri-mpc bench` without it, or the scripts themselves.")
    if opts.controllers and not any(c in SPEED_CONTROLLERS for c in ctrls):
        return ("The MPC step-time and peers tables time the MPC's backends; no MPC controller is among "
                "`--controllers`, so they were left out.")
    return None


def _check_with_progress(cells: Sequence[Cell], enabled: bool | None, after_s: float = 2.0) -> None:
    """:func:`check_cells`, with a progress bar that appears only once the check has taken ``after_s``.

    A quick check (or a refusal within it) prints nothing but the refusal's
    one line; a slow one (many MPC builds on a loaded machine) shows progress.
    """
    t0 = time.perf_counter()
    state: dict = {"bar": None, "n": 0}

    def checked() -> None:
        state["n"] += 1
        if state["bar"] is None and time.perf_counter() - t0 >= after_s and state["n"] < len(cells):
            state["bar"] = progress_bar(len(cells), "checking the configurations", enabled=enabled, unit="run")
            state["bar"].update(state["n"] - 1)
        if state["bar"] is not None:
            state["bar"].update(1)

    check_cells(cells, on_checked=checked)
    if state["bar"] is not None:
        state["bar"].close()


def run_bench(opts: BenchOptions) -> int:
    """Run the whole suite; returns the process exit code."""
    ctrls = list(opts.controllers) if opts.controllers else benchmark_controller_names()
    for c in ctrls:
        if c not in controller_names():
            raise UnknownNameError("--controllers", c, controller_names())
    scenarios = discover_scenarios(opts.scenario_dir, opts.scenarios)
    # every solve finishes (controller.enforce_deadline defaults to false), so the tables are the same on a loaded
    # machine; the deadline itself is measured by benchmarks/soak.py (late solves are counted: mpc.deadline_overruns)
    overrides: tuple[str, ...] = ()
    if opts.quick:
        overrides += (f"simulation.duration_s={QUICK_DURATION_S}",)
    cells = [Cell(s, c, overrides) for s in scenarios for c in ctrls]
    check_output_dir(opts.out, "--out")  # an impossible --out is refused at once, before the checks below
    _check_with_progress(cells, opts.progress)  # every refusal before anything runs
    out = prepare_output_dir(opts.out, "--out")
    header = {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": machine_description(),
        "versions": versions(),
        "quick": opts.quick,
        "engine": opts.engine,
        "controllers": ctrls,
        "scenarios": [s.name for s in scenarios],
    }
    # on a terminal a bar; otherwise one line per finished run (its outcome is worth the line)
    lines = opts.progress is None and not sys.stderr.isatty()
    bar = progress_bar(len(cells), f"bench: {len(scenarios)} scenarios x {len(ctrls)} controllers",
                       enabled=False if lines else opts.progress, unit="run")

    finished: list[dict] = []

    def collect(rec, done, total):
        finished.append(rec)
        write_json(out / "results.json", {"header": header, "records": [dict(r, plot=None) for r in finished]})
        bar.update(1)
        if lines:
            m = rec["metrics"]
            status = f"fell at {m['fall_time_s']:.2f} s" if m["fell"] else "ok"
            print(f"  [{done}/{total}] {rec['scenario']} / {rec['controller']}: {status} ({m['wall_time_s']:.1f} s)",
                  file=sys.stderr, flush=True)

    skip_speed = _speed_applies(opts, ctrls)
    print(f"bench: {len(cells)} runs ({len(scenarios)} scenarios x {len(ctrls)} controllers), {opts.jobs} job(s)"
          f"{', quick' if opts.quick else ''}; results in {out}/", flush=True)
    if skip_speed is None:
        print("bench: the speed tables (MPC step time per backend, peers) follow the runs and take about two "
              "minutes; --no-speed skips them", flush=True)
    result = run_matrix(cells, jobs=opts.jobs, on_record=collect, engine=opts.engine)
    bar.close()
    records = result.records
    header["interrupted"] = result.interrupted

    capability = ude_sweep = engines = None
    speed_md = peers_md = None
    if not result.interrupted:
        try:
            if opts.capability:
                capability = _capability(opts, ctrls, out)
            if opts.ude_sweep:
                ude_sweep = _ude_sweep(opts, out)
            if opts.engines:
                engines = _engines(opts, scenarios, ctrls, overrides, out)
            if skip_speed is None:
                stage = opts.speed_stage or package_speed_stage(opts.scenario_dir)
                progress, close = _stage_progress("speed tables", opts.progress,
                                                  unit="%" if opts.speed_stage is None else "case")
                try:
                    speed_md, peers_md = stage(out, opts.quick, progress)
                finally:
                    close()
            else:
                speed_md = skip_speed
        except KeyboardInterrupt:
            header["interrupted"] = True
    payload = {"header": header, "records": [dict(r, plot=None) for r in records]}
    if capability:
        payload["capability"] = capability
    payload["dominance"] = _dominance(records)
    if ude_sweep:
        payload["ude_sweep"] = ude_sweep
    if engines:
        payload["engines"] = {k: v for k, v in engines.items() if k != "markdown"}
    write_json(out / "results.json", payload)

    figures = [s for s in scenarios if any(r["scenario"] == s.name for r in records)]
    fig_bar = progress_bar(len(figures) + 1, "figures", enabled=opts.progress, unit="scenario")
    for s in figures:
        recs = [r for r in records if r["scenario"] == s.name]
        report.plot_fri_overlay(recs, s.name, out / f"{s.name}_fri.png")
        report.plot_cop_grid(recs, s.name, out / f"{s.name}_cop.png")
        if any(r["metrics"]["axes"]["x"]["ude_error_rms_mps2"] is not None for r in recs):
            report.plot_ude_overlay(recs, s.name, out / f"{s.name}_ude.png")
        fig_bar.update(1)
    if records:
        report.plot_step_times(records, ctrls, out / "step_time.png")
    fig_bar.update(1)
    fig_bar.close()
    text = report.write_markdown(out / "results.md", records, scenarios, ctrls, header, capability, ude_sweep, speed_md,
                                 peers_md, engines_md=engines["markdown"] if engines else None,
                                 dominance=payload["dominance"])
    summary_start = text.index("## Summary")
    summary_end = text.index("\n## ", summary_start + 5) if "\n## " in text[summary_start + 5:] else len(text)
    print(text[summary_start:summary_end].rstrip())
    print(f"\nwritten {out}/results.md, results.json and the figures")
    if header["interrupted"]:
        print("bench: interrupted; the records already complete are kept", file=sys.stderr)
        return 130
    return 0


def _engines(opts: BenchOptions, scenarios, ctrls: Sequence[str], overrides: Sequence[str], out: Path) -> dict:
    """Every standing scenario on both engines (exact LIPM and MuJoCo), the tilt figure and the speed ratio."""
    from .engines import compare_engines, plot_tilt

    progress = fraction_callback("engines: LIPM vs MuJoCo", enabled=opts.progress)
    result = compare_engines(scenarios, ctrls, jobs=opts.jobs, progress=progress, overrides=overrides,
                             speed=not opts.quick)
    if plot_tilt(result["records"], out / "engines_tilt.png"):
        result["markdown"] += "\n![foot tilt on MuJoCo](engines_tilt.png)\n"
    return result


def _capability(opts: BenchOptions, ctrls: Sequence[str], out: Path) -> dict:
    """The capability sweeps on every robot: each disturbance shape beside its closed-form bound and the oracle.

    Then the paper's shape on the NAO on MuJoCo (with the engines section).
    """
    from .capability import ROBOTS, SWEEPS, sweep_robots
    from .engines import capability_on_mujoco

    paths = {r.name: capability_file(opts.scenario_dir, r.file_stem) for r in ROBOTS}
    models = {name: model_and_sole(path) for name, path in paths.items()}
    params, sole = models["nao"]
    bound = closed_form_bound_mps2(params, sole)
    # quick: 3 s runs (every sweep binds within its first second) and coarser bisections. The tolerance is absolute
    # and the same on every robot: the smallest bound (HRP-4's constant push along y, 0.82 m/s^2) still reads to 1.2 %
    tol = 0.1 if opts.quick else 0.01
    extra = [f"simulation.duration_s={QUICK_DURATION_S}"] if opts.quick else []
    names = list(ctrls) + (["oracle_dcm"] if "oracle_dcm" not in ctrls else [])
    progress = fraction_callback("capability sweeps", enabled=opts.progress)
    records = sweep_robots([(r.name, paths[r.name], ()) for r in ROBOTS], names, tuple(SWEEPS), tol=tol,
                           overrides=tuple(extra), jobs=opts.jobs, progress=lambda f, label: progress(f))
    rows = [{"controller": r["controller"], "amplitude_mps2": r["amplitude_mps2"], "upper_mps2": r["upper_mps2"],
             "runs": r["runs"], "saturated": r["saturated"]}
            for r in records if r["sweep"] == "sine" and r["robot"] == "nao"]
    robots = []
    for r in ROBOTS:
        p, s = models[r.name]
        v = s.vertices_m
        robots.append({"robot": r.name, "label": r.label, "file": paths[r.name].name, "source": r.source,
                       "mass_kg": p.mass_kg, "com_height_m": p.com_height_m, "omega2_per_s2": p.omega2,
                       "sole_vertices_m": v.tolist(),
                       "sole_x_m": [float(v[:, 0].min()), float(v[:, 0].max())],
                       "sole_y_m": [float(v[:, 1].min()), float(v[:, 1].max())]})
    cap = {
        "description": (f"Largest A of each disturbance shape survived with the foot flat (no fall, demanded CoP never "
                        f"outside the sole), rigid foot, from rest at the origin; bisection to {tol} m/s^2 "
                        f"on [0, 2 x bound]. Closed-form bounds from the DCM integral (docs/formulation.md, section 9 "
                        f"(Capture bounds)): for the paper's shape on the NAO left sole A_max = y_edge (w2 + 1) = "
                        f"{bound:.4f} m/s^2; oracle_dcm knows d(t) for the whole run and realises the physical limit."),
        "bound_mps2": bound,
        "tolerance_mps2": tol,
        "controllers": rows,
        "robots": robots,
        "sweeps": records,
    }
    report.plot_capability(cap, out / "capability.png")
    if opts.engines:
        mj = capability_on_mujoco(names, jobs=opts.jobs, tol=tol, overrides=extra,
                                  progress=fraction_callback("capability on MuJoCo", enabled=opts.progress))
        cap["mujoco"] = mj
    return cap


def _dominance(records: Sequence[dict]) -> dict:
    """Per scenario: does mpc_ude survive flat-footed everything another (non-oracle) controller survives?"""
    from .capability import dominance

    survived: dict[str, dict[str, bool]] = {}
    for r in records:
        m = r["metrics"]
        out_m = m["support"]["cop_outside_max_m"]
        survived.setdefault(r["scenario"], {})[r["controller"]] = (not m["fell"]) and (out_m is None or out_m <= 1e-6)
    return dominance(survived)


def _ude_sweep(opts: BenchOptions, out: Path) -> dict:
    import numpy as np

    from ..ude_response import DEFAULT_FILTERS, plot_sweep, simulated_error_amplitude, sweep

    omegas = np.geomspace(0.1, 50.0, 4 if opts.quick else 10)
    res = sweep(DEFAULT_FILTERS, omegas, progress=fraction_callback("UDE frequency sweep", enabled=opts.progress))
    plot_sweep(res, out / "ude_sweep.png")
    data = res.as_dict()
    noise_cfg = discover_scenarios(opts.scenario_dir, None)
    noise_path = next((s.path for s in noise_cfg if s.name == "sensor_noise"), None)
    rows = []
    bar = progress_bar(len(DEFAULT_FILTERS), "UDE filter table", enabled=opts.progress, unit="filter")
    for f in DEFAULT_FILTERS:
        row = {"filter": f,
               "error_1": simulated_error_amplitude(f, 1.0)["error_amplitude_mps2"],
               "error_10": simulated_error_amplitude(f, 10.0)["error_amplitude_mps2"],
               "noise": None}
        if noise_path is not None:
            from ..build import build_run
            from ..config import load_config
            from ..ude_response import estimator_overrides

            ov = ["controller.name=sfc_ude", *estimator_overrides(f)]
            if opts.quick:
                ov.append(f"simulation.duration_s={QUICK_DURATION_S}")
            _, m = build_run(load_config(noise_path, ov)).simulate()
            row["noise"] = max(m["axes"]["x"]["ude_noise_rms_mps2"], m["axes"]["y"]["ude_noise_rms_mps2"])
        rows.append(row)
        bar.update(1)
    bar.close()
    data["filter_table"] = rows
    return data


def package_speed_stage(scenario_dir: Path | None = None) -> SpeedStage:
    """The speed stage of an installed package: :func:`fri_mpc.bench.speed.speed_tables`, then peers if present.

    The MPC step-time tables run in this process (``mpc_step.json`` beside
    results.json); the peers table (qpmpc, do-mpc) is a repository script with
    its own extra and is left out when the script or the extra is missing.
    """
    bdir = benchmarks_dir(scenario_dir)

    def stage(out: Path, quick: bool, progress: StageProgress) -> tuple[str | None, str | None]:
        from . import speed

        steps = 100  # percent

        def tick(fraction: float, label: str) -> None:
            progress(int(round(fraction * steps)), steps, label)

        # every direct backend, and CasADi's two fastest plugins on a short budget: a CasADi conic call sets its
        # solver up again over every row (tens of ms a step; README, "The CasADi route"), and its osqp plugin
        # takes seconds on the active case; benchmarks/mpc_step.py times them all
        result = speed.speed_tables(quick=quick, backends=list(BENCH_SPEED_BACKENDS), case_budget_s=5.0, progress=tick)
        write_json(out / "mpc_step.json", {"records": result.records, "markdown": result.markdown})
        md = "\n".join("##" + line if line.startswith("#") else line for line in result.markdown.splitlines())
        peers = _script_table(bdir / "peers.py", out, quick, progress, optional=True)
        return md, peers

    return stage


def _script_table(path: Path, out: Path, quick: bool, progress: StageProgress, optional: bool = False) -> str | None:
    """Run ``<script> --json`` (its stderr lines as progress) and return its Markdown table (None when absent)."""
    if not path.exists():
        return None
    script = path.name
    json_path = out / (path.stem + ".json")
    cmd = [sys.executable, str(path), "--json", str(json_path)]
    if quick:
        cmd.append("--quick")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    tail: list[str] = []
    done = 0
    stdout_parts: list[str] = []
    reader = threading.Thread(target=lambda: stdout_parts.append(proc.stdout.read()), daemon=True)
    reader.start()
    try:
        for line in proc.stderr:
            line = line.rstrip()
            if not line:
                continue
            tail = (tail + [line])[-40:]
            done += 1
            progress(done, None, f"{script}: {' '.join(line.split())}")
        proc.wait()
    except BaseException:
        proc.kill()
        raise
    reader.join()
    stdout = "".join(stdout_parts)
    if proc.returncode != 0:
        if optional and proc.returncode == 3:  # the optional extra is not installed
            return None
        err = "\n".join(tail)[-2000:]
        return f"`{script}` failed (exit {proc.returncode}):\n\n```\n{err}\n```"
    try:
        text = json.loads(json_path.read_text()).get("markdown") or stdout
    except (OSError, ValueError):
        text = stdout
    # the script's own headings sit below results.md's "## Speed" / "## Peers"
    return "\n".join("##" + line if line.startswith("#") else line for line in text.splitlines())


def add_parser(sub) -> None:
    b = sub.add_parser("bench", help="run every controller on every scenario and write results.md")
    b.add_argument("--quick", action="store_true",
                   help=f"shorter runs ({QUICK_DURATION_S:g} s), coarser sweeps, no speed tables: for smoke use")
    b.add_argument("--out", default="results/bench", metavar="DIR", help="output folder (default results/bench)")
    b.add_argument("--controllers",
                   help="comma-separated controller names (default: " + ", ".join(benchmark_controller_names())
                        + "; also registered: " + (", ".join(sorted(set(controller_names()) - set(benchmark_controller_names()))) or "none")
                        + ", which the capability sweep always includes as the reference)")
    b.add_argument("--scenarios", help="comma-separated scenario names (default: every packaged scenario)")
    b.add_argument("--scenario-dir", help="folder of scenario .toml files (default: the packaged ones)")
    b.add_argument("--jobs", type=int, default=default_jobs(), help="worker processes (default: up to 2)")
    b.add_argument("--no-capability", action="store_true", help="skip the disturbance capability sweep")
    b.add_argument("--no-ude-sweep", action="store_true", help="skip the UDE frequency sweep")
    b.add_argument("--no-engines", action="store_true", help="skip the LIPM-vs-MuJoCo section")
    b.add_argument("--engine", choices=("local", "dask"), default="local",
                   help="where the scenario matrix runs: a local process pool (default) or a loopback Dask cluster "
                        "of --jobs workers")
    b.add_argument("--no-speed", action="store_true",
                   help="skip the MPC step-time and peers tables (about two minutes; also left out by --quick and "
                        "when --controllers names no MPC controller)")
    b.add_argument("--quiet", action="store_true", help="no progress bars or lines")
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
        engines=not args.no_engines,
        engine=args.engine,
        speed=not args.no_speed,
        progress=False if args.quiet else None,
    )
    return run_bench(opts)
