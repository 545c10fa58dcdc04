"""A campaign's results: ``summary.json``, ``summary.md`` and three figures.

- ``survival_vs_impulse.png``: per controller, the binned survival rates with
  their Wilson 95 % intervals and the logistic fit with its pointwise band;
- ``survival_vs_direction.png``: polar survival rate per direction sector;
- ``ranking.png``: survival rates with intervals, best first.

matplotlib is imported inside the plotting functions only, and only its
:class:`~matplotlib.figure.Figure` (no pyplot), so no backend is ever selected.
"""

from __future__ import annotations

import math
import os
import shlex
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..io import atomic_write_text, write_json
from .spec import CampaignSpec, toml_value
from .stats import controller_summary, logistic_band

#: number of impulse bins in the summary
IMPULSE_BINS = 10
#: task count of the cost projection in summary.md
PROJECTED_TASKS = 100_000
#: number of direction sectors
DIRECTION_SECTORS = 8


def reproduce_command(spec: CampaignSpec, record: dict[str, Any]) -> str:
    """The ``fri-mpc run BASE --set ...`` line that repeats one task."""
    try:
        base = os.path.relpath(spec.base_path)
    except ValueError:
        base = str(spec.base_path)
    sets = {**dict(spec.fixed), "controller.name": record["controller"], **record["params"]}
    parts = ["fri-mpc", "run", base]
    for k, v in sets.items():
        text = v if isinstance(v, str) and v.isidentifier() else toml_value(v)
        parts += ["--set", f"{k}={text}"]
    return " ".join(shlex.quote(p) for p in parts)


def summarize(spec: CampaignSpec, records: Sequence[dict[str, Any]], *, complete: bool, engine: str) -> dict[str, Any]:
    """The summary.json dictionary of the records of this campaign's tasks."""
    ok = [r for r in records if r["error"] is None]
    top = max([r["push_impulse_Ns"] for r in ok], default=0.0)
    edges = np.linspace(0.0, top if top > 0 else 1.0, IMPULSE_BINS + 1)
    per = {}
    for c in spec.controllers:
        mine = [r for r in records if r["controller"] == c]
        per[c] = controller_summary(mine, edges, lambda r: reproduce_command(spec, r), DIRECTION_SECTORS)

    def rank_key(c: str):
        s = per[c]
        x50 = s["logistic_impulse"]["x50"]
        return (-(s["survival"]["rate"] or 0.0), -(x50 if x50 is not None else -math.inf))

    return {
        "campaign": spec.name,
        "base": str(spec.base_path),
        "seed": spec.seed,
        "samples": spec.samples,
        "controllers": list(spec.controllers),
        "tasks_expected": spec.total_tasks,
        "tasks_recorded": len(records),
        "errors": sum(1 for r in records if r["error"] is not None),
        "complete": complete,
        "engine": engine,
        "sampled": [{"key": d.label, "kind": d.kind, "args": list(d.args), "bounds": d.bounds} for d in spec.distributions],
        "impulse_edges_Ns": edges.tolist(),
        "ranking": sorted(spec.controllers, key=rank_key),
        "per_controller": per,
    }


