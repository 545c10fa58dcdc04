"""Figures of one run: the paper's Fig. 4 and Fig. 5, and the CoP against the sole.

All functions take a :class:`~fri_mpc.simulation.SimulationLog` and write a
PNG. Importing this module does not import matplotlib, and nothing here picks
matplotlib's backend: :func:`pyplot` imports it when a figure is drawn, under
whatever backend the program chose (the ``fri-mpc`` command picks the
non-interactive Agg when there is no display).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .io import atomic_write_bytes
from .simulation import SimulationLog
from .support import SupportSchedule

AXES = ("x", "y")


def pyplot():
    """``matplotlib.pyplot``, imported on first use (never at import of this module)."""
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path) -> None:
    """Write a figure as PNG atomically and close it."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130)
    pyplot().close(fig)
    atomic_write_bytes(path, buf.getvalue())


def error_limit(t: np.ndarray, err: np.ndarray, start_s: float, margin: float = 1.5) -> float | None:
    """Half-height of an error axis that shows the error window ``t >= start_s`` in full.

    ``margin`` times the largest finite ``|err|`` in the window; ``None`` when
    the window has no finite non-zero sample (leave matplotlib's autoscale).
    The transient before ``start_s`` may leave the frame: it is not in the
    metrics, and letting it set the scale squashes the error that is.
    """
    win = (t >= start_s) & np.isfinite(err)
    if not np.any(win):
        return None
    lim = float(np.max(np.abs(err[win])))
    return margin * lim if lim > 0 and np.isfinite(lim) else None


def signal_limits(t: np.ndarray, always: np.ndarray, windowed: np.ndarray, start_s: float,
                  pad: float = 0.08) -> tuple[float, float] | None:
    """y-limits that show ``always`` in full and ``windowed`` from ``start_s`` on, ``pad`` of the span either side.

    The start-up transient of ``windowed`` (before ``start_s``: not in the
    metrics) may leave the frame, so that a spike of a few cm in the first
    0.1 s does not squash a ramp of mm to a line. ``None`` when nothing is finite.
    """
    vals = [always[np.isfinite(always)], windowed[(t >= start_s) & np.isfinite(windowed)]]
    vals = [v for v in vals if v.size]
    if not vals:
        return None
    lo = min(float(v.min()) for v in vals)
    hi = max(float(v.max()) for v in vals)
    span = hi - lo if hi > lo else max(abs(hi), 1e-3)
    return lo - pad * span, hi + pad * span


def mark_off_scale(ax, t: np.ndarray, y: np.ndarray, lim: tuple[float, float], unit: str, color: str) -> int:
    """A marker at the frame's edge for each side ``y`` leaves, labelled with how far it goes; returns how many.

    The farthest sample beyond each limit gets a triangle on that edge,
    at its time, and its value in ``unit``.
    """
    lo, hi = lim
    drawn = 0
    for side, beyond in ((hi, y > hi), (lo, y < lo)):
        if not np.any(beyond):
            continue
        k = int(np.nanargmax(np.where(beyond, np.abs(y - side), -np.inf)))
        up = side == hi
        ax.plot([t[k]], [side], marker="^" if up else "v", color=color, ms=7, clip_on=False, zorder=6,
                ls="none")
        ax.annotate(f"{y[k]:.3g} {unit}, off scale", (t[k], side), xytext=(6, -10 if up else 4), textcoords="offset points",
                    fontsize=7, color=color)
        drawn += 1
    return drawn


def _window(ax, log: SimulationLog) -> None:
    ax.axvspan(0.0, log.settings.transient_s, color="0.92", lw=0, zorder=0)


