"""The benchmark's humanoid section: the Unitree G1 pushed at the pelvis, its LIPM residual, its payload, its clips (a push under two controllers, a step).

Capability
----------
The largest 0.1 s pelvis push each controller survives *flat-footed* (no
fall, and no foot tilted beyond :data:`FLAT_TILT_RAD`, the tilt at which
``metrics.json`` counts a foot as rotating), forward, backward and
sideways, found by bisection on the force, beside the LIPM bound of the
G1's support hull for the same push. The search is the benchmark's one
bisection rule (:func:`fri_mpc.bench.bisection.bisect_survival`). Survival is
not monotone in the force near the edge here (a stronger push can end in a
foot tilt that a weaker one escapes, or the reverse): each result is one
crossing, a force survived with one ``tol`` above it that was not, not a
proof that no larger force is survived.

The bound: a push of force ``F`` for ``T`` from rest is the disturbance
``d = F / m`` over ``[0, T]``. With the CoP held at the hull's edge, a
distance ``e`` from the CoM along the push, the DCM stays bounded iff
``w integral_0^inf e^{-w s} (p(s) - d(s) / w2) ds`` lies in the hull, i.e.
``(F / (m w2)) (1 - e^{-w T}) <= e``:

    F_max = m w2 e / (1 - e^{-w T})

(:func:`fri_mpc.bench.capability.push_bound_N`). The LIPM knows neither the
push's moment about the CoM (it acts at the pelvis, not at the CoM) nor the
limbs' inertia: this is the bound of the model the controllers plan with.

Residual and payload
--------------------
``g1_push`` and ``g1_payload`` under each controller: the LIPM residual and
the UDE's error against the disturbance it should see (``metrics.json``'s
``lipm_residual``), and on ``g1_payload`` the steady CoM and FRI errors (the
mean error over the run's last :data:`STEADY_WINDOW_S`) with and without the
UDE.

Cost
----
A humanoid run costs 1-2 s of CPU per simulated second (the whole-body QP
at 1 kHz), so the bisections are coarse: :data:`TOLERANCE_N` (full) or
:data:`QUICK_TOLERANCE_N` (``--quick``), on runs of :data:`RUN_S` with the
push at :data:`PUSH_START_S`; ``--quick`` bisects only
:data:`QUICK_CONTROLLERS`, and shortens the residual runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..build import build_run
from ..config import load_config
from ..metrics import FOOT_ROTATION_TILT_RAD
from ..resources import find_config
from .bisection import bisect_survival
from .capability import push_bound_N
from .runner import pool_map

#: a foot is flat while its sole stays within this of horizontal [rad] (metrics' foot-rotation threshold)
FLAT_TILT_RAD = FOOT_ROTATION_TILT_RAD
#: the controllers of the section, and the ones ``--quick`` bisects
HUMANOID_CONTROLLERS = ("sfc", "sfc_ude", "preview_ude", "mpc_ude")
QUICK_CONTROLLERS = ("sfc_ude", "mpc_ude")
#: the push: its duration, its start in the run, and the push directions (angle from +x, [rad])
PUSH_DURATION_S = 0.1
PUSH_START_S = 0.2
DIRECTIONS = {"forward": 0.0, "backward": math.pi, "sideways": 0.5 * math.pi}
#: run length of a bisection's run [s]: the push ends at 0.3 s; a push the robot does not survive has
#: toppled it (or tilted a foot) within about a second of that
RUN_S = 1.5
#: the bisection's tolerance on the force [N], full and ``--quick``; its bracket is [0, BRACKET x bound]
TOLERANCE_N = 8.0
QUICK_TOLERANCE_N = 25.0
BRACKET = 1.5
#: the steady error of g1_payload: the mean error over the run's last seconds [s]
STEADY_WINDOW_S = 2.0
#: g1_push and g1_payload shortened for --quick [s] (the payload settles in about 2 s under the UDE)
QUICK_RESIDUAL_S = 4.0


def edge_distance_m(vertices_m, point_m, direction_rad: float) -> float:
    """Distance from ``point_m`` inside the convex polygon ``vertices_m`` to its edge along ``direction_rad`` [m]."""
    v = np.asarray(vertices_m, dtype=float)
    p = np.asarray(point_m, dtype=float)[:2]
    u = np.array([math.cos(direction_rad), math.sin(direction_rad)])
    best = math.inf
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        # solve p + s u = a + r (b - a) for (s, r), s >= 0, 0 <= r <= 1
        m = np.column_stack([u, a - b])
        if abs(np.linalg.det(m)) < 1e-15:
            continue
        s, r = np.linalg.solve(m, a - p)
        if s >= 0.0 and -1e-12 <= r <= 1.0 + 1e-12:
            best = min(best, float(s))
    return best


def hull_push_bound_N(params, vertices_m, com_m, direction_rad: float, duration_s: float = PUSH_DURATION_S) -> float:
    """The LIPM bound of a push of ``duration_s`` along ``direction_rad`` from rest at ``com_m`` (module docstring)."""
    return push_bound_N(params, edge_distance_m(vertices_m, com_m, direction_rad), duration_s)


def push_overrides(force_N: float, direction_rad: float, run_s: float = RUN_S) -> list[str]:
    """One pelvis push of ``force_N`` along ``direction_rad`` at :data:`PUSH_START_S`, nothing else, ``run_s`` long."""
    return [f"disturbance.push_force_N={force_N!r}", f"disturbance.push_direction_rad={direction_rad!r}",
            f"disturbance.push_start_s={PUSH_START_S!r}", f"disturbance.push_duration_s={PUSH_DURATION_S!r}",
            "disturbance.pulse_mps2=[0.0, 0.0]", f"simulation.duration_s={run_s!r}", "simulation.transient_s=0.0"]


def g1_config(name: str) -> Path:
    path = find_config(name)
    if path is None:
        raise FileNotFoundError(f"the packaged configuration {name!r} is missing")
    return path


def survives_push(controller: str, force_N: float, direction_rad: float, run_s: float = RUN_S,
                  overrides: Sequence[str] = ()) -> bool:
    """Whether ``controller`` keeps the G1 up with both feet flat under the push."""
    cfg = load_config(g1_config("g1_push"), [f"controller.name={controller}",
                                             *push_overrides(force_N, direction_rad, run_s), *overrides])
    _, m = build_run(cfg).simulate()
    return (not m["fell"]) and m["support"]["foot_tilt_max_rad"] <= FLAT_TILT_RAD


def _bisect_job(job: tuple) -> dict:
    """One (controller, direction) bisection on the force; module-level for a worker process."""
    controller, direction, bound, tol, run_s, overrides = job
    angle = DIRECTIONS[direction]
    r = bisect_survival(lambda f: survives_push(controller, f, angle, run_s, overrides), BRACKET * bound, tol)
    return {"controller": controller, "direction": direction, "force_N": r.low, "upper_N": r.high, "bound_N": bound,
            "ratio_to_bound": r.low / bound, "runs": r.runs, "saturated": r.saturated}


def g1_model() -> tuple:
    """The G1's LIPM, its support hull and standing CoM, as ``g1_push`` builds them."""
    run = build_run(load_config(g1_config("g1_push")))
    plant = run.plant
    return run.params, plant.support.vertices_m, plant.posture.com_m[:2].copy()


