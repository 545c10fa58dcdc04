"""Frequency response of the UDE's estimation error: closed form and closed loop.

For a disturbance ``A sin(om t)`` the estimation error ``d - dhat`` of a UDE
with filter ``Gf`` settles to a sinusoid of amplitude ``|1 - Gf(j om)| A``;
for the paper's first-order filter that is ``A tau om / sqrt(1 + (tau om)^2)``.
:func:`sweep` measures the same amplitude in the closed loop (``sfc_ude`` on
the LIPM, unbounded support, the disturbance on the x axis), by a
least-squares fit of ``a sin + b cos`` at ``om`` to the error once the
filter's transient has died out, and puts both side by side.

The filters are compared at one corner frequency ``1 / tau = wf``
(20 rad/s for Table I's ``tau = 0.05 s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

import ude

from .build import build_run
from .config import validate

#: filters compared by default, each with its [estimator] keys at corner 1 / tau
DEFAULT_FILTERS = ("first_order", "second_order", "double_zero_error")


def estimator_overrides(filter_name: str, corner_radps: float = 20.0) -> list[str]:
    """``--set`` overrides of one filter at the corner frequency ``corner_radps``."""
    tau = 1.0 / corner_radps
    return [
        f"estimator.filter={filter_name}",
        f"estimator.time_constant_s=[{tau!r}, {tau!r}]",
        f"estimator.natural_frequency_radps=[{corner_radps!r}, {corner_radps!r}]",
        "estimator.damping_ratio=[1.0, 1.0]",
    ]


def make_filter(filter_name: str, corner_radps: float = 20.0) -> "ude.Filter":
    """The ``ude`` filter that :func:`estimator_overrides` configures."""
    if filter_name == "second_order":
        return ude.make_filter(filter_name, natural_frequency_radps=corner_radps, damping_ratio=1.0)
    return ude.make_filter(filter_name, time_constant_s=1.0 / corner_radps)


def fit_amplitude(t: np.ndarray, e: np.ndarray, omega_radps: float) -> float:
    """Amplitude of the best fit ``a sin(om t) + b cos(om t)`` to ``e(t)`` (least squares)."""
    basis = np.column_stack([np.sin(omega_radps * t), np.cos(omega_radps * t)])
    (a, b), *_ = np.linalg.lstsq(basis, e, rcond=None)
    return float(math.hypot(a, b))


def simulated_error_amplitude(
    filter_name: str,
    omega_radps: float,
    amplitude_mps2: float = 2.0,
    corner_radps: float = 20.0,
    extra_overrides: Sequence[str] = (),
) -> dict:
    """Closed-loop steady amplitude of ``d - dhat`` for ``A sin(om t)`` on the x axis.

    Returns the amplitude and the estimate's noise (RMS of its high-pass part)
    from the run's metrics.
    """
    settle_s = 1.5
    window_s = max(1.0, min(math.pi / omega_radps, 10.0))
    overrides = [
        "controller.name=sfc_ude",
        "support.kind=unbounded",
        "reference.c1_m=[0.0, 0.0]",
        "reference.c2_m=[0.0, 0.0]",
        f"disturbance.sine_amplitude_mps2=[{amplitude_mps2!r}, 0.0]",
        f"disturbance.sine_frequency_radps=[{omega_radps!r}, 1.0]",
        "disturbance.sine_phase_rad=[0.0, 0.0]",
        f"simulation.duration_s={settle_s + window_s!r}",
        f"simulation.transient_s={settle_s!r}",
        *estimator_overrides(filter_name, corner_radps),
        *extra_overrides,
    ]
    run = build_run(validate({}, overrides, source="ude_response"))
    log, metrics = run.simulate()
    win = log["time_s"] >= settle_s
    err = log["disturbance_mps2"][win, 0] - log["disturbance_estimate_mps2"][win, 0]
    return {
        "error_amplitude_mps2": fit_amplitude(log["time_s"][win], err, omega_radps),
        "estimate_noise_rms_mps2": metrics["axes"]["x"]["ude_noise_rms_mps2"],
    }


@dataclass
class SweepResult:
    """Relative error amplitude ``|d - dhat| / A`` per filter and frequency."""

    omegas_radps: np.ndarray
    analytic: dict[str, np.ndarray]
    simulated: dict[str, np.ndarray]
    corner_radps: float

    def as_dict(self) -> dict:
        return {
            "corner_radps": self.corner_radps,
            "omegas_radps": self.omegas_radps.tolist(),
            "analytic_relative_error": {k: v.tolist() for k, v in self.analytic.items()},
            "simulated_relative_error": {k: v.tolist() for k, v in self.simulated.items()},
        }


def sweep(
    filters: Sequence[str] = DEFAULT_FILTERS,
    omegas_radps: Sequence[float] | None = None,
    corner_radps: float = 20.0,
    amplitude_mps2: float = 2.0,
    progress: Callable[[float], None] | None = None,
) -> SweepResult:
    """Analytic ``|1 - Gf(j om)|`` and its closed-loop measurement for each filter."""
    om = np.asarray(omegas_radps if omegas_radps is not None else np.geomspace(0.1, 50.0, 10), dtype=float)
    analytic, simulated = {}, {}
    total, done = len(filters) * len(om), 0
    for name in filters:
        analytic[name] = np.abs(make_filter(name, corner_radps).error_response(om))
        sim = []
        for w in om:
            sim.append(simulated_error_amplitude(name, float(w), amplitude_mps2, corner_radps)["error_amplitude_mps2"] / amplitude_mps2)
            done += 1
            if progress is not None:
                progress(done / total)
        simulated[name] = np.array(sim)
    return SweepResult(om, analytic, simulated, corner_radps)


def sweep_table(result: SweepResult) -> str:
    """The sweep as an aligned plain-text table: one row per frequency, two columns per filter."""
    head = ["om [rad/s]"]
    for f in result.analytic:
        head += [f"{f} closed form", f"{f} simulated"]
    rows = []
    for i, w in enumerate(result.omegas_radps):
        row = [f"{w:.3g}"]
        for f in result.analytic:
            row += [f"{result.analytic[f][i]:.4g}", f"{result.simulated[f][i]:.4g}"]
        rows.append(row)
    width = [max(len(r[j]) for r in [head, *rows]) for j in range(len(head))]
    lines = ["  ".join(c.rjust(w) for c, w in zip(r, width)) for r in [head, *rows]]
    lines.insert(1, "  ".join("-" * w for w in width))
    return "\n".join(lines)


def plot_sweep(result: SweepResult, path) -> None:
    """Bode magnitude of the estimation error: closed-form lines, simulated markers."""
    from .plots import pyplot, save_figure

    fig, ax = pyplot().subplots(figsize=(8, 5))
    dense = np.geomspace(result.omegas_radps.min() / 1.5, result.omegas_radps.max() * 1.5, 400)
    for i, name in enumerate(result.analytic):
        color = f"C{i}"
        ax.loglog(dense, np.abs(make_filter(name, result.corner_radps).error_response(dense)), color=color, lw=1.4,
                  label=f"{name}: |1 - Gf(j om)|")
        ax.loglog(result.omegas_radps, result.simulated[name], "o", color=color, ms=5, mfc="none",
                  label=f"{name}: closed-loop simulation")
    ax.axvline(1.0, color="0.5", ls=":", lw=1)
    ax.text(1.05, ax.get_ylim()[0] * 2, "paper: 1 rad/s", fontsize=8, color="0.4")
    ax.set_xlabel("disturbance frequency om [rad/s]")
    ax.set_ylabel("estimation error amplitude / disturbance amplitude [-]")
    ax.set_title(f"UDE estimation error, filters at corner {result.corner_radps:g} rad/s")
    ax.grid(which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    save_figure(fig, path)
