"""The benchmark's humanoid-walking section: the G1 walks ``g1_walk`` beside the exact LIPM on the same plan.

``configs/g1_walk.toml`` (12 straight steps of 0.10 m on the G1's own soles)
runs under each of :data:`WALK_CONTROLLERS` twice through the project's build
and simulator: on ``plant.engine = "humanoid"`` (the G1 on MuJoCo under the
whole-body QP) and on ``plant.engine = "lipm"`` (the exact LIPM of the G1's
mass and CoM height), with the same footstep plan, support polygons and
controller. Reported per run: the fall, the eq.-(9) FRI error's RMS over the
error window (both axes together), the ratio of the G1's to the LIPM's (the
target of issue 20: ``mpc_ude`` within 3x), the stance slip and landing
errors and early/late landings of ``metrics.json``'s ``walking``, and the
LIPM residual. The figure ``humanoid_walk.png`` shows each controller's walk
from above: the planned footprints, the CoM path on both engines and the
G1's measured CoP.

Walking push: the largest 0.1 s sideways pelvis push of ``configs/g1_walk_push.toml``
(in the middle of step 5's single support, away from the swing foot) each of
:data:`PUSH_CONTROLLERS` survives on the G1, by bisection on the force
(:func:`fri_mpc.bench.bisection.bisect_survival`, :data:`PUSH_TOLERANCE_N` over
``[0, PUSH_HIGH_N]``), on runs cut :data:`PUSH_AFTER_S` after the push (a
push the walk does not survive has felled it by then), beside the same
search on the exact LIPM. ``benchmarks/humanoid_walk_push.py`` runs the same
search from the command line.

``--quick`` walks :data:`QUICK_STEPS` steps with ``mpc_ude`` only, and does
not search the walking push.
``benchmarks/humanoid_walk.py`` runs the same comparison on ``g1_walk_turn``
and for ``preview_ude`` too.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Sequence

import numpy as np

from ..build import build_run
from ..config import load_config
from .bisection import bisect_survival
from .humanoid import g1_config
from .runner import pool_map

#: the walk, its controllers and the engines compared; the walking push is searched for the three controllers
#: issue 20 names (preview_ude falls within a few runs: its runs end at the fall)
WALK_CONFIG = "g1_walk"
WALK_CONTROLLERS = ("sfc_ude", "mpc_ude")
PUSH_CONTROLLERS = ("sfc_ude", "preview_ude", "mpc_ude")
QUICK_CONTROLLERS = ("mpc_ude",)
ENGINES = ("humanoid", "lipm")
#: ``--quick``: this many steps (the plan's timing otherwise unchanged)
QUICK_STEPS = 4
#: the figure's paths are kept at this interval [s]
PATH_SAMPLE_S = 0.01
#: the walking push's search: configs/g1_walk_push.toml, its force bisected over [0, PUSH_HIGH_N] to
#: PUSH_TOLERANCE_N, each run cut PUSH_AFTER_S after the push ends
PUSH_CONFIG = "g1_walk_push"
PUSH_HIGH_N = 80.0
PUSH_TOLERANCE_N = 5.0
PUSH_AFTER_S = 1.5


def walk_duration_s(n_steps: int, single_s: float, double_s: float, initial_s: float, final_s: float) -> float:
    """A plan's length: initial double support, ``n`` single supports, ``n - 1`` double supports, the final one."""
    return initial_s + n_steps * single_s + (n_steps - 1) * double_s + final_s


def _overrides(quick: bool) -> list[str]:
    if not quick:
        return []
    r = load_config(g1_config(WALK_CONFIG)).reference
    end = walk_duration_s(QUICK_STEPS, r.single_support_s, r.double_support_s, r.initial_double_support_s,
                          r.final_double_support_s)
    return [f"reference.n_steps={QUICK_STEPS}", f"simulation.duration_s={end + 0.5!r}"]


def fri_rms_m(metrics: dict) -> float:
    """The eq.-(9) FRI error's RMS over the error window, both axes together, in [m]."""
    return math.hypot(metrics["axes"]["x"]["fri_error_rms_m"], metrics["axes"]["y"]["fri_error_rms_m"])


