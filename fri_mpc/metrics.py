"""Metrics of a run, as written to ``metrics.json``.

Tracking and estimation errors are taken over the error window
``[transient_s, end]``; support figures over the whole run. Keys carry units.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .simulation import SimulationLog

#: a demanded CoP counts as outside the polygon beyond this distance, in [m]
COP_OUTSIDE_TOL_M = 1e-9

# --- engine figures (MuJoCo plant) -----------------------------------------------------------
#: a foot whose normal is tilted more than this from vertical counts as rotating, in [rad] (0.5 degree)
FOOT_ROTATION_TILT_RAD = 0.5 * 3.141592653589793 / 180.0


def _foot_figures(log: SimulationLog, outside: np.ndarray, T: float) -> dict[str, Any]:
    """``support.foot_rotation_time_s`` and, where the engine measures a foot, ``foot_tilt_max_rad``.

    On an engine that logs ``foot_tilt_rad`` (MuJoCo) the rotation time is the
    time with the tilt above :data:`FOOT_ROTATION_TILT_RAD`; on the LIPM the
    time with the demanded ground CoP outside the sole (a flat foot rotates
    whenever the CoP it must carry lies outside it).
    """
    tilt = log.signals.get("foot_tilt_rad")
    if tilt is None:
        return {"foot_rotation_time_s": float(np.sum(outside) * T)}
    finite = tilt[np.isfinite(tilt)]
    return {
        "foot_rotation_time_s": float(np.sum(finite > FOOT_ROTATION_TILT_RAD) * T),
        "foot_tilt_max_rad": float(np.max(finite)) if finite.size else 0.0,
    }


def _lipm_residual_figures(sig: dict, win: np.ndarray, has_estimate: bool) -> dict[str, Any]:
    """On an engine that measures the LIPM's residual (the humanoid): its RMS and max over the error window,
    and the UDE's error against what it should estimate, the applied disturbance plus that residual."""
    r = sig["lipm_residual_mps2"][win]
    r = r[np.all(np.isfinite(r), axis=1)]
    norm = np.linalg.norm(r, axis=1)
    out: dict[str, Any] = {"rms_mps2": _rms(norm), "max_mps2": _max(norm), "ude_error_rms_mps2": None,
                           "ude_error_max_mps2": None}
    if has_estimate:
        e = sig["disturbance_seen_mps2"][win] - sig["disturbance_estimate_mps2"][win]
        e = np.linalg.norm(e[np.all(np.isfinite(e), axis=1)], axis=1)
        out["ude_error_rms_mps2"], out["ude_error_max_mps2"] = _rms(e), _max(e)
    return out
# --- end engine figures ------------------------------------------------------------------------


#: centred moving-average length (samples) that separates an estimate's noise
#: from its signal: 51 samples at 1 kHz pass everything below about 20 Hz
NOISE_WINDOW = 51


def _high_pass(a: np.ndarray, n: int) -> np.ndarray:
    """``a`` minus its centred ``n``-sample moving average (edges dropped)."""
    if a.size <= n:
        return np.zeros(0)
    smooth = np.convolve(a, np.ones(n) / n, mode="valid")
    half = n // 2
    return a[half : half + smooth.size] - smooth


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a * a))) if a.size else float("nan")


def _max(a: np.ndarray) -> float:
    return float(np.max(np.abs(a))) if a.size else float("nan")


def percentiles_us(samples: np.ndarray, which=(50, 95, 99)) -> dict[str, float]:
    """``median``, ``p95``, ``p99`` and ``max`` of timing samples in [us]."""
    s = np.asarray(samples, dtype=float)
    s = s[np.isfinite(s)]
    if s.size == 0:
        return {"median": None, "p95": None, "p99": None, "max": None}
    q = np.percentile(s, which)
    names = {50: "median", 95: "p95", 99: "p99"}
    out = {names[w]: float(v) for w, v in zip(which, q)}
    out["max"] = float(np.max(s))
    return out


def compute_metrics(log: SimulationLog, controller: str, config: str) -> dict[str, Any]:
    """The ``metrics.json`` record of one run."""
    sig = log.signals
    t = sig["time_s"]
    T = log.settings.control_period_s
    start = log.settings.transient_s
    end = float(t[-1]) if t.size else 0.0
    win = t >= start
    axes = {}
    has_estimate = bool(np.any(np.isfinite(sig["disturbance_estimate_mps2"])))
    for i, axis in enumerate("xy"):
        fri_err = sig["reference_fri_m"][win, i] - sig["fri_eq9_m"][win, i]
        com_err = sig["reference_com_m"][win, i] - sig["com_m"][win, i]
        entry = {
            "fri_error_rms_m": _rms(fri_err),
            "fri_error_max_m": _max(fri_err),
            "com_error_rms_m": _rms(com_err),
            "com_error_max_m": _max(com_err),
            "ude_error_rms_mps2": None,
            "ude_error_max_mps2": None,
        }
        entry["ude_noise_rms_mps2"] = None
        if has_estimate:
            ude_err = sig["disturbance_mps2"][win, i] - sig["disturbance_estimate_mps2"][win, i]
            entry["ude_error_rms_mps2"] = _rms(ude_err)
            entry["ude_error_max_mps2"] = _max(ude_err)
            entry["ude_noise_rms_mps2"] = _rms(_high_pass(sig["disturbance_estimate_mps2"][win, i], NOISE_WINDOW))
        axes[axis] = entry
    outside = sig["cop_outside_m"] > COP_OUTSIDE_TOL_M
    step_us = percentiles_us(sig["controller_step_us"], which=(50, 95))
    out: dict[str, Any] = {
        "engine": log.engine,
        "controller": controller,
        "config": config,
        "window_s": [float(start), end],
        "axes": axes,
        "support": {
            "cop_outside_fraction": float(np.mean(outside)) if outside.size else 0.0,
            "cop_outside_time_s": float(np.sum(outside) * T),
            "cop_outside_max_m": float(np.max(sig["cop_outside_m"])) if outside.size else 0.0,
            **_foot_figures(log, outside, T),
            "contact": log.contact,
        },
        "fell": bool(log.fell),
        "fall_time_s": log.fall_time_s,
        "fall_reason": log.fall_reason,
        "controller_step_us": {"median": step_us["median"], "p95": step_us["p95"], "max": step_us["max"]},
        "simulated_time_s": end,
    }
    if "lipm_residual_mps2" in sig:
        out["lipm_residual"] = _lipm_residual_figures(sig, win, has_estimate)
    for key, value in log.controller_report.items():
        out.setdefault(key, value)
    return out
