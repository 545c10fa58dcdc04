"""Figures of the benchmark's report: one function per figure, each reading the records of a run.

matplotlib is imported only when a figure is drawn (:func:`fri_mpc.plots.pyplot`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..plots import pyplot, save_figure
from .cells import digits_for, fmt_value


def _arr(rec, name):
    return np.asarray(rec["plot"][name], dtype=float)


def _scenario_series(records: Sequence[dict], name: str) -> tuple[np.ndarray, np.ndarray]:
    """``(time_s, values)`` of a scenario signal over the whole run (not cut at a fall).

    Records carry ``scenario_time_s`` and ``scenario_<name>`` (the reference
    and the true disturbance are functions of the scenario and time alone);
    an older record without them falls back to the longest record's log.
    """
    for r in records:
        if "scenario_time_s" in r["plot"]:
            return _arr(r, "scenario_time_s"), _arr(r, f"scenario_{name}")
    longest = max(records, key=lambda r: len(r["plot"]["time_s"]))
    return _arr(longest, "time_s"), _arr(longest, name)


def _label(r: dict) -> str:
    m = r["metrics"]
    return r["controller"] + (f" (fell at {m['fall_time_s']:.2f} s)" if m["fell"] else "")


#: how a fall is drawn: a thin solid line in the run's colour with an X at the top of the panel; no curve of
#: these figures is solid-and-thin with a marker, so it cannot be read as an estimate's or a run's line style
FALL_STYLE = {"ls": "-", "lw": 0.7, "alpha": 0.6}
FALL_MARKER = {"marker": "X", "ms": 7, "ls": "none", "clip_on": False, "zorder": 7}

#: line styles of the estimates: none of them is the fall marker's
ESTIMATE_STYLES = ("--", "-.", (0, (6, 2)), (0, (3, 1, 1, 1)), (0, (8, 2, 2, 2)))


def _mark_fall(ax, r: dict, color: str, top: bool = True) -> None:
    """A thin solid line at the time the run fell, with an X on the panel's top edge (``top``)."""
    if r["metrics"]["fell"] and r["metrics"]["fall_time_s"] is not None:
        t = r["metrics"]["fall_time_s"]
        ax.axvline(t, color=color, **FALL_STYLE)
        if top:
            ax.plot([t], [1.0], color=color, transform=ax.get_xaxis_transform(), **FALL_MARKER)


def _fall_handle():
    """The legend entry of the fall marker."""
    from matplotlib.lines import Line2D

    return Line2D([], [], color="0.3", lw=FALL_STYLE["lw"], marker=FALL_MARKER["marker"], ms=6, label="X: where a run fell")


def _x_end(records: Sequence[dict]) -> float:
    """The right end of a time axis: the longest run's end, with 3 % to spare when it ended early (a fall)."""
    end = _end_of_longest_run(records)
    full = max(float(_arr(r, "scenario_time_s")[-1]) if "scenario_time_s" in r["plot"] else end for r in records)
    return end if end >= full - 1e-9 else min(full, 1.03 * end)


def _end_of_longest_run(records: Sequence[dict]) -> float:
    """The last logged time of the longest run, in [s] (the x range of a figure whose runs all ended early)."""
    return max(float(_arr(r, "time_s")[-1]) for r in records if len(r["plot"]["time_s"]))


def _in_window(r: dict, name: str) -> np.ndarray:
    """A record's plot signal from the start of its error window (``metrics.window_s[0]``) on."""
    start = (r["metrics"].get("window_s") or [0.0])[0]
    return _arr(r, name)[_arr(r, "time_s") >= start]


def _legend_on_top(fig, ax, ncol: int, extra=()) -> None:
    """One legend above the panels, where it cannot cover a curve (``extra``: handles to add, e.g. the fall's)."""
    handles, labels = ax.get_legend_handles_labels()
    handles, labels = handles + list(extra), labels + [h.get_label() for h in extra]
    fig.legend(handles, labels, loc="upper center", ncol=ncol, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.955))


def signal_limits(curves: Sequence[np.ndarray], pad: float = 0.15) -> tuple[float, float] | None:
    """y-limits that show every finite sample of ``curves`` with ``pad`` of the span either side."""
    vals = [c[np.isfinite(c)] for c in curves if c.size]
    vals = [v for v in vals if v.size]
    if not vals:
        return None
    lo = min(float(v.min()) for v in vals)
    hi = max(float(v.max()) for v in vals)
    span = hi - lo
    if span <= 0:
        span = max(abs(hi), 1e-3)
    return lo - pad * span, hi + pad * span


