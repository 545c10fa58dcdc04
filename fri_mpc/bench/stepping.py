"""The benchmark's stepping stage: push-recovery capability against step length, beside the N-step bounds.

On the G1's stepping scenario (benchmarks/scenarios/capability/g1_stepping.toml,
LIPM engine, one sole, one step), for a 0.1 s forward push from rest and a few
step lengths ``stepping.max_step_length_m``: the 0-, 1- and 2-step bounds of
:mod:`fri_mpc.stepping.bounds` (closed form) and the largest push survived by
stepping ``mpc_ude`` and by ``oracle_step`` (bisection). The sweep is coarse
to keep ``fri-mpc bench`` short: a tolerance of 5 % of each length's 1-step
bound (10 % with ``--quick``), 2.5 s runs; benchmarks/stepping_capability.py
measures the full table to 1 %.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from ..build import build_run
from ..config import load_config
from ..stepping.bounds import capture_distance_m, pulse_bound_mps2
from ..stepping.region import step_sequence
from .capability import bisect_capability
from .runner import capability_file, pool_map

#: the push: duration in [s], direction
PUSH_S = 0.1
DIRECTION = (1.0, 0.0)
#: step lengths swept, in [m] (the scenario's own is 0.4 m = 0.6 Zc)
LENGTHS_M = (0.1, 0.2, 0.3, 0.4)
QUICK_LENGTHS_M = (0.2, 0.4)
#: the controllers bisected (stepping on)
CONTROLLERS = ("mpc_ude", "oracle_step")
#: bisection tolerance, as a fraction of the 1-step bound (full, quick)
TOL_FRACTION = 0.05
QUICK_TOL_FRACTION = 0.1
RUN_S = 2.5


def _push(amplitude: float) -> list[str]:
    return [f"disturbance.pulse_mps2=[{amplitude * DIRECTION[0]!r}, {amplitude * DIRECTION[1]!r}]",
            "disturbance.pulse_start_s=0.0", f"disturbance.pulse_duration_s={PUSH_S!r}"]


def scenario_bounds_mps2(path: Path, direction, overrides: Sequence[str] = ()) -> dict[int, float]:
    """The 0-, 1- and 2-step bounds of a ``PUSH_S`` push along ``direction`` in the stepping scenario ``path``
    (with ``overrides``), in [m/s^2]: its support, reachable region and swing time, as the run builds them."""
    run = build_run(load_config(path, ["controller.name=oracle_step", *overrides]))
    sup = run.support
    out = {}
    for n in (0, 1, 2):
        soles, regions = step_sequence(sup.region, sup.polygon_at(0.0), sup.first_swing_foot, n)
        rho = capture_distance_m(run.params.omega, sup.min_swing_time_s, soles, regions, direction)
        out[n] = pulse_bound_mps2(run.params.omega, rho, PUSH_S)
    return out


def step_bounds_mps2(path: Path, length_m: float) -> dict[int, float]:
    """The 0-, 1- and 2-step bounds of the forward push with ``max_step_length_m = length_m``, in [m/s^2]."""
    return scenario_bounds_mps2(path, DIRECTION, [f"stepping.max_step_length_m={length_m!r}"])


def oracle_guess_mps2(controller: str, bound_1_mps2: float, tol_mps2: float) -> float | None:
    """The bisection's guess (:func:`fri_mpc.bench.bisection.bisect_survival`) for ``controller``: ``oracle_step``
    realises the 1-step bound (its CoP and landing may reach the limits), so its first two runs are that bound and
    ``tol`` above it; None (no guess) for the others."""
    return bound_1_mps2 + 0.5 * tol_mps2 if controller == "oracle_step" else None


def _bisect_job(job: tuple) -> tuple[float, str, dict]:
    """One (step length, controller) bisection on ``[0, 2 x the 1-step bound]``; module-level for a worker."""
    path, L, name, bound_1, tol, overrides = job
    guess = oracle_guess_mps2(name, bound_1, tol)
    res = bisect_capability(path, name, 0.0, 2.0 * bound_1, tol,
                            [f"stepping.max_step_length_m={L!r}", f"simulation.duration_s={RUN_S}", *overrides],
                            shape=_push, guess=guess)
    return L, name, {"amplitude_mps2": res.amplitude_mps2, "runs": res.runs, "saturated": res.saturated}


def stepping_stage(scenario_dir: Path | None, quick: bool, out: Path, overrides=(), progress=None,
                   jobs: int = 1) -> dict:
    """Run the sweep (its bisections on ``jobs`` workers), draw ``stepping.png``, return the records and markdown."""
    path = capability_file(scenario_dir, "g1_stepping")
    lengths = QUICK_LENGTHS_M if quick else LENGTHS_M
    frac = QUICK_TOL_FRACTION if quick else TOL_FRACTION
    bounds = {L: step_bounds_mps2(path, L) for L in lengths}
    rows = {L: {"step_length_m": L, "bounds_mps2": {str(n): v for n, v in b.items()}, "tolerance_mps2": frac * b[1]}
            for L, b in bounds.items()}
    jobs_list = [(path, L, name, bounds[L][1], frac * bounds[L][1], tuple(overrides))
                 for L in lengths for name in CONTROLLERS]
    for i, (L, name, res) in enumerate(pool_map(_bisect_job, jobs_list, jobs)):
        rows[L][name] = res
        if progress is not None:
            progress((i + 1) / len(jobs_list))
    rows = [rows[L] for L in lengths]
    plot_stepping(rows, out / "stepping.png")
    return {"description": __doc__.split("\n\n")[1].replace("\n", " "), "tolerance_fraction": frac, "rows": rows,
            "markdown": stepping_markdown(rows, frac)}


def stepping_markdown(rows, frac: float) -> str:
    """The report's section: a table of capability against step length (ratio to the 1-step bound) and the figure."""
    lines = ["## Push recovery by stepping", "",
             f"G1 on the LIPM engine, one sole, one step, 0.1 s forward push from rest, swing 0.3 s; largest push "
             f"survived in m/s^2 (ratio to the 1-step bound), bisection to {100 * frac:g} % of that bound "
             "(benchmarks/stepping_capability.py measures the full table to 1 %).", "",
             "| step length | 0-step | 1-step | 2-step | " + " | ".join(f"`{c}` stepping" for c in CONTROLLERS) + " |",
             "|---|---|---|---|" + "---|" * len(CONTROLLERS)]
    for r in rows:
        b = r["bounds_mps2"]
        cells = [f"{r[c]['amplitude_mps2']:.2f} ({r[c]['amplitude_mps2'] / b['1']:.2f})" for c in CONTROLLERS]
        lines.append(f"| {r['step_length_m']:.2f} m | {b['0']:.2f} | {b['1']:.2f} | {b['2']:.2f} | "
                     + " | ".join(cells) + " |")
    lines += ["", "![capability against step length](stepping.png)", ""]
    return "\n".join(lines)


def plot_stepping(rows, path: Path) -> None:
    """Capability against step length: the 0-, 1-, 2-step bounds as lines, the controllers as markers."""
    from ..plots import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    L = [r["step_length_m"] for r in rows]
    for n, style in (("0", ":"), ("1", "-"), ("2", "--")):
        ax.plot(L, [r["bounds_mps2"][n] for r in rows], style, color="0.3", label=f"{n}-step bound")
    for name, marker in zip(CONTROLLERS, ("o", "x")):
        ax.plot(L, [r[name]["amplitude_mps2"] for r in rows], marker, ms=8, mew=2, label=f"{name} (stepping)")
    ax.set_xlabel("max step length [m]")
    ax.set_ylabel("largest 0.1 s push survived [m/s^2]")
    ax.set_title("G1 (LIPM), forward push, one step")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
