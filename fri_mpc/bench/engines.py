"""The two physics engines side by side: every standing scenario on the exact LIPM and on MuJoCo.

:func:`compare_engines` reruns each standing scenario (a bounded, constant
support polygon: walks and the unbounded sole are left out, the MuJoCo
model has one foot body) with each controller on both engines and keeps,
per run: whether it fell (and why), the eq.-(9) FRI error RMS, the foot
rotation time (LIPM: time with the demanded ground CoP outside the sole;
MuJoCo: time with the foot tilted more than 0.5 degree) and the largest
tilt. The LIPM engine runs the scenario's own ``plant.contact``; on MuJoCo
the foot itself decides what the ground carries.

It also times the MuJoCo plant against the LIPM engine in the same call
(:func:`engine_speed`: ``sfc_ude``, 10 s at 1 kHz, the engines in
alternation, medians of ``repeats``), and :func:`plot_tilt` draws the foot tilt
over time of ``sfc``, ``sfc_ude`` and ``mpc_ude`` in the paper's
double-support scenario. :func:`markdown` is the report section.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from ..build import build_run
from ..config import load_config
from .bisection import bisect_survival
from .runner import Cell, Scenario, pool_map

ENGINES = ("lipm", "mujoco")
#: the scenario and controllers of the tilt figure (issue 13)
TILT_SCENARIO = "paper_double_support"
TILT_CONTROLLERS = ("sfc", "sfc_ude", "mpc_ude")
#: the tilt figure's lower limit (log scale), in [deg]; the soft contact's rest tilt is about 0.007 deg
TILT_FLOOR_DEG = 1e-3
#: every this many samples of foot_tilt_rad are kept for the figure (10 ms at 1 kHz)
TILT_STRIDE = 10
#: the speed run: sfc_ude on the double-support sole for 10 s at 1 kHz. The disturbance is the paper's
#: shape at 1 m/s^2: at the paper's 2 m/s^2 sfc_ude's CoP passes the heel and MuJoCo's foot tips
#: (a fall after 4.7 s), which would end the timed run early
SPEED_OVERRIDES = ("controller.name=sfc_ude", "simulation.duration_s=10.0",
                   "disturbance.sine_amplitude_mps2=[1.0, 1.0]")


def is_standing(scenario: Scenario) -> bool:
    """A scenario whose support is one bounded polygon for the whole run (what the MuJoCo model can stand on)."""
    cfg = load_config(scenario.path)
    return cfg.support.kind not in ("footsteps", "unbounded")


@dataclass(frozen=True)
class _EngineCell:
    cell: Cell
    engine: str
    keep_tilt: bool


def _run(job: _EngineCell) -> dict:
    """One run of one cell on one engine; the record (picklable)."""
    c = job.cell
    cfg = load_config(c.scenario.path, [*c.config_overrides(), f"plant.engine={job.engine}"])
    run = build_run(cfg)
    t0 = time.perf_counter()
    log, m = run.simulate()
    rec = _record(c.scenario.name, c.controller, job.engine, m, time.perf_counter() - t0)
    if job.keep_tilt and "foot_tilt_rad" in log.signals:
        rec["tilt_time_s"] = log["time_s"][::TILT_STRIDE].tolist()
        rec["tilt_rad"] = log["foot_tilt_rad"][::TILT_STRIDE].tolist()
    return rec


def _record(scenario: str, controller: str, engine: str, m: dict, wall: float) -> dict:
    """The section's record of one run, from its ``metrics.json`` dict and its wall time [s]."""
    return {
        "scenario": scenario,
        "controller": controller,
        "engine": engine,
        "fell": bool(m["fell"]),
        "fall_time_s": m["fall_time_s"],
        "fall_reason": m["fall_reason"],
        "fri_error_rms_m": [m["axes"]["x"]["fri_error_rms_m"], m["axes"]["y"]["fri_error_rms_m"]],
        "foot_rotation_time_s": m["support"]["foot_rotation_time_s"],
        "foot_tilt_max_rad": m["support"].get("foot_tilt_max_rad"),
        "cop_outside_max_m": m["support"]["cop_outside_max_m"],
        "simulated_time_s": m["simulated_time_s"],
        "wall_time_s": wall,
    }