def walk_record(config: str, controller: str, engine: str, overrides: Sequence[str] = (), paths: bool = True) -> dict:
    """One (controller, engine) run of the packaged walk ``config`` (a name in configs/, no suffix): the section's
    record (module docstring), with the figure's paths if ``paths``."""
    cfg = load_config(g1_config(config), [f"controller.name={controller}", f"plant.engine={engine}", *overrides])
    run = build_run(cfg)
    log, m = run.simulate()
    residual = m.get("lipm_residual") or {}
    rec = {"controller": controller, "engine": engine, "fell": bool(m["fell"]), "fall_time_s": m.get("fall_time_s"),
           "fri_rms_m": fri_rms_m(m), "simulated_time_s": m["simulated_time_s"], "walking": m.get("walking"),
           "lipm_residual_rms_mps2": residual.get("rms_mps2"), "ude_error_rms_mps2": residual.get("ude_error_rms_mps2")}
    if paths:
        every = max(1, int(round(PATH_SAMPLE_S / cfg.simulation.control_period_s)))
        cop = log["cop_measured_m"] if "cop_measured_m" in log.signals else log["cop_applied_m"]
        rec["com_path_m"] = np.asarray(log["com_m"])[::every].tolist()
        rec["cop_path_m"] = np.asarray(cop)[::every].tolist()
        if engine == ENGINES[0]:
            rec["footprints_m"] = [f.sole().vertices_m.tolist() for f in run.reference.plan.footsteps]
    return rec


def walk_job(job: tuple) -> dict:
    """One (controller, engine) run of the walk; module-level for a worker process."""
    controller, engine, overrides = job
    return walk_record(WALK_CONFIG, controller, engine, overrides)


def walking_section(quick: bool, jobs: int, progress: Callable[[int, int], None] | None = None,
                    controllers: Sequence[str] | None = None, overrides: Sequence[str] = ()) -> dict:
    """Every (controller, engine) run of the walk, as records, with the ratios G1 / LIPM per controller.

    The records carry the paths the figure draws (``com_path_m``, ``cop_path_m``, ``footprints_m``);
    :func:`without_paths` drops them for results.json."""
    ctrls = tuple(controllers or (QUICK_CONTROLLERS if quick else WALK_CONTROLLERS))
    shortened = _overrides(quick)
    ov = [*shortened, *overrides]
    jobs_list = [(c, e, ov) for c in ctrls for e in ENGINES]
    records = []
    for rec in pool_map(walk_job, jobs_list, jobs):
        records.append(rec)
        if progress is not None:
            progress(len(records), len(jobs_list))
    order = {(c, e): i for i, (c, e, _) in enumerate(jobs_list)}
    records.sort(key=lambda r: order[(r["controller"], r["engine"])])
    by = {(r["controller"], r["engine"]): r for r in records}
    ratios = {}
    for c in ctrls:
        g1, lipm = by[(c, ENGINES[0])], by[(c, ENGINES[1])]
        ratios[c] = g1["fri_rms_m"] / lipm["fri_rms_m"] if lipm["fri_rms_m"] > 0 else float("nan")
    return {"config": WALK_CONFIG, "quick": quick, "overrides": shortened, "records": records, "ratio_g1_to_lipm": ratios}


@functools.cache
def push_run_s() -> float:
    """A walking-push run's length: g1_walk_push's push end plus ``PUSH_AFTER_S``, in [s] (read once)."""
    d = load_config(g1_config(PUSH_CONFIG)).disturbance
    return d.push_start_s + d.push_duration_s + PUSH_AFTER_S


def walk_push_survives(controller: str, engine: str, force_N: float, overrides: Sequence[str] = ()) -> bool:
    """Whether ``controller`` walks on through g1_walk_push's sideways push of ``force_N`` (no fall)."""
    cfg = load_config(g1_config(PUSH_CONFIG), [f"controller.name={controller}", f"plant.engine={engine}",
                                               f"disturbance.push_force_N={force_N!r}",
                                               f"simulation.duration_s={push_run_s()!r}", *overrides])
    _, m = build_run(cfg).simulate()
    return not m["fell"]


