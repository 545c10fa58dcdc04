"""The benchmark's stages after the matrix: capability sweeps, UDE sweep, engines, dominance, speed.

Each stage takes the options of the suite (:class:`fri_mpc.bench.suite.BenchOptions`)
and the output folder, runs, draws its figure and returns what the report's
section (:mod:`.report`) and ``results.json`` hold.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

from ..io import write_json
from ..progress import fraction_callback, progress_bar
from .capability import closed_form_bound_mps2, model_and_sole
from .figures import plot_capability
from .options import BenchOptions, SpeedStage, StageProgress
from .runner import QUICK_DURATION_S, benchmarks_dir, capability_file, discover_scenarios
from .scripts import run_script_table

#: the override that makes MPC runs independent of the machine's load (no solve abandoned at its deadline)
REPRODUCIBLE = "controller.enforce_deadline=false"

#: the backends the benchmark's speed section times (benchmarks/mpc_step.py times every installed one)
BENCH_SPEED_BACKENDS = ("daqp", "osqp", "qpsolvers", "casadi/qpoases", "casadi/daqp")

#: controllers whose cost the speed tables measure (the MPC step-time table times ``mpc_ude``)
SPEED_CONTROLLERS = ("mpc", "mpc_ude")

#: the speed stage's bar [%]: the step-time tables fill it to here, the peers script's lines the rest
TABLES_SHARE = 70
#: peers' stderr lines that close about 63 % of the bar's remaining gap (the script prints some 180 lines)
PEERS_LINES_SCALE = 60.0
#: closed-loop steps per case of the bench's peers table (the script's own default is 200): do-mpc's IPOPT takes
#: 40-90 ms a step, so 200 steps of its four rows were 48 of the stage's ~60 s; 100 steps still give a median and a
#: p95 over 100 samples (``--quick`` keeps the script's 30)
PEERS_STEPS = 100


def _engines(opts: BenchOptions, scenarios, ctrls: Sequence[str], overrides: Sequence[str], out: Path,
             records: Sequence[dict] = ()) -> dict:
    """Every standing scenario on both engines (exact LIPM and MuJoCo), the tilt figure and the speed ratio.

    ``records``: the matrix's, run with the same ``overrides``: their LIPM runs are not run again.
    """
    from .engines import compare_engines, plot_tilt

    progress = fraction_callback("engines: LIPM vs MuJoCo", enabled=opts.progress)
    done = {(r["scenario"], r["controller"]): r["metrics"] for r in records}
    result = compare_engines(scenarios, ctrls, jobs=opts.jobs, progress=progress, overrides=overrides,
                             speed=not opts.quick, done=done)
    if plot_tilt(result["records"], out / "engines_tilt.png"):
        result["markdown"] += "\n![foot tilt on MuJoCo](engines_tilt.png)\n"
    return result


def _capability_tolerance(opts: BenchOptions) -> float:
    """The capability bisections' tolerance [m/s^2].

    quick: coarser. The tolerance is absolute and the same on every robot: the
    smallest bound (HRP-4's constant push along y, 0.82 m/s^2) still reads to 1.2 %.
    """
    return 0.1 if opts.quick else 0.01


def _capability_overrides(opts: BenchOptions) -> list[str]:
    """quick: 3 s runs (every sweep binds within its first second)."""
    return [REPRODUCIBLE] + ([f"simulation.duration_s={QUICK_DURATION_S}"] if opts.quick else [])


def _with_oracle(ctrls: Sequence[str]) -> list[str]:
    return list(ctrls) + (["oracle_dcm"] if "oracle_dcm" not in ctrls else [])


def _capability_on_mujoco(opts: BenchOptions, ctrls: Sequence[str]) -> dict:
    """The paper's shape on the NAO on MuJoCo (run with the engines section)."""
    from .engines import capability_on_mujoco

    return capability_on_mujoco(_with_oracle(ctrls), jobs=opts.jobs, tol=_capability_tolerance(opts),
                                overrides=_capability_overrides(opts),
                                progress=fraction_callback("capability on MuJoCo", enabled=opts.progress))


def _capability(opts: BenchOptions, ctrls: Sequence[str], out: Path) -> dict:
    """The capability sweeps on every robot: each disturbance shape beside its closed-form bound and the oracle."""
    from .capability import ROBOTS, SWEEPS, sweep_robots

    paths = {r.name: capability_file(opts.scenario_dir, r.file_stem) for r in ROBOTS}
    models = {name: model_and_sole(path) for name, path in paths.items()}
    params, sole = models["nao"]
    bound = closed_form_bound_mps2(params, sole)
    tol = _capability_tolerance(opts)
    extra = _capability_overrides(opts)
    names = _with_oracle(ctrls)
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
    plot_capability(cap, out / "capability.png")
    return cap


def _stepping(opts: BenchOptions, out: Path) -> dict:
    """Capability against step length beside the N-step bounds (fri_mpc/bench/stepping.py), ``stepping.png``."""
    from .stepping import stepping_stage

    progress = fraction_callback("stepping sweep", enabled=opts.progress)
    return stepping_stage(opts.scenario_dir, opts.quick, out, [REPRODUCIBLE], progress, jobs=opts.jobs)


def _humanoid(opts: BenchOptions, ctrls: Sequence[str], out: Path) -> dict | None:
    """The G1 section: push capability beside the hull's LIPM bound, residual and UDE error, payload, clips.

    Left out with one printed line when the humanoid extra (example-robot-data) is missing.
    """
    import importlib.metadata

    from . import humanoid as g1
    from .figures import plot_humanoid_capability

    try:
        importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        print("bench: the humanoid section skipped (pip install 'fri-mpc[humanoid]' for the G1)", flush=True)
        return None
    wanted = g1.QUICK_CONTROLLERS if opts.quick else g1.HUMANOID_CONTROLLERS
    names = [c for c in wanted if c in ctrls] or list(wanted)
    tol = g1.QUICK_TOLERANCE_N if opts.quick else g1.TOLERANCE_N
    progress = fraction_callback("humanoid: push capability", enabled=opts.progress)
    cap = g1.push_capability(names, tol, jobs=opts.jobs, overrides=(REPRODUCIBLE,), progress=progress)
    bar = progress_bar(1, "humanoid: residual and payload runs", enabled=opts.progress, unit="stage")
    rows = g1.residual_table(names, opts.quick, jobs=opts.jobs, overrides=(REPRODUCIBLE,))
    bar.update(1)
    bar.close()
    result = {"capability": cap, "residuals": rows, "payload": g1.payload_ratio(rows), "quick": opts.quick,
              "residual_duration_s": g1.QUICK_RESIDUAL_S if opts.quick else None, "clips": []}
    plot_humanoid_capability(cap, out / "humanoid_capability.png")
    result["walking"] = _humanoid_walking(opts, out)
    if not opts.quick:
        clips = g1.write_clips(out, [*g1.push_clips(), g1.STEP_CLIP], overrides=(REPRODUCIBLE,), jobs=opts.jobs)
        result["clips"] = [c["file"] for c in clips if c["config"] != g1.STEP_CLIP.config]
        result["step_clip"] = next((c for c in clips if c["config"] == g1.STEP_CLIP.config), None)
    return result


def _humanoid_walking(opts: BenchOptions, out: Path) -> dict:
    """The G1 walking g1_walk beside the exact LIPM (fri_mpc/bench/walking.py), its figure, and (full bench) the
    largest walking push per controller on both engines."""
    from . import walking
    from .figures import plot_humanoid_walk

    progress = fraction_callback("humanoid: walking, both engines", enabled=opts.progress)
    walk = walking.walking_section(opts.quick, opts.jobs, progress=lambda done, total: progress(done / total),
                                   overrides=(REPRODUCIBLE,))
    plot_humanoid_walk(walk, out / "humanoid_walk.png")
    walk = walking.without_paths(walk)
    if not opts.quick:
        bar = progress_bar(1, "humanoid: walking push bisection", enabled=opts.progress, unit="stage")
        walk["push"] = walking.walking_push(walking.PUSH_CONTROLLERS, opts.jobs, overrides=(REPRODUCIBLE,))
        bar.update(1)
        bar.close()
    return walk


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

        steps = 100  # percent: the tables fill the bar up to TABLES_SHARE, the peers script the rest

        def tick(fraction: float, label: str) -> None:
            progress(int(round(min(max(fraction, 0.0), 1.0) * TABLES_SHARE)), steps, label)

        def peers_tick(done: int, total: int | None, label: str) -> None:
            # the script's line count is not known beforehand: each line closes part of the remaining gap, so the
            # bar moves while the peers run and never passes 99 % before the stage is done
            rest = (steps - 1 - TABLES_SHARE) * (1.0 - math.exp(-done / PEERS_LINES_SCALE))
            progress(TABLES_SHARE + int(rest), steps, label)

        # every direct backend, and CasADi's two fastest plugins on a short budget: a CasADi conic call sets its
        # solver up again over every row (tens of ms a step; README, "The CasADi route"), and its osqp plugin
        # takes seconds on the active case; benchmarks/mpc_step.py times them all
        result = speed.speed_tables(quick=quick, backends=list(BENCH_SPEED_BACKENDS), case_budget_s=5.0, progress=tick)
        write_json(out / "mpc_step.json", {"records": result.records, "markdown": result.markdown})
        md = "\n".join("##" + line if line.startswith("#") else line for line in result.markdown.splitlines())
        peers = run_script_table(bdir / "peers.py", out, quick, peers_tick, optional=True,
                                 args=() if quick else ("--steps", str(PEERS_STEPS)))
        progress(steps, steps, "done")
        return md, peers

    return stage