def _ci(r: dict[str, Any]) -> str:
    if r["rate"] is None:
        return "-"
    lo, hi = r["ci95"]
    return f"{100 * r['rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def _j50(fit: dict[str, Any]) -> str:
    if fit["x50"] is None:
        return fit["note"] or "-"
    if fit["x50"] <= 0:  # the fit's 50 % point lies below every push: an extrapolation, not an impulse
        return f"none: under 50 % even at 0 N s (fit {fit['x50']:.2f})"
    ci = fit["x50_ci95"]
    return f"{fit['x50']:.2f}" + (f" [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else " [unbounded]")


def summary_markdown(summary: dict[str, Any]) -> str:
    """summary.md: the ranking table, the impulse bins and the smallest-impulse falls."""
    lines = [
        f"# Campaign {summary['campaign']}",
        "",
        f"Base `{Path(summary['base']).name}`, seed {summary['seed']}, {summary['samples']} samples x "
        f"{len(summary['controllers'])} controllers; {summary['tasks_recorded']} of {summary['tasks_expected']} tasks "
        f"recorded{'' if summary['complete'] else ' (incomplete: run again with --resume)'}, {summary['errors']} errors; "
        f"engine {summary['engine']}.",
        "",
        "Survival: no fall in the run. Flat-footed: no fall and no foot rotation (on the LIPM engine the demanded "
        "CoP never left the sole, whose edge would otherwise clip it; on MuJoCo the foot never tilted past 0.5 deg); "
        "on the LIPM engine it is the one that says whether a robot would have stayed up. Rates with their Wilson "
        "95 % interval. J50: push impulse survived with 50 % probability, from a logistic fit of survival against "
        "impulse (Fieller 95 % interval).",
        "",
        "| rank | controller | tasks | errors | survival [95 % CI] | J50 [N s] [95 % CI] | flat-footed survival "
        "[95 % CI] | flat-footed J50 [N s] [95 % CI] | survivors whose foot rotated | smallest impulse that felled "
        "it [N s] |",
        "|---:|---|---:|---:|---|---|---|---|---:|---:|",
    ]
    for i, c in enumerate(summary["ranking"], 1):
        s = summary["per_controller"][c]
        fall = s["smallest_impulse_fall"]
        lines.append(f"| {i} | {c} | {s['tasks']} | {s['errors']} | {_ci(s['survival'])} | "
                     f"{_j50(s['logistic_impulse'])} | {_ci(s['flat_foot']['survival'])} | "
                     f"{_j50(s['flat_foot']['logistic_impulse'])} | {s['survived_foot_rotated']} | "
                     + (f"{fall['push_impulse_Ns']:.3g} |" if fall else "none fell |"))
    edges = summary["impulse_edges_Ns"]
    for title, part in (("Survival against push impulse", None), ("Flat-footed survival against push impulse", "flat_foot")):
        lines += ["", f"## {title}", ""]
        lines.append("| impulse [N s] | " + " | ".join(summary["ranking"]) + " |")
        lines.append("|---|" + "---|" * len(summary["ranking"]))
        for j in range(len(edges) - 1):
            cells = []
            for c in summary["ranking"]:
                pc = summary["per_controller"][c]
                b = (pc[part] if part else pc)["vs_impulse"]
                cells.append(f"{_ci(b[j])} (n={b[j]['n']})" if b else "-")
            lines.append(f"| {edges[j]:.2f}-{edges[j + 1]:.2f} | " + " | ".join(cells) + " |")
    lines += ["", "## Smallest-impulse fall, and the command that reproduces it", ""]
    for c in summary["ranking"]:
        fall = summary["per_controller"][c]["smallest_impulse_fall"]
        if fall:
            lines += [f"- {c}: sample {fall['sample']}, {fall['push_impulse_Ns']:.3g} N s "
                      f"(peak {fall['peak_force_N']:.3g} N), fell at {fall['fall_time_s']:.3f} s:", "",
                      f"  `{fall['command']}`", ""]
        else:
            lines.append(f"- {c}: no fall")
    cpu = [summary["per_controller"][c]["mean_cpu_time_s"] for c in summary["ranking"]]
    cpu = [v for v in cpu if v is not None]
    if cpu:
        per_task = sum(cpu) / len(cpu)
        lines += ["", "## Cost", "",
                  "Mean CPU time per task [s]: " + ", ".join(
                      f"{c} {summary['per_controller'][c]['mean_cpu_time_s']:.3g}" for c in summary["ranking"]
                      if summary["per_controller"][c]["mean_cpu_time_s"] is not None) + ".",
                  "Projected time of 100 000 such tasks (this mix of controllers, one task per worker at a time, "
                  "no scheduling overhead): " + ", ".join(
                      f"{w} worker{'s' if w > 1 else ''} {PROJECTED_TASKS * per_task / w / 3600:.3g} h" for w in (1, 2, 8, 32)) + "."]
    errs = [(c, e) for c in summary["ranking"] for e in summary["per_controller"][c]["error_examples"]]
    if errs:
        lines += ["", "## Errors (examples)", ""] + [f"- {c}: {e}" for c, e in errs]
    return "\n".join(lines) + "\n"


#: marker and line style per controller in the figures (colour C0, C1, ... as well), so that overlapping
#: curves stay told apart
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
LINESTYLES = ("-", "--", "-.", ":")


def plot_survival_vs_impulse(summary: dict[str, Any], path: Path) -> None:
    """Binned survival with Wilson bars and the logistic fit with its band, per controller.

    The flat-footed fit is the dotted curve of the same colour (no band). The
    legend sits below the axes, where it cannot cover a band.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5.6), layout="constrained")
    ax = fig.add_subplot()
    edges = np.asarray(summary["impulse_edges_Ns"])
    xs = np.linspace(edges[0], edges[-1], 200)
    for k, c in enumerate(summary["ranking"]):
        s = summary["per_controller"][c]
        color, marker = f"C{k}", MARKERS[k % len(MARKERS)]
        bins = [b for b in s["vs_impulse"] if b["n"]]
        if bins:
            # markers of the controllers side by side within a bin, so their intervals do not hide each other
            dodge = (k - (len(summary["ranking"]) - 1) / 2) * 0.12 * (edges[1] - edges[0])
            mid = np.array([(b["lo"] + b["hi"]) / 2 for b in bins]) + dodge
            r = np.array([b["rate"] for b in bins])
            lo = np.array([b["ci95"][0] for b in bins])
            hi = np.array([b["ci95"][1] for b in bins])
            ax.errorbar(mid, r, yerr=[r - lo, hi - r], fmt=marker, color=color, capsize=3, ms=4)
        fit = s["logistic_impulse"]
        label = c
        if fit["a"] is not None:
            p, plo, phi = logistic_band(fit, xs)
            ax.plot(xs, p, color=color)
            ax.fill_between(xs, plo, phi, color=color, alpha=0.2)
            if fit["x50"] is not None and fit["x50"] > 0:
                label += f" (J50 {fit['x50']:.2f} N s)"
        flat = s.get("flat_foot", {}).get("logistic_impulse", {})
        if flat.get("a") is not None:
            ax.plot(xs, logistic_band(flat, xs)[0], color=color, ls=":", lw=1.5)
            if flat["x50"] is not None and flat["x50"] > 0:
                label += f"; flat-footed J50 {flat['x50']:.2f} N s"
        ax.plot([], [], color=color, marker=marker, label=label)
    ax.plot([], [], color="0.3", ls=":", label="dotted: flat-footed survival (no fall, no foot rotation), fit")
    ax.set_xlabel("push impulse [N s]")
    ax.set_ylabel("survival probability")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"{summary['campaign']}: survival vs impulse\n(bins: Wilson 95 %; curves: logistic fit, 95 % band)")
    fig.legend(loc="outside lower center", ncols=1 if len(summary["ranking"]) > 2 else 2, fontsize="small")
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=110)


def plot_survival_vs_direction(summary: dict[str, Any], path: Path) -> None:
    """Polar survival rate per push-direction sector, with the number of runs of each sector.

    Each controller has its own marker and line style and is drawn a little
    turned from the sector's centre (a fifth of the sector across all
    controllers), so that equal rates do not hide one curve under another.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 6.9), layout="constrained")
    ax = fig.add_subplot(projection="polar")
    names = summary["ranking"]
    counts = None
    for k, c in enumerate(names):
        sec = summary["per_controller"][c]["vs_direction"]
        if not sec:
            continue
        width = sec[0]["hi_rad"] - sec[0]["lo_rad"]
        turn = (k - (len(names) - 1) / 2) * 0.2 * width / max(len(names) - 1, 1)
        th = np.array([(s["lo_rad"] + s["hi_rad"]) / 2 for s in sec]) + turn
        r = np.array([s["rate"] if s["rate"] is not None else np.nan for s in sec])
        ax.plot(np.append(th, th[0]), np.append(r, r[0]), color=f"C{k}", marker=MARKERS[k % len(MARKERS)],
                ls=LINESTYLES[k % len(LINESTYLES)], ms=6 - min(k, 3), label=c)
        counts = counts or [(s["lo_rad"], s["hi_rad"], s["n"]) for s in sec]
    if counts:
        # the runs per sector (the same samples for every controller: a paired design), outside the unit circle
        for lo, hi, n in counts:
            ax.text((lo + hi) / 2, 1.13, f"n={n}", ha="center", va="center", fontsize="small", color="0.3")
    ax.set_ylim(0, 1)
    ax.set_title(f"{summary['campaign']}: survival rate by push direction (0 = +x)\n"
                 "n: runs per sector, each controller", pad=24)
    fig.legend(loc="outside lower center", ncols=min(4, len(names)))
    fig.savefig(path, dpi=110)