def plot_fri_overlay(records: Sequence[dict], title: str, path: Path) -> None:
    """Desired and actual FRI of every controller, and the absolute error on a log scale.

    The desired FRI is the scenario's, over the whole run; the y-scale of the
    FRI panels is set by the desired FRI and the runs that did not fall (a
    fallen run leaves the frame; an X on a thin line marks its fall). The time
    axis ends with the longest run: when every run fell early the figure shows
    them, not 10 s of the desired FRI alone.
    """
    fig, axs = pyplot().subplots(2, 2, figsize=(12, 6.5), sharex=True, gridspec_kw={"height_ratios": [1.4, 1]})
    t_ref, ref = _scenario_series(records, "reference_fri_m")
    survivors = [r for r in records if not r["metrics"]["fell"]]
    for i, axis in enumerate("xy"):
        top, bot = axs[0, i], axs[1, i]
        top.plot(t_ref, 100 * ref[:, i], "k--", lw=1.8, label="desired", zorder=5)
        floor, peak, peak_all = np.inf, 0.0, 0.0
        for k, r in enumerate(records):
            t = _arr(r, "time_s")
            top.plot(t, 100 * _arr(r, "fri_eq9_m")[:, i], color=f"C{k}", lw=0.9, label=_label(r))
            err_mm = 1e3 * np.abs(_arr(r, "reference_fri_m")[:, i] - _arr(r, "fri_eq9_m")[:, i])
            # an error of exactly 0 (no disturbance yet) has no place on a log axis: left out, not clipped
            shown = np.where(err_mm > 0, err_mm, np.nan)
            bot.semilogy(t, shown, color=f"C{k}", lw=0.8)
            if np.any(np.isfinite(shown)):
                floor = min(floor, float(np.nanmin(shown)))
                peak_all = max(peak_all, float(np.nanmax(shown)))
                if not r["metrics"]["fell"]:
                    peak = max(peak, float(np.nanmax(shown)))
            _mark_fall(top, r, f"C{k}")
            _mark_fall(bot, r, f"C{k}", top=False)
        top.set_ylabel(f"{axis}-FRI (eq. 9) [cm]")
        top.grid(alpha=0.3)
        bot.set_ylabel("|error| [mm]")
        bot.set_xlabel("time [s]")
        bot.grid(alpha=0.3, which="both")
        # the scale: the desired FRI and the runs that stood, over the error window (the
        # transient before it, not in the metrics, may leave the frame as a fall does)
        if survivors:
            lim = signal_limits([100 * ref[:, i]] + [100 * _in_window(r, "fri_eq9_m")[:, i] for r in survivors])
        else:  # every run fell: their FRI up to the fall, less the run-away tails (2nd-98th percentile)
            both = np.concatenate([100 * ref[:, i]] + [100 * _arr(r, "fri_eq9_m")[:, i] for r in records])
            both = both[np.isfinite(both)]
            lim = signal_limits([np.percentile(both, [2, 98])]) if both.size else None
        if lim is not None:
            top.set_ylim(*lim)
        peak = peak or peak_all  # the runs that stood set the top; if none stood, all runs
        if np.isfinite(floor) and peak > 0:
            # at most eight decades below the largest error (the decay stays visible, float
            # round-off at 1e-12 mm does not set the scale), at least two (labelled decades, not
            # "3x10^1" minor ticks)
            bot.set_ylim(min(max(floor, peak * 1e-8) / 2, peak * 3e-2), peak * 3)
    falls = any(r["metrics"]["fell"] for r in records)
    axs[0, 0].set_xlim(0.0, _x_end(records))
    _legend_on_top(fig, axs[0, 0], ncol=min(4, len(records) + 1 + falls), extra=[_fall_handle()] if falls else [])
    fig.suptitle(f"{title}: FRI tracking, all controllers", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.955 - 0.028 * math.ceil((len(records) + 1 + falls) / 4)))
    save_figure(fig, path)


def _same_as(curves: dict[str, np.ndarray], name: str, tol: float) -> str | None:
    """The first earlier curve that ``curves[name]`` matches within ``tol`` everywhere, if any."""
    mine = curves[name]
    for other, c in curves.items():
        if other == name:
            return None
        if c.shape == mine.shape and np.all(np.abs(c - mine) <= tol):
            return other
    return None


