"""Side-by-side comparison of controllers on one scenario, through the Python API.

What it shows
-------------
Every packaged scenario (a file stem of ``configs/`` or of the benchmark's
scenarios, e.g. ``paper_double_support``, ``push``, ``walk``) can be run with
any registered controller by overriding one key, ``controller.name``. The
script runs several controllers on the same scenario and prints one table:
the FRI tracking error (RMS after the metrics' transient, per axis), the
largest distance of the demanded centre of pressure outside the support
polygon (the foot would rotate: docs/formulation.md, section 2 (The three FRI
quantities)), whether and when the robot fell, and the median controller step
time. With ``--plot out.png`` it also draws, for each controller over time,
the FRI error and how far the demanded CoP lies outside the polygon
(matplotlib, without touching its global backend).

Run it
------
::

    python examples/compare_controllers.py                         # paper_double_support, four controllers
    python examples/compare_controllers.py --scenario walk --plot walk.png
    python examples/compare_controllers.py --controllers sfc,sfc_ude --duration 2.0

It exits with status 2 on a bad argument (an unknown controller included).
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

import fri_mpc
from fri_mpc.bench.cells import DIVERGED_MM, is_diverged_m, length_mm_text

DEFAULT_SCENARIO = "paper_double_support"
DEFAULT_CONTROLLERS = ("sfc", "sfc_ude", "preview_ude", "mpc_ude")


def run_table(scenario: str, controllers, duration_s: float | None = None) -> list[dict]:
    """One row per controller: its name, its metrics and its log."""
    rows = []
    for name in controllers:
        overrides = {"controller.name": name}
        if duration_s is not None:
            overrides["simulation.duration_s"] = duration_s
        result = fri_mpc.simulate(scenario, overrides)
        rows.append({"controller": name, "metrics": result.metrics, "log": result.log})
    return rows


def format_table(rows: list[dict]) -> str:
    """The comparison as a plain-text table (lengths in mm, times in s and us)."""
    head = f"{'controller':<12} {'FRI RMS x [mm]':>14} {'FRI RMS y [mm]':>14} {'CoP out [mm]':>12} {'fell at [s]':>11} {'step [us]':>9}"
    lines = [head, "-" * len(head)]
    for row in rows:
        m = row["metrics"]
        # a run that fell inside the transient has no error window: NaN, shown as "-"
        # the bench's cells: a run-away demand after a fall reads "diverged", not 7.8e+13 mm
        fx, fy = (length_mm_text(m["axes"][a]["fri_error_rms_m"]) for a in "xy")
        out_text = length_mm_text(m["support"]["cop_outside_max_m"])
        fell = f"{m['fall_time_s']:.2f}" if m["fell"] else "-"
        step = m["controller_step_us"]["median"]
        step_text = f"{step:.1f}" if step is not None else "-"
        lines.append(f"{row['controller']:<12} {fx:>14} {fy:>14} {out_text:>12} {fell:>11} {step_text:>9}")
    if any("diverged" in line for line in lines[2:]):
        lines.append(f"diverged: beyond {DIVERGED_MM / 1e3:g} m, a demand that ran away after a fall (as in the bench)")
    return "\n".join(lines)


def _until_diverged(t: np.ndarray, value_m: np.ndarray):
    """``(t, value_mm)`` cut where the value first diverges (the bench's rule), and that time or None."""
    bad = is_diverged_m(value_m)
    if not bad.any():
        return t, 1e3 * value_m, None
    k = int(np.argmax(bad))
    return t[:k], 1e3 * value_m[:k], float(t[k])


def plot(rows: list[dict], scenario: str, path: str) -> None:
    """FRI error and distance of the demanded CoP outside the polygon, per controller, written to ``path``."""
    from matplotlib.figure import Figure  # no pyplot: the global backend is left alone

    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax_err, ax_cop = fig.subplots(2, 1, sharex=True)
    for k, row in enumerate(rows):
        log = row["log"]
        t = log["time_s"]
        color = f"C{k}"
        # past the bench's "diverged" length a curve is a run-away, not a distance: it stops there, marked x
        t_err, err_mm, gone_err = _until_diverged(t, np.max(np.abs(log["reference_fri_m"] - log["fri_eq9_m"]), axis=1))
        t_out, out_mm, gone_out = _until_diverged(t, log["cop_outside_m"])
        label = row["controller"] + ("" if gone_out is None and gone_err is None else " (diverged: x)")
        ax_err.plot(t_err, err_mm, color=color, label=label)
        ax_cop.plot(t_out, out_mm, color=color, label=label)
        for ax, gone, y in ((ax_err, gone_err, err_mm), (ax_cop, gone_out, out_mm)):
            if gone is not None:
                ax.plot([gone], [y[-1] if len(y) else DIVERGED_MM], "x", color=color, ms=8, mew=2)
    ax_err.set_ylabel("|FRI error|, worse axis [mm]")
    ax_err.set_yscale("log")
    ax_err.set_title(f"scenario {scenario}")
    ax_err.legend(loc="best", fontsize="small")
    ax_cop.set_ylabel("demanded CoP outside [mm]")
    ax_cop.set_yscale("symlog", linthresh=1.0)  # 0 (foot flat) stays visible; runaways end at their x
    ax_cop.set_ylim(bottom=0.0)
    if any(line.get_marker() == "x" for line in ax_cop.get_lines()):
        ax_cop.set_ylim(top=3.0 * DIVERGED_MM)  # the x of a run-away sits inside the frame
    ax_cop.set_xlabel("time [s]")
    fig.savefig(path, dpi=120)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help=f"a packaged scenario name or a path (default {DEFAULT_SCENARIO})")
    parser.add_argument("--controllers", default=",".join(DEFAULT_CONTROLLERS),
                        help="comma-separated controller names (default: %(default)s)")
    parser.add_argument("--duration", type=_positive_float, default=None, help="simulated time in s (default: the scenario's)")
    parser.add_argument("--plot", metavar="OUT.png", default=None, help="also write a figure to this file")
    args = parser.parse_args(argv)

    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    known = fri_mpc.controller_names()
    unknown = [n for n in names if n not in known]
    if not names or unknown:
        parser.error(f"--controllers {args.controllers!r}: expected names among {', '.join(known)}")
    try:
        rows = run_table(args.scenario, names, args.duration)
    except ValueError as exc:  # a refused scenario or value: one line, like the CLI
        print(f"compare_controllers: {exc}", file=sys.stderr)
        return 2
    print(f"scenario {args.scenario}")
    print(format_table(rows))
    if args.plot:
        plot(rows, args.scenario, args.plot)
        print(f"figure written to {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