def push_capability(controllers: Sequence[str], tol_N: float, run_s: float = RUN_S, jobs: int = 1,
                    overrides: Sequence[str] = (), progress: Callable[[float], None] | None = None) -> dict:
    """Every (controller, direction) bisection; the bounds, the hull and the records."""
    params, hull, com = g1_model()
    bounds = {d: hull_push_bound_N(params, hull, com, a) for d, a in DIRECTIONS.items()}
    jobs_list = [(c, d, bounds[d], tol_N, run_s, tuple(overrides)) for c in controllers for d in DIRECTIONS]
    found = {}
    for rec in pool_map(_bisect_job, jobs_list, jobs):
        found[(rec["controller"], rec["direction"])] = rec
        if progress is not None:
            progress(len(found) / len(jobs_list))
    records = [found[(c, d)] for c in controllers for d in DIRECTIONS]
    return {"bounds_N": bounds, "hull_m": np.asarray(hull).tolist(), "com_m": com.tolist(),
            "mass_kg": params.mass_kg, "com_height_m": params.com_height_m, "tolerance_N": tol_N, "run_s": run_s,
            "push_duration_s": PUSH_DURATION_S, "flat_tilt_rad": FLAT_TILT_RAD, "records": records}


def _steady_errors(log) -> dict[str, float]:
    """The norm of the mean CoM and FRI errors over the run's last :data:`STEADY_WINDOW_S` [m]."""
    sig = log.signals
    t = sig["time_s"]
    win = t >= t[-1] - STEADY_WINDOW_S
    com = np.mean(sig["reference_com_m"][win] - sig["com_m"][win], axis=0)
    fri = np.mean(sig["reference_fri_m"][win] - sig["fri_eq9_m"][win], axis=0)
    return {"com_error_m": float(np.linalg.norm(com)), "fri_error_m": float(np.linalg.norm(fri))}