def engine_speed(scenario: Scenario, repeats: int = 3, overrides: Sequence[str] = ()) -> dict:
    """Real-time factor of ``sfc_ude`` over 10 s at 1 kHz on both engines, timed in alternation.

    Only :meth:`Run.simulate` is timed (not the build). Each repeat runs the
    LIPM engine, then MuJoCo, so both see the same machine load; the figures
    are the medians over ``repeats`` (``best_*``: the least disturbed run).
    ``overrides`` are applied to both engines after :data:`SPEED_OVERRIDES`
    (e.g. another ``mujoco.timestep_s``).
    """
    out = {"scenario": scenario.name, "overrides": [*SPEED_OVERRIDES, *overrides], "repeats": repeats}
    runs = {engine: [] for engine in ENGINES}
    for _ in range(repeats):
        for engine in ENGINES:
            run = build_run(load_config(scenario.path, [*SPEED_OVERRIDES, *overrides, f"plant.engine={engine}"]))
            t0 = time.perf_counter()
            _, m = run.simulate()
            runs[engine].append((time.perf_counter() - t0, m["simulated_time_s"], bool(m["fell"])))
    for engine, rec in runs.items():
        walls = [w for w, _, _ in rec]
        sim = rec[-1][1]
        wall = float(np.median(walls))
        out[engine] = {"wall_time_s": wall, "best_wall_time_s": min(walls), "simulated_time_s": sim,
                       "real_time_factor": sim / wall, "best_real_time_factor": sim / min(walls),
                       "fell": any(f for _, _, f in rec)}
    out["mujoco_over_lipm_wall_time"] = out["mujoco"]["wall_time_s"] / out["lipm"]["wall_time_s"]
    return out


def compare_engines(scenarios: Sequence[Scenario], controllers: Sequence[str], jobs: int = 1,
                    progress: Callable[[float], None] | None = None, overrides: Sequence[str] = (),
                    speed: bool = True, done: Mapping[tuple[str, str], dict] | None = None) -> dict:
    """Every standing scenario x controller on both engines; plus the speed figures.

    Returns ``{"description", "scenarios", "controllers", "records", "speed",
    "markdown"}``; ``records`` has one entry per (scenario, controller,
    engine), in that order. ``overrides`` are applied to every run (``--quick``
    passes a shorter duration). The configurations are all built once first,
    so a refusal comes before any run.

    ``done``: ``{(scenario, controller): metrics}`` of runs already made with
    the same ``overrides`` (the benchmark's matrix); a scenario whose own
    engine is the LIPM takes its LIPM record from there instead of running it
    again (the same configuration gives the same run).
    """
    standing = [s for s in scenarios if is_standing(s)]
    jobs_list = [_EngineCell(Cell(s, c, tuple(overrides)), e, s.name == TILT_SCENARIO and c in TILT_CONTROLLERS)
                 for s in standing for c in controllers for e in ENGINES]
    for j in jobs_list:  # every refusal before anything runs
        build_run(load_config(j.cell.scenario.path, [*j.cell.config_overrides(), f"plant.engine={j.engine}"]))
    own_engine = {s.name: load_config(s.path, list(overrides)).plant.engine for s in standing}
    order = {(j.cell.scenario.name, j.cell.controller, j.engine): i for i, j in enumerate(jobs_list)}
    records = []
    known = dict(done or {})

    def reused(j: _EngineCell) -> dict | None:
        key = (j.cell.scenario.name, j.cell.controller)
        if j.engine != own_engine[key[0]] or key not in known:
            return None
        m = known[key]
        return _record(key[0], key[1], j.engine, m, m.get("wall_time_s", math.nan))

    to_run = []
    for j in jobs_list:
        rec = reused(j)
        if rec is None:
            to_run.append(j)
        else:
            records.append(rec)
    for rec in pool_map(_run, to_run, jobs):
        records.append(rec)
        if progress is not None:
            progress(len(records) / len(jobs_list))
    records.sort(key=lambda r: order[(r["scenario"], r["controller"], r["engine"])])
    out = {
        "description": (
            "Standing scenarios on the exact LIPM (the scenario's plant.contact) and on the MuJoCo multibody "
            "(a real foot on soft contact). Foot rotation: LIPM, time with the demanded ground CoP outside the "
            "sole; MuJoCo, time with the foot tilted more than 0.5 deg. MuJoCo falls: tilt > 0.3 rad, CoM below "
            "0.8 Zc, or the DCM test."),
        "scenarios": [s.name for s in standing],
        "controllers": list(controllers),
        "records": records,
        "speed": None,
    }
    if speed:
        ref = next((s for s in standing if s.name == TILT_SCENARIO), standing[0] if standing else None)
        if ref is not None:
            out["speed"] = engine_speed(ref)
    out["markdown"] = markdown(out)
    return out