def plot_ranking(summary: dict[str, Any], path: Path) -> None:
    """Survival rate per controller with its Wilson 95 % interval, best first."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.add_subplot()
    names = summary["ranking"]
    rates = [summary["per_controller"][c]["survival"] for c in names]
    r = np.array([x["rate"] if x["rate"] is not None else 0.0 for x in rates])
    lo = np.array([x["ci95"][0] if x["ci95"] else 0.0 for x in rates])
    hi = np.array([x["ci95"][1] if x["ci95"] else 0.0 for x in rates])
    ax.bar(names, r, yerr=[r - lo, hi - r], capsize=4, color=[f"C{k}" for k in range(len(names))])
    ax.set_ylim(0, 1)
    ax.set_ylabel("survival rate")
    ax.set_title(f"{summary['campaign']}: survival (Wilson 95 %)")
    ax.grid(axis="y", alpha=0.3)
    fig.savefig(path, dpi=110)


def write_report(out: Path, summary: dict[str, Any], figures: bool = True) -> list[Path]:
    """Write summary.json, summary.md and (with ``figures``) the three figures; returns the paths."""
    out = Path(out)
    write_json(out / "summary.json", summary)
    atomic_write_text(out / "summary.md", summary_markdown(summary))
    paths = [out / "summary.json", out / "summary.md"]
    if figures and summary["tasks_recorded"]:
        for name, fn in (("survival_vs_impulse.png", plot_survival_vs_impulse),
                         ("survival_vs_direction.png", plot_survival_vs_direction),
                         ("ranking.png", plot_ranking)):
            fn(summary, out / name)
            paths.append(out / name)
    return paths
