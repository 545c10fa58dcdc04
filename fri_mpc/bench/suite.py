"""The benchmark suite in one call: :func:`run_bench` runs the matrix, then the stages, then the report.

The output folder is checked before any work and cleared of an earlier
bench's files (:func:`clear_earlier_bench`); every stage shows its progress
(:mod:`fri_mpc.progress`).
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Callable, Sequence

from ..controllers import benchmark_controller_names, controller_names
from ..errors import UnknownNameError
from ..io import check_output_dir, prepare_output_dir, write_json
from ..progress import progress_bar
from . import figures, report
from .humanoid import CLIP_FILES
from .options import BenchOptions, StageProgress
from .runner import QUICK_DURATION_S, Cell, check_cells, discover_scenarios, pool_map, run_matrix, versions
from .stages import (
    REPRODUCIBLE,
    SPEED_CONTROLLERS,
    _capability,
    _capability_on_mujoco,
    _dominance,
    _engines,
    _humanoid,
    _stepping,
    _ude_sweep,
    package_speed_stage,
)
from .stagetime import StageClock

#: the files a bench writes under fixed names (the per-scenario figures follow :data:`SCENARIO_FIGURES`)
BENCH_FILES = ("results.json", "results.md", "mpc_step.json", "peers.json", "step_time.png", "capability.png",
               "ude_sweep.png", "engines_tilt.png", "stepping.png", "humanoid_capability.png", "humanoid_walk.png",
               *CLIP_FILES)

#: the per-scenario figures, ``<scenario><suffix>``
SCENARIO_FIGURES = ("_fri.png", "_cop.png", "_ude.png")


def clear_earlier_bench(out: Path) -> list[str]:
    """Remove what an earlier bench wrote into ``out``, so no old figure sits beside a new, smaller report.

    Only a folder holding ``results.json`` (an earlier bench) is cleared, and
    only of the bench's own files: the fixed names of :data:`BENCH_FILES` and
    the per-scenario figures of the scenarios that ``results.json`` names (or
    any ``*_fri.png``, ``*_cop.png``, ``*_ude.png`` when it names none).
    Returns the names removed, sorted.
    """
    earlier = out / "results.json"
    if not earlier.is_file():
        return []
    try:
        scenarios = json.loads(earlier.read_text()).get("header", {}).get("scenarios") or None
    except (OSError, ValueError, AttributeError):
        scenarios = None
    names = set(BENCH_FILES)
    for f in out.iterdir():
        if scenarios is None:
            if f.name.endswith(SCENARIO_FIGURES):
                names.add(f.name)
        else:
            names.update(f"{s}{suffix}" for s in scenarios for suffix in SCENARIO_FIGURES)
            break
    removed = []
    for name in sorted(names):
        f = out / name
        if f.is_file():
            f.unlink()
            removed.append(name)
    return removed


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
        if total is not None:
            done = min(done, total)  # a bar never passes 100 %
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


def _draw_scenario(job: tuple) -> str:
    """The figures of one scenario (FRI overlay, CoP grid, UDE overlay); module-level for a worker process."""
    recs, name, out = job
    figures.plot_fri_overlay(recs, name, out / f"{name}_fri.png")
    figures.plot_cop_grid(recs, name, out / f"{name}_cop.png")
    if any(r["metrics"]["axes"]["x"]["ude_error_rms_mps2"] is not None for r in recs):
        figures.plot_ude_overlay(recs, name, out / f"{name}_ude.png")
    return name


def run_bench(opts: BenchOptions) -> int:
    """Run the whole suite; returns the process exit code."""
    ctrls = list(opts.controllers) if opts.controllers else benchmark_controller_names()
    for c in ctrls:
        if c not in controller_names():
            raise UnknownNameError("--controllers", c, controller_names())
    scenarios = discover_scenarios(opts.scenario_dir, opts.scenarios)
    # every solve finishes, so the tables are reproducible on a loaded machine; the deadline itself is measured
    # by the speed tables and benchmarks/soak.py (late solves are still counted: mpc.deadline_overruns)
    overrides: tuple[str, ...] = (REPRODUCIBLE,)
    if opts.quick:
        overrides += (f"simulation.duration_s={QUICK_DURATION_S}",)
    cells = [Cell(s, c, overrides) for s in scenarios for c in ctrls]
    check_output_dir(opts.out, "--out")  # an impossible --out is refused at once, before the checks below
    clock = StageClock(echo=opts.progress is not False)
    with clock.stage("checks"):
        _check_with_progress(cells, opts.progress)  # every refusal before anything runs
    out = prepare_output_dir(opts.out, "--out")
    removed = clear_earlier_bench(out)
    if removed:
        print(f"bench: removed {len(removed)} files of an earlier bench from {out}/ ({', '.join(removed[:4])}"
              f"{', ...' if len(removed) > 4 else ''})", flush=True)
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
    with clock.stage("matrix"):
        result = run_matrix(cells, jobs=opts.jobs, on_record=collect, engine=opts.engine)
        bar.close()
    records = result.records
    header["interrupted"] = result.interrupted

    capability = ude_sweep = engines = stepping = humanoid = None
    speed_md = peers_md = None
    if not result.interrupted:
        try:
            if opts.capability:
                with clock.stage("capability"):
                    capability = _capability(opts, ctrls, out)
                if opts.engines:
                    with clock.stage("capability_mujoco"):
                        capability["mujoco"] = _capability_on_mujoco(opts, ctrls)
                if opts.stepping:
                    with clock.stage("stepping"):
                        stepping = _stepping(opts, out)
            if opts.capability and opts.humanoid:
                with clock.stage("humanoid"):
                    humanoid = _humanoid(opts, ctrls, out)
            if opts.ude_sweep:
                with clock.stage("ude_sweep"):
                    ude_sweep = _ude_sweep(opts, out)
            if opts.engines:
                with clock.stage("engines"):
                    engines = _engines(opts, scenarios, ctrls, overrides, out, records)
            if skip_speed is None:
                stage = opts.speed_stage or package_speed_stage(opts.scenario_dir)
                progress, close = _stage_progress("speed tables", opts.progress,
                                                  unit="%" if opts.speed_stage is None else "case")
                try:
                    with clock.stage("speed"):
                        speed_md, peers_md = stage(out, opts.quick, progress)
                finally:
                    close()
            else:
                speed_md = skip_speed
        except KeyboardInterrupt:
            header["interrupted"] = True
    header["stages"] = clock.as_records()  # the report's stages are timed below; results.json is written first
    payload = {"header": header, "records": [dict(r, plot=None) for r in records]}
    if capability:
        payload["capability"] = capability
    payload["dominance"] = _dominance(records)
    if stepping:
        payload["stepping"] = {k: v for k, v in stepping.items() if k != "markdown"}
    if humanoid:
        payload["humanoid"] = humanoid
    if ude_sweep:
        payload["ude_sweep"] = ude_sweep
    if engines:
        payload["engines"] = {k: v for k, v in engines.items() if k != "markdown"}
    write_json(out / "results.json", payload)

    drawn = [s for s in scenarios if any(r["scenario"] == s.name for r in records)]
    with clock.stage("figures"):
        fig_bar = progress_bar(len(drawn), "figures", enabled=opts.progress, unit="scenario")
        jobs = [([r for r in records if r["scenario"] == s.name], s.name, out) for s in drawn]
        try:
            for _ in pool_map(_draw_scenario, jobs, opts.jobs):  # matplotlib's cost is CPU: one scenario a worker
                fig_bar.update(1)
        except KeyboardInterrupt:
            header["interrupted"] = True
        fig_bar.close()  # the bar counts scenarios; the step-time figure is one more file, not a scenario
        if records:
            figures.plot_step_times(records, ctrls, out / "step_time.png")
    header["stages"] = clock.as_records()
    write_json(out / "results.json", payload)  # the header again, now with the figures' time
    text = report.write_markdown(out / "results.md", records, scenarios, ctrls, header, capability, ude_sweep, speed_md,
                                 peers_md, engines_md=engines["markdown"] if engines else None,
                                 dominance=payload["dominance"],
                                 stepping_md=stepping["markdown"] if stepping else None, humanoid=humanoid)
    summary_start = text.index("## Summary")
    summary_end = text.index("\n## ", summary_start + 5) if "\n## " in text[summary_start + 5:] else len(text)
    print(text[summary_start:summary_end].rstrip())
    if clock.echo:
        print("\n" + report.stage_time_lines(header["stages"]))
    print(f"\nwritten {out}/results.md, results.json and the figures")
    if header["interrupted"]:
        print("bench: interrupted; the records already complete are kept", file=sys.stderr)
        return 130
    return 0
