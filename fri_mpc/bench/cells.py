"""Table cells of the benchmark's report: what a number reads as, by one set of rules.

Every number in a table is read from a record of the run; nothing is typed
in. Formatting rules (written once here, stated in ``results.md``):

- bold marks the best value of a column among the controllers that did not
  fall, and only where at least two of them have a value and they differ (a
  lone survivor is not "best" at anything, least of all speed; nor is anyone
  when all read 0);
- a number is printed to three significant digits but never finer than what
  the column resolves (:data:`RESOLUTION`): a smaller value reads ``< 0.001``
  (in mm), not ``9.43e-10``;
- a length beyond :data:`DIVERGED_MM` is not a measurement but a run whose
  demand ran away after a fall: it reads ``diverged`` (:func:`length_mm_text`
  gives the same text to any script, e.g. ``examples/compare_controllers.py``).

This module imports neither matplotlib nor the simulator (numpy only).
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

#: a length in a table beyond this (10 m, a hundred NAO feet) is a numerical
#: run-away after a fall, not a distance; printed as "diverged", in [mm]
DIVERGED_MM = 1e4

#: finest step each kind of column resolves, in its unit: lengths to 1 um
#: (the demanded CoP is tested against the polygon at 1e-9 m, tracking errors
#: of interest are tenths of a mm), estimation errors to 1e-4 m/s^2, step
#: times to 0.1 us (perf_counter_ns over a few-us step)
RESOLUTION = {"mm": 1e-3, "mps2": 1e-4, "us": 0.1, "ratio": 1e-2, "percent": 0.1}

#: (column title, function of a record's metrics -> number or None, kind)
COLUMNS: tuple[tuple[str, Callable[[dict], Any], str], ...] = (
    ("FRI RMS x [mm]", lambda m: 1e3 * m["axes"]["x"]["fri_error_rms_m"], "mm"),
    ("FRI RMS y [mm]", lambda m: 1e3 * m["axes"]["y"]["fri_error_rms_m"], "mm"),
    ("CoM RMS [mm]", lambda m: 1e3 * max(m["axes"]["x"]["com_error_rms_m"], m["axes"]["y"]["com_error_rms_m"]), "mm"),
    ("UDE RMS [m/s^2]", lambda m: _maybe_max(m["axes"]["x"]["ude_error_rms_mps2"], m["axes"]["y"]["ude_error_rms_mps2"]), "mps2"),
    ("CoP outside max [mm]", lambda m: 1e3 * m["support"]["cop_outside_max_m"], "mm"),
    ("CoP outside [% of run]", lambda m: 100 * m["support"]["cop_outside_fraction"], "percent"),
    ("step median [us]", lambda m: m["controller_step_us"]["median"], "us"),
    ("real-time factor", lambda m: m.get("real_time_factor"), "ratio"),
)
LARGER_IS_BETTER = {"real-time factor"}

BOLD_RULE = ("Bold: the best value of a column among the controllers that did not fall (where at least two did "
             "not and their values differ); '< 0.001' is below the table's resolution; 'diverged': the demand ran "
             "away after a fall.")


def _maybe_max(a, b):
    if a is None or b is None:
        return None
    return max(a, b)


def metric(fn: Callable[[dict], Any], m: dict):
    """A column's value, or None when the metric is null (no sample in the error window)."""
    try:
        v = fn(m)
    except TypeError:  # None * 1e3: the run fell before the error window
        return None
    return v


def fmt_value(v: Any, kind: str = "") -> str:
    """One table cell by the rules of this module (three significant digits, the column's resolution)."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if not isinstance(v, (int, float)):
        return str(v)
    v = float(v)
    if not math.isfinite(v):
        return "-"
    if kind == "mm" and abs(v) > DIVERGED_MM:
        return "diverged"
    if v == 0:
        return "0"
    res = RESOLUTION.get(kind)
    if res is not None and abs(v) < res / 2:
        return f"< {res:g}"
    if res is None:
        return f"{v:.3g}"
    decimals = max(0, 2 - math.floor(math.log10(abs(v))))
    if res is not None:
        decimals = min(decimals, max(0, -math.floor(math.log10(res) + 1e-9)))
    return f"{v:.{decimals}f}"


def digits_for(tolerance: float) -> int:
    """Decimals that tell apart two values ``tolerance`` apart: one more than the tolerance's own.

    ``0.01`` -> 3 (1.0156 and 1.0234 read 1.016 and 1.023, not 1.02 twice).
    """
    return max(0, 1 - math.floor(math.log10(tolerance)))



def length_mm_text(value_m: float | None) -> str:
    """A length given in [m] as a table reads it in mm: three digits, ``< 0.001``, ``-`` or ``diverged``."""
    return fmt_value(None if value_m is None else 1e3 * value_m, "mm")


def is_diverged_m(value_m):
    """Whether a length in [m] (a number or an array) is a run-away, beyond :data:`DIVERGED_MM` or not finite.

    None (no value) is not diverged. The same rule as :func:`fmt_value`'s ``diverged`` for a finite length.
    """
    if value_m is None:
        return False
    return ~(np.abs(1e3 * np.asarray(value_m, dtype=float)) <= DIVERGED_MM)