def _residual_job(job: tuple) -> dict:
    """One ``g1_push`` or ``g1_payload`` run: its residual, UDE error and steady errors."""
    name, controller, overrides = job
    cfg = load_config(g1_config(name), [f"controller.name={controller}", *overrides])
    log, m = build_run(cfg).simulate()
    res = m.get("lipm_residual", {})
    return {"config": name, "controller": controller, "fell": bool(m["fell"]),
            "residual_rms_mps2": res.get("rms_mps2"), "residual_max_mps2": res.get("max_mps2"),
            "ude_error_rms_mps2": res.get("ude_error_rms_mps2"), "ude_error_max_mps2": res.get("ude_error_max_mps2"),
            **_steady_errors(log)}


def residual_table(controllers: Sequence[str], quick: bool, jobs: int = 1,
                   overrides: Sequence[str] = ()) -> list[dict]:
    """``g1_push`` and ``g1_payload`` under each controller (and sfc on g1_payload, the payload's reference)."""
    extra = list(overrides) + ([f"simulation.duration_s={QUICK_RESIDUAL_S}"] if quick else [])
    push = (["disturbance.pulse_start_s=2.5"] if quick else [])  # the sideways pulse inside the shortened run
    names = list(dict.fromkeys(controllers))
    payload = list(dict.fromkeys(["sfc", *names]))
    jobs_list = [("g1_push", c, tuple(extra + push)) for c in names] + [("g1_payload", c, tuple(extra))
                                                                         for c in payload]
    found = {(r["config"], r["controller"]): r for r in pool_map(_residual_job, jobs_list, jobs)}
    return [found[(n, c)] for n, c, _ in jobs_list]


def payload_ratio(rows: Sequence[dict], with_ude: str = "sfc_ude", without: str = "sfc") -> dict | None:
    """On ``g1_payload``: the steady CoM and FRI errors without the UDE over those with it (None if not both ran)."""
    by = {r["controller"]: r for r in rows if r["config"] == "g1_payload"}
    if with_ude not in by or without not in by:
        return None
    a, b = by[without], by[with_ude]
    ratio = lambda k: a[k] / b[k] if b[k] > 0 else math.inf  # noqa: E731
    return {"with": with_ude, "without": without, "com_ratio": ratio("com_error_m"), "fri_ratio": ratio("fri_error_m")}