def plot_ude_overlay(records: Sequence[dict], title: str, path: Path) -> None:
    """True disturbance (the scenario's, over the whole run) and each estimating controller's estimate.

    The y-scale is set by the true disturbance and the estimates of the runs
    that did not fall, so an estimate that ran to its clip of +-100 m/s^2 in a
    fall does not flatten the others; an X on a thin line marks each fall (no
    estimate is drawn dotted, so none looks like that marker). Estimates
    that coincide with an earlier one (within 1 % of the scale) say so in the
    legend, since they hide each other.
    """
    recs = [r for r in records if np.any(np.isfinite(_arr(r, "disturbance_estimate_mps2")))]
    t_d, d = _scenario_series(records, "disturbance_mps2")
    fig, axs = pyplot().subplots(1, 2, figsize=(12, 4.2), sharex=True)
    styles = ESTIMATE_STYLES
    lims = [signal_limits([d[:, i]] + [_arr(r, "disturbance_estimate_mps2")[:, i] for r in recs
                                       if not r["metrics"]["fell"]]) for i in range(2)]
    scale = max([hi - lo for lo, hi in (lim for lim in lims if lim)] or [1.0])
    curves = {r["controller"]: _arr(r, "disturbance_estimate_mps2") for r in recs}
    labels = {}
    for r in recs:
        labels[r["controller"]] = _label(r)
        twin = _same_as(curves, r["controller"], 0.01 * scale)
        if twin is not None:
            labels[r["controller"]] += f" (same as {twin}, hidden under it)"
    for i, axis in enumerate("xy"):
        ax = axs[i]
        ax.plot(t_d, d[:, i], "k-", lw=2, label="true d", zorder=1)
        for k, r in enumerate(recs):
            ax.plot(_arr(r, "time_s"), _arr(r, "disturbance_estimate_mps2")[:, i], ls=styles[k % len(styles)],
                    color=f"C{k}", lw=1.2, label=labels[r["controller"]], zorder=2)
            _mark_fall(ax, r, f"C{k}")
        if lims[i] is not None:
            ax.set_ylim(*lims[i])
        ax.set_ylabel(f"$d_{axis}$ [m/s$^2$]")
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    falls = any(r["metrics"]["fell"] for r in recs)
    axs[0].set_xlim(0.0, _x_end(records))
    _legend_on_top(fig, axs[0], ncol=min(4, len(recs) + 1 + falls), extra=[_fall_handle()] if falls else [])
    fig.suptitle(f"{title}: disturbance and its estimates (scale: true d and the runs that did not fall)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.955 - 0.045 * math.ceil((len(recs) + 1 + falls) / 4)))
    save_figure(fig, path)


def plot_cop_grid(records: Sequence[dict], title: str, path: Path) -> None:
    """Demanded CoP against the support polygon(s), one panel per controller, from above.

    Polygons are filled with one opaque light green and outlined, so the many
    overlapping polygons of a walk read as one support area with its
    footprints, not as darkening blobs. The view frames the polygons and the
    CoM path with a 2 cm margin.
    """
    from matplotlib.patches import Polygon as Patch

    n = len(records)
    cols = min(n, 3)
    rows = int(math.ceil(n / cols))
    fig, axs = pyplot().subplots(rows, cols, figsize=(4.2 * cols, 4.1 * rows), squeeze=False)
    any_polygon = False
    for k, r in enumerate(records):
        ax = axs[k // cols, k % cols]
        for verts in r["plot"]["polygons_m"]:
            any_polygon = True
            ax.add_patch(Patch(100 * np.asarray(verts), closed=True, facecolor="#dcefdc", edgecolor="C2",
                               lw=0.7, zorder=0))
        cop = _arr(r, "cop_demanded_m")
        ax.plot(100 * cop[:, 0], 100 * cop[:, 1], lw=0.7, color="C0", label="demanded CoP", zorder=2)
        com = _arr(r, "com_m")
        ax.plot(100 * com[:, 0], 100 * com[:, 1], lw=1.0, color="k", label="CoM", zorder=3)
        m = r["metrics"]
        out_text = fmt_value(1e3 * m["support"]["cop_outside_max_m"], "mm")
        out_text += "" if out_text in ("-", "diverged") else " mm"
        outside = f": outside max {out_text}" if r["plot"]["polygons_m"] else ""
        ax.set_title(f"{r['controller']}{outside}" + (f", fell at {m['fall_time_s']:.2f} s" if m["fell"] else ""),
                     fontsize=9)
        ax.grid(alpha=0.3)
        ax.set_xlabel("x [cm]")
        ax.set_ylabel("y [cm]")
        # the view: the polygons and the CoM path (and the demand when nothing bounds it),
        # plus 2 cm; a demand that runs away after a fall leaves the frame
        polys = [100 * np.asarray(v) for v in r["plot"]["polygons_m"]]
        pts = polys + [100 * com] + ([] if polys else [100 * cop])
        pts = np.vstack([p for p in pts if len(p)])
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if len(pts):
            lo, hi = pts.min(axis=0) - 2.0, pts.max(axis=0) + 2.0
            # widen the shorter side to the panel's shape (about 1.15 wide per 1 high), so that
            # with equal scales the panel is filled rather than shrunk to a strip
            centre, span = (lo + hi) / 2, hi - lo
            span = np.maximum(span, [1.15 * span[1], span[0] / 1.15])
            ax.set_xlim(centre[0] - span[0] / 2, centre[0] + span[0] / 2)
            ax.set_ylim(centre[1] - span[1] / 2, centre[1] + span[1] / 2)
            mark_demand_off_frame(ax, 100 * cop, m["support"]["cop_outside_max_m"])
        ax.set_aspect("equal", adjustable="box")
    for k in range(n, rows * cols):
        axs[k // cols, k % cols].axis("off")
    axs[0, 0].legend(fontsize=7, loc="best")
    what = "the support polygons (green)" if any_polygon else "no support polygon (unbounded: any CoP allowed)"
    fig.suptitle(f"{title}: demanded CoP and {what}", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def mark_demand_off_frame(ax, cop_cm: np.ndarray, outside_max_m: float | None) -> bool:
    """An arrow at the frame's edge towards the demanded CoP's farthest point beyond it, with how far outside
    the sole the demand went; nothing when the whole demand is in the frame. Returns whether it drew one."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    pts = cop_cm[np.all(np.isfinite(cop_cm), axis=1)]
    centre, half = np.array([(x0 + x1) / 2, (y0 + y1) / 2]), np.array([(x1 - x0) / 2, (y1 - y0) / 2])
    beyond = np.any(np.abs(pts - centre) > half, axis=1) if len(pts) else np.zeros(0, bool)
    if not np.any(beyond):
        return False
    far = pts[beyond][int(np.argmax(np.max(np.abs(pts[beyond] - centre) / half, axis=1)))]
    tip = np.clip(far, centre - half, centre + half)  # the frame's point nearest the farthest demand
    out = (far - tip) / np.linalg.norm(far - tip)
    tail = tip - 0.3 * float(np.min(half)) * out
    tail[0] = np.clip(tail[0], centre[0] - 0.3 * half[0], centre[0] + 0.3 * half[0])  # the label stays in the panel
    text = fmt_value(None if outside_max_m is None else 1e3 * outside_max_m, "mm")
    text = ("demand beyond the frame: " + ("it diverged" if text == "diverged" else
                                           f"up to {text} mm outside the sole" if text != "-" else "off the frame"))
    ax.annotate(text, xy=tip, xytext=tail, fontsize=7, color="C3", ha="center", va="center", zorder=8,
                arrowprops={"arrowstyle": "-|>", "color": "C3", "lw": 1.2},
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8})
    return True


def plot_step_times(records: Sequence[dict], controllers: Sequence[str], path: Path) -> None:
    """Median and p95 controller step time per controller (median over its runs), on a linear axis from 0."""
    med, p95 = [], []
    for c in controllers:
        ms = [r["metrics"]["controller_step_us"] for r in records if r["controller"] == c]
        ms = [m for m in ms if m["median"] is not None]
        med.append(float(np.median([m["median"] for m in ms])) if ms else np.nan)
        p95.append(float(np.median([m["p95"] for m in ms])) if ms else np.nan)
    x = np.arange(len(controllers))
    fig, ax = pyplot().subplots(figsize=(max(6, 1.3 * len(controllers)), 4))
    b1 = ax.bar(x - 0.2, med, 0.4, label="median")
    b2 = ax.bar(x + 0.2, p95, 0.4, label="p95")
    ax.bar_label(b1, fmt="%.0f", fontsize=7, padding=1)
    ax.bar_label(b2, fmt="%.0f", fontsize=7, padding=1)
    ax.set_xticks(x, controllers)
    top = np.nanmax([*med, *p95, 0.0]) if len(controllers) else 0.0
    ax.set_ylim(0, 1.15 * top if top > 0 else 1.0)
    ax.set_ylabel("controller step [us]")
    ax.set_title("controller step time in closed loop (median over scenarios)")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(loc="upper left")
    fig.tight_layout()
    save_figure(fig, path)


def plot_capability(capability: dict, path: Path) -> None:
    """The capability figure: one panel per robot, ``A / bound`` of every controller on every shape.

    Without per-shape sweeps (an older ``results.json``): the paper's shape on the NAO, in m/s^2.
    """
    if not capability.get("sweeps"):
        _plot_capability_sine(capability, path)
        return
    recs = capability["sweeps"]
    labels = {rb["robot"]: rb for rb in capability.get("robots", [])}
    robots = list(dict.fromkeys(r["robot"] for r in recs))
    shapes = list(dict.fromkeys(r["sweep"] for r in recs))
    ctrls = list(dict.fromkeys(r["controller"] for r in recs))
    width = 0.8 / max(1, len(ctrls))
    fig, axes = pyplot().subplots(len(robots), 1, figsize=(max(8, 1.9 * len(shapes)), 3.4 * len(robots)),
                                  squeeze=False)
    for ax, robot in zip(axes[:, 0], robots):
        by = {(r["sweep"], r["controller"]): r for r in recs if r["robot"] == robot}
        for j, c in enumerate(ctrls):
            vals = [by[(sh, c)]["ratio_to_bound"] if (sh, c) in by else np.nan for sh in shapes]
            x = np.arange(len(shapes)) + (j - (len(ctrls) - 1) / 2) * width
            bars = ax.bar(x, vals, width, label=c, color=f"C{j}",
                          edgecolor="k" if c == "mpc_ude" else "none", linewidth=0.8)
            if c == "mpc_ude":  # its ratio written up the middle of its own bar: never over a neighbour or the bound
                ax.bar_label(bars, fmt="%.3f", fontsize=7, label_type="center", rotation=90, color="white",
                             fontweight="bold")
        ax.axhline(1.0, color="k", ls="--", lw=1.2, label="closed-form bound")
        ax.axhline(0.9, color="0.4", ls=":", lw=1.0, label="0.9 of the bound")
        bounds = [next((r["bound_mps2"] for r in recs if r["robot"] == robot and r["sweep"] == sh), np.nan)
                  for sh in shapes]
        ax.set_xticks(range(len(shapes)), [f"{sh}\nbound {b:.3f} m/s$^2$" for sh, b in zip(shapes, bounds)],
                      fontsize=8)
        top = np.nanmax([r["ratio_to_bound"] for r in recs if r["robot"] == robot] + [1.0])
        ax.set_ylim(0, max(1.15, 1.05 * top))
        ax.set_ylabel("largest A / bound")
        rb = labels.get(robot)
        title = robot if rb is None else (f"{rb['label']}: m = {rb['mass_kg']:g} kg, z$_c$ = {rb['com_height_m']:g} m, "
                                          f"sole {rb['sole_x_m'][1] - rb['sole_x_m'][0]:.3g} x "
                                          f"{rb['sole_y_m'][1] - rb['sole_y_m'][0]:.3g} m")
        ax.set_title(f"{title} (rigid foot, from rest; survived with the foot flat)", fontsize=10)
        ax.grid(alpha=0.3, axis="y")
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=min(len(names), 5), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.07 if len(names) > 5 else 0.04, 1, 1))
    save_figure(fig, path)


def _plot_capability_sine(capability: dict, path: Path) -> None:
    rows = capability["controllers"]
    names = [r["controller"] for r in rows]
    vals = [r["amplitude_mps2"] for r in rows]
    fig, ax = pyplot().subplots(figsize=(max(6, 1.2 * len(names)), 4))
    bars = ax.bar(range(len(names)), vals, color=["C0" if not r["saturated"] else "C1" for r in rows])
    nd = digits_for(capability.get("tolerance_mps2", 0.01))
    ax.bar_label(bars, fmt=f"%.{nd}f", fontsize=7, padding=1)
    ax.axhline(capability["bound_mps2"], color="k", ls="--", lw=1.5, label=f"closed-form bound {capability['bound_mps2']:.3f} m/s$^2$")
    ax.set_xticks(range(len(names)), names)
    ax.set_ylabel("largest A survived flat-footed [m/s$^2$]")
    ax.set_title("d = A (sin t, cos t) on the NAO left sole, rigid foot")
    ax.grid(alpha=0.3, axis="y")
    ax.set_ylim(0, 1.25 * max([capability["bound_mps2"], *vals]))
    ax.legend(loc="upper left")
    fig.tight_layout()
    save_figure(fig, path)


def plot_humanoid_capability(capability: dict, path: Path) -> None:
    """The G1's push capability: per direction, the largest 0.1 s pelvis push of each controller [N], beside the
    hull's LIPM bound (dashed) and 0.85 of it (dotted)."""
    recs = capability["records"]
    dirs = list(dict.fromkeys(r["direction"] for r in recs))
    ctrls = list(dict.fromkeys(r["controller"] for r in recs))
    by = {(r["direction"], r["controller"]): r for r in recs}
    width = 0.8 / max(1, len(ctrls))
    fig, ax = pyplot().subplots(figsize=(max(7, 2.4 * len(dirs)), 4))
    for j, c in enumerate(ctrls):
        x = np.arange(len(dirs)) + (j - (len(ctrls) - 1) / 2) * width
        vals = [by[(d, c)]["force_N"] if (d, c) in by else np.nan for d in dirs]
        bars = ax.bar(x, vals, width, label=c, color=f"C{j}", edgecolor="k" if c == "mpc_ude" else "none", linewidth=0.8)
        ax.bar_label(bars, fmt="%.0f", fontsize=7, padding=1)
    for i, d in enumerate(dirs):
        b = capability["bounds_N"][d]
        ax.hlines(b, i - 0.45, i + 0.45, colors="k", linestyles="--", lw=1.2, label="LIPM bound" if i == 0 else None)
        ax.hlines(0.85 * b, i - 0.45, i + 0.45, colors="0.4", linestyles=":", lw=1.0,
                  label="0.85 of the bound" if i == 0 else None)
    ax.set_xticks(range(len(dirs)), [f"{d}\nbound {capability['bounds_N'][d]:.0f} N" for d in dirs])
    ax.set_ylabel("largest push survived flat-footed [N]")
    ax.set_title(f"G1: {capability['push_duration_s']:g} s pelvis push from standing "
                 f"(bisection to {capability['tolerance_N']:g} N)", fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    top = max([r["force_N"] for r in recs if math.isfinite(r["force_N"])] + list(capability["bounds_N"].values()))
    ax.set_ylim(0, 1.2 * top)
    ax.legend(loc="upper left", fontsize=8, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)


def plot_humanoid_walk(walking: dict, path: Path) -> None:
    """The G1's walk from above, one panel per controller: the planned footprints, the CoM path on the G1 and on
    the exact LIPM (the same plan), and the G1's measured CoP."""
    recs = walking["records"]
    ctrls = list(dict.fromkeys(r["controller"] for r in recs))
    by = {(r["controller"], r["engine"]): r for r in recs}
    fig, axes = pyplot().subplots(len(ctrls), 1, figsize=(11, 2.4 * len(ctrls) + 1.2), squeeze=False,
                                  layout="constrained")
    for ax, c in zip(axes[:, 0], ctrls):
        g1, lipm = by.get((c, "humanoid")), by.get((c, "lipm"))
        for k, poly in enumerate((g1 or {}).get("footprints_m", [])):
            v = np.asarray(poly + poly[:1])
            ax.fill(v[:, 0], v[:, 1], color="0.85", edgecolor="0.5", linewidth=0.6,
                    label="planned footprints" if k == 0 else None)
        if g1 is not None:
            cop = np.asarray(g1["cop_path_m"])
            ax.plot(cop[:, 0], cop[:, 1], ".", ms=1.2, color="C1", label="G1: measured CoP")
            com = np.asarray(g1["com_path_m"])
            ax.plot(com[:, 0], com[:, 1], "-", color="C0", lw=1.4,
                    label="G1: CoM" + (f" (fell at {g1['fall_time_s']:.2f} s)" if g1["fell"] else ""))
        if lipm is not None:
            com = np.asarray(lipm["com_path_m"])
            ax.plot(com[:, 0], com[:, 1], "--", color="k", lw=1.0, label="exact LIPM: CoM")
        ratio = walking["ratio_g1_to_lipm"].get(c, float("nan"))
        ax.set_title(f"{c}: FRI RMS on the G1 {ratio:.2f}x the LIPM's", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8, markerscale=6)
    fig.suptitle(f"{walking['config']}: the G1 and the exact LIPM walk the same plan (from above)", fontsize=11)
    save_figure(fig, path)