def plot_fri(log: SimulationLog, path: str | Path, title: str = "") -> None:
    """Fig. 4: desired vs actual eq.-(9) FRI per axis, and the tracking error."""
    t = log["time_s"]
    fig, axs = pyplot().subplots(2, 2, figsize=(11, 6.2), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for i, axis in enumerate(AXES):
        top, bot = axs[0, i], axs[1, i]
        top.plot(t, 100 * log["reference_fri_m"][:, i], "k--", lw=1.6, label="desired $x_{FRI,des}$" if i == 0 else "desired $y_{FRI,des}$")
        top.plot(t, 100 * log["fri_eq9_m"][:, i], color="C0", lw=1.0, label="actual, eq. (9)")
        # the scale: the desired FRI and the actual one after the transient; a start-up spike is marked at the edge
        fri_cm = 100 * log["fri_eq9_m"][:, i]
        lim = signal_limits(t, 100 * log["reference_fri_m"][:, i], fri_cm, log.settings.transient_s)
        if lim is not None:
            top.set_ylim(*lim)
            mark_off_scale(top, t, fri_cm, lim, "cm", "C0")
        _window(top, log)
        top.set_ylabel(f"{axis}-FRI [cm]")
        top.set_title(f"({'ab'[i]}) {axis}-axis")
        top.grid(alpha=0.3)
        top.legend(loc="best", fontsize=8)
        err = log["reference_fri_m"][:, i] - log["fri_eq9_m"][:, i]
        bot.plot(t, 1000 * err, color="C3", lw=0.8)
        _window(bot, log)
        bot.set_ylabel("error [mm]")
        bot.set_xlabel("time [s]")
        bot.grid(alpha=0.3)
        lim = error_limit(t, 1000 * err, log.settings.transient_s)
        if lim is not None:
            bot.set_ylim(-lim, lim)
    fig.suptitle(title or "FRI trajectory tracking (grey: transient, excluded from metrics; a triangle: off scale)",
                 fontsize=11)
    fig.tight_layout()
    save_figure(fig, path)


def plot_ude(log: SimulationLog, path: str | Path, title: str = "") -> None:
    """Fig. 5: actual disturbance and its estimate per axis, and the estimation error."""
    t = log["time_s"]
    d, dh = log["disturbance_mps2"], log["disturbance_estimate_mps2"]
    fig, axs = pyplot().subplots(2, 2, figsize=(11, 6.2), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    has = np.any(np.isfinite(dh))
    for i, axis in enumerate(AXES):
        top, bot = axs[0, i], axs[1, i]
        top.plot(t, d[:, i], "k-", lw=1.6, label=f"actual $d_{axis}$")
        if has:
            top.plot(t, dh[:, i], "C1--", lw=1.2, label=f"estimate $\\hat d_{axis}$")
            bot.plot(t, d[:, i] - dh[:, i], color="C3", lw=0.8)
            lim = error_limit(t, d[:, i] - dh[:, i], log.settings.transient_s)
            if lim is not None:
                bot.set_ylim(-lim, lim)
        else:
            bot.text(0.5, 0.5, "no estimator in this controller", ha="center", va="center", transform=bot.transAxes)
        _window(bot, log)
        top.set_ylabel(f"$d_{axis}$ [m/s$^2$]")
        top.set_title(f"({'ab'[i]}) $d_{axis}$ and its estimate")
        top.grid(alpha=0.3)
        top.legend(loc="best", fontsize=8)
        bot.set_ylabel("error [m/s$^2$]")
        bot.set_xlabel("time [s]")
        bot.grid(alpha=0.3)
    fig.suptitle(title or "Disturbance estimation by the UDE", fontsize=11)
    fig.tight_layout()
    save_figure(fig, path)


def _draw_polygon(ax, verts, **kw) -> None:
    from matplotlib.patches import Polygon as PolygonPatch

    ax.add_patch(PolygonPatch(100 * np.asarray(verts), closed=True, **kw))


def plot_support(log: SimulationLog, support: SupportSchedule, path: str | Path, title: str = "") -> None:
    """Demanded CoP against the support polygon: from above, and over time."""
    t = log["time_s"]
    cop = log["cop_demanded_m"]
    out = log["cop_outside_m"]
    tilt = log.signals.get("foot_tilt_rad")  # a plant whose foot can tip (MuJoCo) logs it
    rows = 3 if tilt is None else 4
    fig = pyplot().figure(figsize=(12, 6 if tilt is None else 7.5))
    gs = fig.add_gridspec(rows, 2, width_ratios=[1.1, 1.4])
    ax = fig.add_subplot(gs[:, 0])
    sample_times = np.linspace(t[0], t[-1], 400) if len(t) else []
    drawn = set()
    for ts in sample_times:
        poly = support.polygon_at(float(ts))
        key = poly.vertices_m.tobytes()
        if poly.is_bounded and key not in drawn:
            drawn.add(key)
            _draw_polygon(ax, poly.vertices_m, facecolor="C2", alpha=0.15, edgecolor="C2", lw=1.5)
    for i, step in enumerate(support.steps_taken):  # a stepping support: where each foot landed
        x, y = 100 * np.asarray(step.landing_m)
        ax.plot(x, y, "kx", ms=9, mew=2, zorder=3, label="landed ankle" if i == 0 else None)
        ax.annotate(f"step {i + 1}: {step.touchdown_s:.2f} s", (x, y), textcoords="offset points", xytext=(6, 6),
                    fontsize=8)
    inside = out <= 1e-9
    ax.plot(100 * cop[:, 0], 100 * cop[:, 1], color="0.6", lw=0.5, zorder=1)
    ax.scatter(100 * cop[inside, 0], 100 * cop[inside, 1], s=2, color="C0", label="demanded CoP, inside", zorder=2)
    ax.scatter(100 * cop[~inside, 0], 100 * cop[~inside, 1], s=2, color="C3", label="demanded CoP, outside", zorder=2)
    ax.plot(100 * log["com_m"][:, 0], 100 * log["com_m"][:, 1], "k-", lw=1.0, label="CoM")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("y [cm]")
    ax.set_title("from above (green: support polygon)" if drawn else "from above (support unbounded: no polygon)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8, markerscale=4)
    ax.autoscale_view()

    polys = [support.polygon_at(float(ts)) for ts in t[:: max(1, len(t) // 400)]] if len(t) else []
    tt = t[:: max(1, len(t) // 400)]
    for i, axis in enumerate(AXES):
        a = fig.add_subplot(gs[i, 1])
        a.plot(t, 100 * cop[:, i], color="C0", lw=0.9)
        bounded = bool(polys) and polys[0].is_bounded
        if bounded:
            lo = [100 * p.vertices_m[:, i].min() for p in polys]
            hi = [100 * p.vertices_m[:, i].max() for p in polys]
            a.fill_between(tt, lo, hi, color="C2", alpha=0.15, step="post")
        if i == 0:  # the key in a title, where no legend box can cover a curve
            a.set_title("demanded CoP (blue)" + (" and the polygon's extent (green)" if bounded else ""), fontsize=9)
        a.set_ylabel(f"CoP {axis} [cm]")
        a.grid(alpha=0.3)
    a = fig.add_subplot(gs[2, 1])
    a.plot(t, 1000 * out, color="C3", lw=0.9)
    a.set_ylabel("outside [mm]")
    a.grid(alpha=0.3)
    frac = float(np.mean(out > 1e-9)) if len(out) else 0.0
    a.set_title(f"distance of the demanded CoP outside the polygon (outside {100 * frac:.1f} % of the run)", fontsize=9)
    if tilt is not None:
        a = fig.add_subplot(gs[3, 1])
        a.plot(t, np.degrees(tilt), color="C4", lw=0.9)
        a.axhline(0.5, color="0.4", lw=0.8, ls="--")
        a.set_ylabel("tilt [deg]")
        a.grid(alpha=0.3)
        a.set_title(f"foot tilt from the ground plane (dashed: the 0.5 deg rotation threshold; max "
                    f"{np.degrees(np.nanmax(tilt)) if len(tilt) else 0.0:.3g} deg)", fontsize=9)
    a.set_xlabel("time [s]")
    fig.suptitle(title or "Demanded CoP and the support polygon", fontsize=11)
    fig.tight_layout()
    save_figure(fig, path)
