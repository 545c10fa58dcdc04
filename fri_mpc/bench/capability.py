"""Disturbance capability: the largest amplitude each controller survives with the foot flat.

The scenario (``benchmarks/capability.toml``) is the paper's disturbance
shape ``d = A (sin t, cos t)`` on a single NAO sole with a rigid foot. A run
*survives with the foot flat* when it does not fall and its demanded CoP
never leaves the sole by more than ``FLAT_TOL_M``. Survival is taken to be
monotone in ``A`` and the largest surviving amplitude is found by bisection.

The closed-form bound (formulation note, section 7): from rest at the origin
the bounded DCM needs a weighted mean CoP ``w integral e^{-w s} d(s) / w2 ds``
on each axis, ``A / (w2 + 1)`` for ``A cos t`` and ``A / (w (w2 + 1))`` for
``A sin t``; each must lie within the sole, so
``A_max = min(y_edge (w2 + 1), x_edge w (w2 + 1))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..build import build_run
from ..config import load_config
from ..model import LIPMParameters
from ..support import SupportPolygon

FLAT_TOL_M = 1e-6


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


@dataclass
class CapabilityResult:
    controller: str
    amplitude_mps2: float  # largest surviving amplitude found (lower end of the bracket)
    upper_mps2: float  # smallest failing amplitude found
    runs: int
    saturated: bool  # survived even the largest amplitude tried


def survives(path: Path, controller: str, amplitude: float, overrides: Sequence[str] = ()) -> bool:
    cfg = load_config(path, [f"controller.name={controller}", f"disturbance.sine_amplitude_mps2=[{amplitude!r}, {amplitude!r}]", *overrides])
    _, m = build_run(cfg).simulate()
    return (not m["fell"]) and m["support"]["cop_outside_max_m"] <= FLAT_TOL_M


def bisect_capability(
    path: Path,
    controller: str,
    low: float = 0.0,
    high: float = 4.0,
    tol: float = 0.01,
    overrides: Sequence[str] = (),
    progress: Callable[[float], None] | None = None,
) -> CapabilityResult:
    """Bisection on the amplitude to within ``tol`` [m/s^2]."""
    runs = 1
    if survives(path, controller, high, overrides):
        return CapabilityResult(controller, high, float("inf"), runs, True)
    lo, hi = low, high
    n_total = max(1, int(round((hi - lo) / tol)).bit_length())
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        runs += 1
        if survives(path, controller, mid, overrides):
            lo = mid
        else:
            hi = mid
        if progress is not None:
            progress(min(1.0, (runs - 1) / n_total))
    return CapabilityResult(controller, lo, hi, runs, False)


def model_and_sole(path: Path) -> tuple[LIPMParameters, SupportPolygon]:
    run = build_run(load_config(path))
    return run.params, run.support.polygon_at(0.0)
