"""Disturbance capability: the largest amplitude each controller survives with the foot flat.

Each robot of :data:`ROBOTS` has one scenario under ``benchmarks/scenarios/capability/``:
a single sole with a rigid foot, from rest at the origin (the ankle). ``sinusoid.toml``
is the NAO's left sole (the paper's robot); ``hrp4.toml`` is an adult-sized humanoid,
HRP-4 (1.51 m, 39 kg), whose numbers and their sources the file's header gives.
A run *survives with the foot flat* when it does not fall and its demanded CoP
never leaves the sole by more than ``FLAT_TOL_M``. Survival is taken to be
monotone in the amplitude ``A`` and the largest surviving amplitude is found by
the benchmark's one bisection rule (:mod:`.bisection`), on ``[0, 2 x bound]``.
Some searches start from a guess, which changes how many runs a bracket takes,
never what it means (both its ends are runs): ``oracle_dcm`` realises the bound,
so its first runs are ``tol / 2`` either side of it; a controller of
:data:`LINEAR_CONTROLLERS` is linear in ``d`` from rest while its CoP is in the
sole, so one probe run at a quarter of the bound predicts where its CoP first
reaches the edge (:func:`linear_prediction`), and the runs ``tol / 2`` either
side of that prediction usually close the bracket (three runs, against ten or
eleven for a plain bisection to 0.01 m/s^2).

Disturbance shapes (:data:`SWEEPS`): the paper's ``d = A (sin t, cos t)``; a
constant push from rest along x, along y and diagonally; a 0.2 s rectangular
push along x.

The closed-form bound of each (see :mod:`fri_mpc.controllers.oracle`): from
rest at the origin the robot can stay up exactly when the disturbance offset
``D(0) = (1 / w) integral_0^inf e^{-w u} d(u) du`` lies in the sole (the
bounded DCM is a weighted mean of the future CoP minus ``D``). For
``A cos t`` it is ``A / (w2 + 1)``, for ``A sin t`` ``A / (w (w2 + 1))``, so
``A_max = min(y_edge (w2 + 1), x_edge w (w2 + 1))``; for a constant push
``A u`` (unit direction ``u``) ``D(0) = A u / w2``, so ``A_max = w2 r(u)``
with ``r(u)`` the distance from the origin to the sole's edge along ``u``; for
a push of duration ``T_p``, ``D(0) = (A u / w2) (1 - e^{-w T_p})``, so
``A_max = w2 r(u) / (1 - e^{-w T_p})``. ``oracle_dcm`` knows ``d`` and
realises each bound (to the bisection's tolerance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..build import build_run
from ..config import load_config
from ..model import LIPMParameters
from ..support import SupportPolygon
from .bisection import bisect_survival
from .runner import pool_map

FLAT_TOL_M = 1e-6
#: the bisections' bracket, [0, BRACKET x the closed-form bound]: no controller survives above the bound, and one
#: that survived the bracket's top would be reported saturated, not hidden
BRACKET = 2.0


def closed_form_bound_mps2(params: LIPMParameters, sole: SupportPolygon) -> float:
    """Largest ``A`` of ``d = A (sin t, cos t)`` a sole can absorb from rest at the origin, in [m/s^2]."""
    w, w2 = params.omega, params.omega2
    verts = sole.vertices_m
    y_edge = verts[:, 1].max()  # A cos t pushes +y at t = 0
    x_edge = verts[:, 0].max()  # A sin t pushes +x
    return float(min(y_edge * (w2 + 1.0), x_edge * w * (w2 + 1.0)))


def push_bound_N(params: LIPMParameters, edge_distance_m: float, duration_s: float) -> float:
    """Largest push force of ``duration_s`` a sole can absorb from rest, edge ``edge_distance_m`` away, in [N].

    From rest the bounded DCM needs ``w integral_0^inf e^{-w s} (p(s) - d(s) / w2) ds = 0``;
    a pulse ``a`` over ``[0, D]`` contributes ``(a / w2) (1 - e^{-w D})``, and the
    weighted mean CoP can at most reach the edge: ``a_max = w2 edge / (1 - e^{-w D})``.
    """
    w, w2 = params.omega, params.omega2
    return float(params.mass_kg * w2 * edge_distance_m / (-np.expm1(-w * duration_s)))


@dataclass(frozen=True)
class CapabilityRobot:
    """A robot the capability sweeps run on.

    ``name``: the robot column of the tables and of ``results.json``;
    ``file_stem``: its scenario, ``benchmarks/scenarios/capability/<file_stem>.toml``;
    ``label``: for tables and figures; ``source``: where its mass, CoM height
    and sole come from (the scenario file's header cites them in full).
    """

    name: str
    file_stem: str
    label: str
    source: str


#: the robots of the capability sweeps, in the order of the tables
ROBOTS: tuple[CapabilityRobot, ...] = (
    CapabilityRobot("nao", "sinusoid", "NAO",
                    "mass and CoM height: the paper's Table I; sole: the NAO left sole of fri_mpc/support.py"),
    CapabilityRobot("hrp4", "hrp4", "HRP-4",
                    "mass: Kaneko et al., Humanoid robot HRP-4, IROS 2011 (doi 10.1109/IROS.2011.6094465); "
                    "CoM height and sole: the HRP-4 entry of the walking controller released with Caron, Kheddar "
                    "and Tempier, Stair climbing stabilization of the HRP-4 humanoid robot, ICRA 2019 "
                    "(doi 10.1109/ICRA.2019.8794348), not the paper's text"),
)


@dataclass
class CapabilityResult:
    controller: str
    amplitude_mps2: float  # largest surviving amplitude found (lower end of the bracket)
    upper_mps2: float  # smallest failing amplitude found
    runs: int
    saturated: bool  # survived even the largest amplitude tried


def ray_to_edge_m(sole: SupportPolygon, direction) -> float:
    """Distance from the origin to the edge of ``sole`` along ``direction``, in [m] (the origin inside)."""
    u = np.asarray(direction, float)
    u = u / np.hypot(*u)
    a = sole.A @ u
    return float(np.min(sole.b[a > 1e-12] / a[a > 1e-12]))


def sine_overrides(amplitude: float) -> list[str]:
    return [f"disturbance.sine_amplitude_mps2=[{amplitude!r}, {amplitude!r}]"]


@dataclass(frozen=True)
class Sweep:
    """One disturbance shape swept in amplitude ``A`` [m/s^2].

    ``overrides(A)``: the config overrides that set the disturbance;
    ``bound(params, sole)``: the closed-form largest ``A`` (module docstring).
    """

    name: str
    description: str
    overrides: Callable[[float], list[str]]
    bound: Callable[[LIPMParameters, SupportPolygon], float]


def _constant(direction) -> Sweep:
    u = np.asarray(direction, float) / np.hypot(*direction)
    name = {(1.0, 0.0): "constant_x", (0.0, 1.0): "constant_y"}.get(tuple(np.round(u, 12)), "constant_diagonal")

    def overrides(A: float) -> list[str]:
        a = [float(v) for v in A * u]
        return ["disturbance.sine_amplitude_mps2=[0.0, 0.0]", f"disturbance.constant_mps2=[{a[0]!r}, {a[1]!r}]"]

    def bound(params: LIPMParameters, sole: SupportPolygon) -> float:
        return float(params.omega2 * ray_to_edge_m(sole, u))

    return Sweep(name, f"constant push A ({u[0]:.3g}, {u[1]:.3g}) from rest", overrides, bound)


def _pulse(direction, duration_s: float) -> Sweep:
    u = np.asarray(direction, float) / np.hypot(*direction)

    def overrides(A: float) -> list[str]:
        a = [float(v) for v in A * u]
        return ["disturbance.sine_amplitude_mps2=[0.0, 0.0]", f"disturbance.pulse_mps2=[{a[0]!r}, {a[1]!r}]",
                "disturbance.pulse_start_s=0.0", f"disturbance.pulse_duration_s={duration_s!r}"]

    def bound(params: LIPMParameters, sole: SupportPolygon) -> float:
        return float(params.omega2 * ray_to_edge_m(sole, u) / -math.expm1(-params.omega * duration_s))

    return Sweep(f"pulse_{duration_s:g}s_x", f"{duration_s:g} s rectangular push A ({u[0]:.3g}, {u[1]:.3g}) from rest",
                 overrides, bound)


SWEEPS: dict[str, Sweep] = {
    s.name: s
    for s in (
        Sweep("sine", "d = A (sin t, cos t), the paper's shape", sine_overrides,
              lambda params, sole: closed_form_bound_mps2(params, sole)),
        _constant((1.0, 0.0)),
        _constant((0.0, 1.0)),
        _constant((1.0, 1.0)),
        _pulse((1.0, 0.0), 0.2),
    )
}


#: controllers whose closed loop from rest at the origin, with a zero reference, is linear in the disturbance
#: while the demanded CoP stays in the sole (state feedback, the UDE, preview: linear filters of the state and of
#: d). For them one probe run predicts the threshold (:func:`linear_prediction`); the runs that bracket it decide.
LINEAR_CONTROLLERS = ("sfc", "sfc_ude", "preview", "preview_ude")
#: the probe's amplitude, as a fraction of the closed-form bound (small, so that the probe stays in the sole)
PROBE_FRACTION = 0.25


def _simulate(path: Path, controller: str, amplitude: float, overrides: Sequence[str],
              shape: Callable[[float], list[str]]):
    cfg = load_config(path, [f"controller.name={controller}", *shape(amplitude), *overrides])
    run = build_run(cfg)
    log, m = run.simulate()
    return run, log, m


def _flat(m: dict) -> bool:
    return (not m["fell"]) and m["support"]["cop_outside_max_m"] <= FLAT_TOL_M


def survives(path: Path, controller: str, amplitude: float, overrides: Sequence[str] = (),
             shape: Callable[[float], list[str]] = sine_overrides) -> bool:
    """Whether ``controller`` survives amplitude ``amplitude`` of ``shape`` with the foot flat."""
    return _flat(_simulate(path, controller, amplitude, overrides, shape)[2])


def linear_prediction(run, log, amplitude: float) -> float:
    """The amplitude at which a loop linear in the disturbance first puts the demanded CoP on the sole's edge.

    From one run at ``amplitude`` (the probe): the demanded CoP scales with the
    amplitude, so ``a_i . p(t) <= b_i`` for every edge ``i`` and time ``t``
    holds up to ``amplitude * min b_i / (a_i . p(t))`` over ``a_i . p(t) > 0``.
    ``inf`` when the CoP never moved towards an edge. Only a guess: the runs
    of the bisection decide (a fall of the DCM test is not predicted).
    """
    sole = run.support.polygon_at(0.0)
    p = np.asarray(log["cop_demanded_m"], dtype=float)
    reach = p @ sole.A.T  # (n, edges)
    toward = reach > 1e-15
    if not np.any(toward):
        return math.inf
    ratio = np.broadcast_to(sole.b, reach.shape)[toward] / reach[toward]
    return float(amplitude * np.min(ratio))


def bisect_capability(
    path: Path,
    controller: str,
    low: float = 0.0,
    high: float = 4.0,
    tol: float = 0.01,
    overrides: Sequence[str] = (),
    progress: Callable[[float], None] | None = None,
    shape: Callable[[float], list[str]] = sine_overrides,
    guess: float | None = None,
    probe: float | None = None,
) -> CapabilityResult:
    """Largest amplitude of ``shape`` (default: the paper's sinusoid) survived, to within ``tol`` [m/s^2].

    :func:`fri_mpc.bench.bisection.bisect_survival` on ``[low, high]``.
    ``guess``: a threshold to try first (e.g. the closed-form bound, for a
    controller that realises it). ``probe``: an amplitude to run first and
    predict the threshold from (:func:`linear_prediction`, for the
    :data:`LINEAR_CONTROLLERS`); the probe is one of the runs, and its outcome
    narrows the bracket like any other.
    """
    runs, high_failed = 0, False
    if probe is not None and low < probe < high:
        run, log, m = _simulate(path, controller, probe, overrides, shape)
        runs = 1
        if _flat(m):
            low = probe
        else:
            high, high_failed = probe, True
        guess = linear_prediction(run, log, probe)
    r = bisect_survival(lambda a: survives(path, controller, a, overrides, shape), high, tol, low=low, guess=guess,
                        progress=progress, high_failed=high_failed)
    return CapabilityResult(controller, r.low, r.high, runs + r.runs, r.saturated)


def model_and_sole(path: Path, overrides: Sequence[str] = ()) -> tuple[LIPMParameters, SupportPolygon]:
    run = build_run(load_config(path, list(overrides)))
    return run.params, run.support.polygon_at(0.0)


def sweep_capability(
    path: Path,
    controllers: Sequence[str],
    sweeps: Sequence[str] = tuple(SWEEPS),
    robot: str = "nao",
    robot_overrides: Sequence[str] = (),
    tol: float = 0.01,
    overrides: Sequence[str] = (),
    progress: Callable[[float, str], None] | None = None,
    jobs: int = 1,
) -> list[dict]:
    """Capability of each controller on each disturbance shape, beside the closed-form bound and the oracle.

    Returns one record per (sweep, controller)::

        {"sweep", "description", "robot", "controller", "amplitude_mps2" (largest survived),
         "upper_mps2" (smallest failed), "bound_mps2" (closed form), "ratio_to_bound",
         "ratio_to_oracle" (NaN for the oracle itself or when it was not run), "runs", "saturated"}

    ``oracle_dcm`` is added when missing. The bisection brackets ``[0, 2 x bound]``.
    ``robot_overrides`` set another robot (``plant.*``, ``support.*``).
    """
    return sweep_robots([(robot, path, tuple(robot_overrides))], controllers, sweeps, tol, overrides, progress, jobs)


def sweep_robots(
    robots: Sequence[tuple[str, Path, Sequence[str]]],
    controllers: Sequence[str],
    sweeps: Sequence[str] = tuple(SWEEPS),
    tol: float = 0.01,
    overrides: Sequence[str] = (),
    progress: Callable[[float, str], None] | None = None,
    jobs: int = 1,
) -> list[dict]:
    """:func:`sweep_capability` on several robots at once, every bisection on one pool.

    ``robots``: ``(robot name, scenario file, robot overrides)`` each. Returns
    the records of :func:`sweep_capability`, robot by robot in the given
    order. Each bisection depends only on its own robot, shape, controller
    and ``tol``: a robot's records are the same whichever robots run beside it.
    """
    names = list(controllers) + ([] if "oracle_dcm" in controllers else ["oracle_dcm"])
    bounds: dict[tuple[str, str], float] = {}
    jobs_list = []
    for robot, path, robot_overrides in robots:
        params, sole = model_and_sole(path, robot_overrides)
        for sw in sweeps:
            bounds[(robot, sw)] = SWEEPS[sw].bound(params, sole)
        jobs_list += [(robot, path, sw, c, bounds[(robot, sw)], tol, (*robot_overrides, *overrides))
                      for sw in sweeps for c in names]
    results: dict[tuple[str, str, str], CapabilityResult] = {}
    for robot, sw_name, r in pool_map(_bisect_job, jobs_list, jobs):
        results[(robot, sw_name, r.controller)] = r
        if progress is not None:
            progress(len(results) / len(jobs_list), f"{robot} {sw_name} {r.controller}")
    records = []
    for robot, _, _ in robots:
        for sw_name in sweeps:
            sw, bound = SWEEPS[sw_name], bounds[(robot, sw_name)]
            oracle = results[(robot, sw_name, "oracle_dcm")].amplitude_mps2
            for c in names:
                r = results[(robot, sw_name, c)]
                records.append({
                    "sweep": sw_name, "description": sw.description, "robot": robot, "controller": c,
                    "amplitude_mps2": r.amplitude_mps2, "upper_mps2": r.upper_mps2, "bound_mps2": bound,
                    "ratio_to_bound": r.amplitude_mps2 / bound,
                    "ratio_to_oracle": r.amplitude_mps2 / oracle if c != "oracle_dcm" and oracle > 0 else float("nan"),
                    "runs": r.runs, "saturated": r.saturated,
                })
    return records


def _bisect_job(job: tuple) -> tuple[str, str, CapabilityResult]:
    """One (robot, sweep, controller) bisection on ``[0, BRACKET x bound]``.

    ``oracle_dcm`` realises the bound to within the discretisation (on 10 s runs it survives the bound itself
    on some shapes and falls just below it on others), so its first two runs are ``tol / 2`` either side of
    the bound; a controller of
    :data:`LINEAR_CONTROLLERS` is probed at :data:`PROBE_FRACTION` of it. The
    MPCs get no guess: their capability is not a function of the bound (and
    ``mpc`` and ``mpc_ude`` differ by up to 0.4 m/s^2 on 10 s runs, too far for
    one to guess the other). Module-level for a worker process.
    """
    robot, path, sw_name, controller, bound, tol, overrides = job
    guess = bound if controller == "oracle_dcm" else None  # its bracket: bound -+ tol / 2
    probe = PROBE_FRACTION * bound if controller in LINEAR_CONTROLLERS else None
    return robot, sw_name, bisect_capability(path, controller, 0.0, BRACKET * bound, tol, overrides,
                                             shape=SWEEPS[sw_name].overrides, guess=guess, probe=probe)


def dominance(survived: dict[str, dict[str, bool]], candidate: str = "mpc_ude",
              privileged: Sequence[str] = ("oracle_dcm",)) -> dict[str, dict]:
    """Per scenario, whether ``candidate`` survives flat-footed everything another non-oracle controller survives.

    ``survived[scenario][controller]``: survived with the foot flat (no fall,
    demanded CoP on the sole). Returns ``{scenario: {"dominates": bool,
    "exceptions": [controllers that survived where the candidate did not]}}``;
    a scenario where the candidate did not run is reported with
    ``"dominates": None``.
    """
    out = {}
    for scenario, runs in survived.items():
        if candidate not in runs:
            out[scenario] = {"dominates": None, "exceptions": []}
            continue
        others = [c for c, ok in runs.items() if ok and c != candidate and c not in privileged]
        exceptions = [] if runs[candidate] else sorted(others)
        out[scenario] = {"dominates": not exceptions, "exceptions": exceptions}
    return out