def _push_job(job: tuple) -> dict:
    """One (controller, engine) search of the walking push; module-level for a worker process."""
    controller, engine, overrides = job
    b = bisect_survival(lambda f: walk_push_survives(controller, engine, f, overrides), PUSH_HIGH_N, PUSH_TOLERANCE_N)
    return {"controller": controller, "engine": engine, "force_N": b.low, "felled_N": b.high, "runs": b.runs,
            "saturated": b.saturated}


def walking_push(controllers: Sequence[str], jobs: int, overrides: Sequence[str] = ()) -> list[dict]:
    """The largest walking push per (controller, engine), in the order of ``controllers`` x :data:`ENGINES`."""
    items = [(c, e, tuple(overrides)) for c in controllers for e in ENGINES]
    done = {(r["controller"], r["engine"]): r for r in pool_map(_push_job, items, jobs)}
    return [done[(c, e)] for c, e, _ in items]


PATH_KEYS = ("com_path_m", "cop_path_m", "footprints_m")


def without_paths(walking: dict) -> dict:
    """``walking`` without the figure's paths (thousands of points a run): what results.json keeps."""
    return {**walking, "records": [{k: v for k, v in r.items() if k not in PATH_KEYS} for r in walking["records"]]}


def walking_lines(walking: dict) -> list[str]:
    """results.md's table of the walking section."""
    out = [f"`configs/{walking['config']}.toml`" + (f" shortened ({', '.join(walking['overrides'])})"
                                                     if walking["overrides"] else "")
           + " on both engines (fri_mpc/bench/walking.py): the FRI error's RMS over the error window, both axes "
           "[mm], and the G1's over the LIPM's (target for `mpc_ude`: at most 3); slip: the largest sole "
           "displacement in a stance; landing: the largest distance of a landed foot from its planned place.", "",
           "| controller | engine | fell | FRI RMS [mm] | G1 / LIPM | steps landed | slip max [mm] | "
           "landing error max [mm] | early / late | LIPM residual RMS [m/s^2] | UDE error RMS [m/s^2] |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in walking["records"]:
        w = r.get("walking") or {}
        fell = f"at {r['fall_time_s']:.2f} s" if r["fell"] else "no"
        ratio = f"{walking['ratio_g1_to_lipm'][r['controller']]:.2f}" if r["engine"] == ENGINES[0] else ""
        steps = f"{w['steps_landed']}/{w['steps_planned']}" if w else "-"
        slip = f"{1e3 * w['slip_max_m']:.3f}" if w else "-"
        land = f"{1e3 * w['landing_error_max_m']:.3f}" if w else "-"
        el = f"{w['early_landings']} / {w['late_landings']}" if w else "-"
        res, ude = r["lipm_residual_rms_mps2"], r.get("ude_error_rms_mps2")
        out.append(f"| {r['controller']} | {r['engine']} | {fell} | {1e3 * r['fri_rms_m']:.3f} | {ratio} | {steps} | "
                   f"{slip} | {land} | {el} | {'-' if res is None else f'{res:.3f}'} | "
                   f"{'-' if ude is None else f'{ude:.3f}'} |")
    out += ["", "![the G1's walk from above](humanoid_walk.png)", ""]
    if walking.get("push"):
        out += [f"Walking push: the largest 0.1 s sideways pelvis push of `configs/{PUSH_CONFIG}.toml` (mid single "
                f"support) survived, by bisection to {PUSH_TOLERANCE_N:g} N over [0, {PUSH_HIGH_N:g}] N "
                f"(runs end {PUSH_AFTER_S:g} s after the push):", "",
                "| controller | engine | survived [N] | felled at [N] | runs |", "|---|---|---|---|---|"]
        for r in walking["push"]:
            felled = "-" if r["saturated"] else f"{r['felled_N']:.1f}"
            out.append(f"| {r['controller']} | {r['engine']} | {r['force_N']:.1f} | {felled} | {r['runs']} |")
        out.append("")
    return out