#: the push clips: the same forward pelvis push under each of these controllers, ``humanoid_push_<controller>.mp4``
CLIP_CONTROLLERS = ("sfc_ude", "mpc_ude")
CLIP_FORCE_N = 100.0
CLIP_S = 2.5


@dataclass(frozen=True)
class Clip:
    """One clip: ``fri-mpc run <config> --video`` under ``controller`` with ``sets``, its run.mp4 kept as ``file``."""

    file: str
    config: str
    controller: str
    sets: tuple[str, ...] = ()


def clip_name(controller: str) -> str:
    return f"humanoid_push_{controller}.mp4"


def push_clips(controllers: Sequence[str] = CLIP_CONTROLLERS) -> list[Clip]:
    """The forward pelvis push of :data:`CLIP_FORCE_N` on ``g1_push``, one clip per controller."""
    sets = tuple(push_overrides(CLIP_FORCE_N, DIRECTIONS["forward"], CLIP_S))
    return [Clip(clip_name(c), "g1_push", c, sets) for c in controllers]


#: the stepping clip: ``configs/g1_push_step.toml`` as shipped (its push, stepping ``mpc_ude``)
STEP_CLIP = Clip("humanoid_step_mpc_ude.mp4", "g1_push_step", "mpc_ude")
#: every clip file a full bench writes (an earlier bench's are cleared: fri_mpc.bench.suite.clear_earlier_bench)
CLIP_FILES = (*(clip_name(c) for c in CLIP_CONTROLLERS), STEP_CLIP.file)


def write_clips(out: Path, clips: Sequence[Clip], overrides: Sequence[str] = (), jobs: int = 1) -> list[dict]:
    """One ``fri-mpc run <config> --video`` per clip, in a subprocess (MuJoCo picks its OpenGL backend when
    first imported, and this process may have imported it without one), its run.mp4 moved to ``out / clip.file``.

    Up to ``jobs`` subprocesses run at once. Returns, for the clips written in
    the order given, ``{"file", "config", "controller", "fell", "fall_time_s"}``
    (from the run's metrics.json); prints one line and returns those before
    the first refused run (no OpenGL).
    """
    import json
    import os
    import shutil
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory(prefix="fri_mpc_clip_") as tmp:
        folders = [Path(tmp) / str(i) for i in range(len(clips))]
        procs: list[subprocess.Popen] = []
        done: dict[int, tuple[int, str]] = {}
        try:
            for i, clip in enumerate(clips):
                while len(procs) - len(done) >= max(1, jobs):  # wait for a running one to finish
                    first = next(k for k in range(len(procs)) if k not in done)
                    _, err = procs[first].communicate()
                    done[first] = (procs[first].returncode, err)
                sets = [*clip.sets, *overrides]
                args = [sys.executable, "-m", "fri_mpc.cli", "run", str(g1_config(clip.config)), "--set",
                        f"controller.name={clip.controller}", *[a for s in sets for a in ("--set", s)], "--out",
                        str(folders[i]), "--video", "--quiet"]
                procs.append(subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                              env=dict(os.environ)))
            for i, proc in enumerate(procs):
                if i not in done:
                    _, err = proc.communicate()
                    done[i] = (proc.returncode, err)
        except BaseException:  # Ctrl-C or SIGTERM: no clip process outlives the bench
            for proc in procs:
                proc.kill()
                proc.wait()
            raise
        written = []
        for i, clip in enumerate(clips):
            code, err = done[i]
            video = folders[i] / "run.mp4"
            if code != 0 or not video.is_file():
                why = (err.strip().splitlines() or [f"exit code {code}"])[-1]
                print(f"bench: humanoid clips skipped ({why})", flush=True)
                return written
            m = json.loads((folders[i] / "metrics.json").read_text())
            shutil.move(str(video), out / clip.file)
            written.append({"file": clip.file, "config": clip.config, "controller": clip.controller,
                            "fell": bool(m["fell"]), "fall_time_s": m.get("fall_time_s")})
    return written