def _survives_on_mujoco(path: Path, controller: str, amplitude: float, overrides: Sequence[str]) -> bool:
    """No fall and the MuJoCo foot never tilted past 0.5 deg under ``d = A (sin t, cos t)``."""
    cfg = load_config(path, [f"controller.name={controller}", "plant.engine=mujoco",
                             f"disturbance.sine_amplitude_mps2=[{amplitude!r}, {amplitude!r}]", *overrides])
    _, m = build_run(cfg).simulate()
    return (not m["fell"]) and m["support"]["foot_rotation_time_s"] == 0.0


#: MuJoCo's bisections bracket [0, MUJOCO_BRACKET x the LIPM bound]: the foot's weight lets a controller pass the
#: bound by about 1.7 % on this sole (capability_on_mujoco), and one that survived the top would read saturated
MUJOCO_BRACKET = 1.25


def _bisect_on_mujoco(controller: str, path: Path, low: float, high: float, tol: float,
                      overrides: Sequence[str]) -> dict:
    """The benchmark's one bisection rule (:func:`fri_mpc.bench.bisection.bisect_survival`) on MuJoCo's survival."""
    r = bisect_survival(lambda a: _survives_on_mujoco(path, controller, a, overrides), high, tol, low=low)
    return {"controller": controller, "amplitude_mps2": r.low, "upper_mps2": r.high, "runs": r.runs,
            "saturated": r.saturated}


def capability_on_mujoco(controllers: Sequence[str], jobs: int = 1, tol: float = 0.01, overrides: Sequence[str] = (),
                         progress: Callable[[float], None] | None = None, high: float | None = None) -> dict:
    """The capability sweep (``benchmarks/scenarios/capability/sinusoid.toml``) on the MuJoCo engine.

    Largest ``A`` of ``d = A (sin t, cos t)`` survived with the foot flat,
    here meaning: no fall and the foot never tilted past 0.5 deg (MuJoCo
    decides, not the demanded CoP); bisection to ``tol`` [m/s^2] on
    ``[0, high]`` (default :data:`MUJOCO_BRACKET` x the bound). Returned beside the closed-form bound of the LIPM
    (:func:`fri_mpc.bench.capability.closed_form_bound_mps2`); the foot's own
    weight lets the body's CoP pass the edge by ``m_f (edge - x_f) / m``
    before the foot tips, a little more than the bound allows.
    """
    from functools import partial

    from ..resources import capability_path
    from .capability import closed_form_bound_mps2, model_and_sole

    path = capability_path()
    params, sole = model_and_sole(path)
    bound = closed_form_bound_mps2(params, sole)
    high = MUJOCO_BRACKET * bound if high is None else high
    job = partial(_bisect_on_mujoco, path=path, low=0.0, high=high, tol=tol, overrides=tuple(overrides))
    rows = {}
    for row in pool_map(job, list(controllers), jobs):
        rows[row["controller"]] = row
        if progress is not None:
            progress(len(rows) / len(controllers))
    return {
        "description": (f"Largest A of d = A (sin t, cos t) survived on the MuJoCo engine with the foot flat (no fall, "
                        f"tilt never above 0.5 deg), NAO left sole, from rest; bisection to {tol} m/s^2. Closed-form "
                        f"bound of the LIPM: {bound:.4f} m/s^2."),
        "engine": "mujoco",
        "bound_mps2": bound,
        "tolerance_mps2": tol,
        "controllers": [rows[c] for c in controllers],
    }


def _mm(v) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v * 1e3:.2f}"


def _fell(r: dict) -> str:
    if not r["fell"]:
        return "no"
    reason = r["fall_reason"] or ""
    why = "tilt" if reason.startswith("foot tilt") else ("dcm" if reason == "dcm" else reason.split(" ")[0])
    return f"{r['fall_time_s']:.2f} s ({why})"


def markdown(result: dict) -> str:
    """The report section: one row per scenario and controller, both engines side by side."""
    lines = ["## Engines: exact LIPM vs MuJoCo", "", result["description"], ""]
    lines.append("| scenario | controller | fell LIPM | fell MuJoCo | FRI RMS x/y LIPM [mm] | FRI RMS x/y MuJoCo [mm] "
                 "| rotation LIPM [s] | rotation MuJoCo [s] | max tilt MuJoCo [deg] |")
    lines.append("|---|---|---|---|---|---|---|---|---|")
    by_key = {(r["scenario"], r["controller"], r["engine"]): r for r in result["records"]}
    for s in result["scenarios"]:
        for c in result["controllers"]:
            lp, mj = by_key.get((s, c, "lipm")), by_key.get((s, c, "mujoco"))
            if lp is None or mj is None:
                continue
            tilt = mj["foot_tilt_max_rad"]
            tilt_s = "-" if tilt is None else f"{math.degrees(tilt):.3f}"
            lines.append(
                f"| {s} | {c} | {_fell(lp)} | {_fell(mj)} | {_mm(lp['fri_error_rms_m'][0])} / {_mm(lp['fri_error_rms_m'][1])} "
                f"| {_mm(mj['fri_error_rms_m'][0])} / {_mm(mj['fri_error_rms_m'][1])} | {lp['foot_rotation_time_s']:.3f} "
                f"| {mj['foot_rotation_time_s']:.3f} | {tilt_s} |")
    sp = result.get("speed")
    if sp:
        lines += ["", (f"Speed ({sp['scenario']}, {', '.join(sp['overrides'])}, median of {sp['repeats']}): "
                       f"MuJoCo {sp['mujoco']['real_time_factor']:.1f}x real time, LIPM engine "
                       f"{sp['lipm']['real_time_factor']:.1f}x, same run; MuJoCo takes "
                       f"{sp['mujoco_over_lipm_wall_time']:.2f}x the LIPM engine's wall time.")]
    return "\n".join(lines) + "\n"


def plot_tilt(records: Sequence[dict], path: str | Path) -> bool:
    """Foot tilt over time on MuJoCo, ``sfc`` / ``sfc_ude`` / ``mpc_ude`` in the paper's double support.

    Returns False (and writes nothing) when the records hold no tilt series.
    """
    series = [r for r in records if r.get("tilt_rad") is not None]  # a plant that logs a foot tilt
    if not series:
        return False
    from ..plots import pyplot, save_figure

    fig, ax = pyplot().subplots(figsize=(7.0, 3.6))
    for r in series:
        t = np.asarray(r["tilt_time_s"], dtype=float)
        tilt_deg = np.maximum(np.degrees(np.asarray(r["tilt_rad"], dtype=float)), TILT_FLOOR_DEG)
        label = r["controller"] + (f" (fell at {r['fall_time_s']:.2f} s)" if r["fell"] else "")
        ax.plot(t, tilt_deg, label=label)
    ax.axhline(0.5, color="0.4", lw=0.8, ls="--", label="rotation threshold 0.5 deg")
    ax.set_yscale("log")
    ax.set_ylim(TILT_FLOOR_DEG, 30.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("foot tilt [deg]")
    ax.set_title(f"MuJoCo foot tilt, {series[0]['scenario']}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    return True
