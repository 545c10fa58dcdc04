"""Statistics of a campaign: survival rates with intervals, survival against impulse and direction.

Survival is ``not fell`` in a task that ran; error records are counted apart
and left out of every rate.

**Rates.** A rate ``k / n`` comes with its Wilson score 95 % interval (the
set of ``p`` whose score test ``|k - n p| / sqrt(n p (1 - p)) <= z`` is not
rejected), computed by :func:`scipy.stats.binomtest`. Unlike the Wald
interval it stays inside [0, 1] and keeps its coverage near 0 and 1, where
survival rates of good controllers live.

**Survival against impulse.** Binned rates with Wilson intervals, and a
logistic model ``P(survive | J) = 1 / (1 + exp(-(a + b J)))`` fitted by
maximum likelihood (:func:`scipy.optimize.minimize` on the Bernoulli
log-likelihood with its exact gradient; the covariance ``V`` of ``(a, b)``
is the inverse of the observed information ``X^T diag(p (1 - p)) X``). The
50 % survival impulse is ``J50 = -a / b``.

Its interval is **Fieller's**: ``J50 = theta`` exactly when the linear
predictor ``a + b theta`` is zero, and ``a + b theta`` is a linear function
of the estimates with variance ``V_aa + 2 theta V_ab + theta^2 V_bb``. The
95 % interval is every ``theta`` at which the Wald test of
``a + b theta = 0`` is not rejected:
``(a + b theta)^2 <= z^2 (V_aa + 2 theta V_ab + theta^2 V_bb)``, a quadratic
inequality in ``theta``. When ``b^2 > z^2 V_bb`` (the slope is significant)
its solution is the finite interval between the two roots; otherwise the set
is unbounded and no interval is reported. Fieller's interval is not forced
to be symmetric about ``J50``, which the ratio ``-a / b`` is not; the
delta-method standard error
``sqrt(g^T V g)``, ``g = (-1 / b, a / b^2)``, is reported beside it.
A sample where an impulse threshold separates survivors from falls
completely has no maximum-likelihood fit; that is reported, with the
threshold bracket, instead of a fit.

**Direction.** Rates in equal sectors of the push direction (mod 2 pi).

**Two definitions of survival.** ``survival`` is no fall. ``flat_foot`` is
no fall *and* no foot rotation (``foot_rotation_time_s == 0``: on the LIPM
engine the demanded CoP never left the sole, whose edge clipped it; on
MuJoCo the foot never tilted past 0.5 degree). On the LIPM engine with
``rigid_foot`` a run whose CoP demand was clipped at the sole's edge does
not fall there, although a real foot would have tipped: flat-footed survival
is the figure that answers "would the robot stay up" on that engine. Both
come with the same statistics (rate, impulse bins, logistic fit, direction
sectors). A record without the rotation figure (``None``: an engine that does
not measure it) counts as flat.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

#: two-sided 95 % normal quantile, scipy.stats.norm.ppf(0.975)
Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float] | None:
    """Wilson score interval of a binomial proportion ``k / n`` (``None`` when ``n = 0``)."""
    if n <= 0:
        return None
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def rate(k: int, n: int) -> dict[str, Any]:
    """``{"n", "survived", "rate", "ci95"}`` of ``k`` survivors among ``n``."""
    return {"n": int(n), "survived": int(k), "rate": (k / n) if n else None, "ci95": wilson_interval(k, n)}


def binned_rates(x: np.ndarray, y: np.ndarray, edges: np.ndarray) -> list[dict[str, Any]]:
    """Rates of ``y`` (0/1) in the bins ``[edges[j], edges[j+1])`` of ``x`` (the last bin closed)."""
    out = []
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    for j in range(len(edges) - 1):
        sel = idx == j
        r = rate(int(np.sum(y[sel])), int(np.sum(sel)))
        r.update(lo=float(edges[j]), hi=float(edges[j + 1]))
        out.append(r)
    return out


def _nll(theta: np.ndarray, z: np.ndarray, y: np.ndarray) -> tuple[float, np.ndarray]:
    eta = theta[0] + theta[1] * z
    # -log L = sum log(1 + e^eta) - y eta, written stably with logaddexp
    f = float(np.sum(np.logaddexp(0.0, eta) - y * eta))
    from scipy.special import expit

    r = expit(eta) - y
    return f, np.array([np.sum(r), np.sum(r * z)])


def logistic_fit(x: Sequence[float], y: Sequence[int], z: float = Z95) -> dict[str, Any]:
    """Fit ``P(y = 1 | x) = 1 / (1 + exp(-(a + b x)))``; ``x50 = -a / b`` with Fieller's interval.

    Returns ``{"a", "b", "cov", "x50", "x50_ci95", "x50_se_delta", "n", "note"}``;
    the fit fields are ``None`` when there is no fit (one outcome only, or
    complete separation: then ``note`` says so and ``separation`` brackets the threshold).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    out: dict[str, Any] = {"n": int(x.size), "a": None, "b": None, "cov": None, "x50": None, "x50_ci95": None,
                           "x50_se_delta": None, "note": "", "method": "maximum likelihood; x50 interval: Fieller"}
    if x.size < 3 or y.min() == y.max():
        out["note"] = "no fit: fewer than 3 samples or a single outcome"
        return out
    ones, zeros = x[y == 1], x[y == 0]
    if ones.max() < zeros.min() or zeros.max() < ones.min():
        lo, hi = (ones.max(), zeros.min()) if ones.max() < zeros.min() else (zeros.max(), ones.min())
        out["note"] = "no fit: complete separation (the threshold lies in the bracket)"
        out["separation"] = [float(lo), float(hi)]
        return out
    from scipy.optimize import minimize
    from scipy.special import expit

    mu, sd = float(np.mean(x)), float(np.std(x)) or 1.0
    zs = (x - mu) / sd  # fitted in standard units, then mapped back (the MLE is invariant)
    res = minimize(_nll, np.zeros(2), args=(zs, y), jac=True, method="BFGS", options={"gtol": 1e-9, "maxiter": 500})
    a_s, b_s = res.x
    a, b = a_s - b_s * mu / sd, b_s / sd
    p = expit(a + b * x)
    w = p * (1.0 - p)
    info = np.array([[np.sum(w), np.sum(w * x)], [np.sum(w * x), np.sum(w * x * x)]])
    try:
        cov = np.linalg.inv(info)
    except np.linalg.LinAlgError:
        out["note"] = "no fit: singular information matrix"
        return out
    out.update(a=float(a), b=float(b), cov=cov.tolist(), converged=bool(res.success))
    if b == 0:
        out["note"] = "zero slope: no 50 % point"
        return out
    x50 = -a / b
    g = np.array([-1.0 / b, a / b**2])
    out["x50"] = float(x50)
    out["x50_se_delta"] = float(math.sqrt(max(g @ cov @ g, 0.0)))
    vaa, vab, vbb = cov[0, 0], cov[0, 1], cov[1, 1]
    qa = b * b - z * z * vbb
    qb = 2.0 * (a * b - z * z * vab)
    qc = a * a - z * z * vaa
    disc = qb * qb - 4.0 * qa * qc
    if qa > 0 and disc >= 0:
        r = math.sqrt(disc)
        out["x50_ci95"] = sorted([(-qb - r) / (2 * qa), (-qb + r) / (2 * qa)])
    else:
        out["note"] = "slope not significant at 95 %: the interval of x50 is unbounded"
    if not res.success:
        out["note"] = (out["note"] + "; " if out["note"] else "") + f"optimizer: {res.message}"
    return out


def logistic_band(fit: dict[str, Any], xs: np.ndarray, z: float = Z95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fitted curve at ``xs`` and its pointwise 95 % band (Wald on the linear predictor, mapped through the logistic)."""
    from scipy.special import expit

    a, b = fit["a"], fit["b"]
    cov = np.asarray(fit["cov"])
    eta = a + b * xs
    se = np.sqrt(np.maximum(cov[0, 0] + 2 * xs * cov[0, 1] + xs * xs * cov[1, 1], 0.0))
    return expit(eta), expit(eta - z * se), expit(eta + z * se)


def direction_rates(direction_rad: np.ndarray, y: np.ndarray, sectors: int = 8) -> list[dict[str, Any]]:
    """Rates in ``sectors`` equal sectors of the direction mod 2 pi (sector j starts at 2 pi j / sectors)."""
    d = np.mod(direction_rad, 2 * math.pi)
    edges = np.linspace(0.0, 2 * math.pi, sectors + 1)
    out = []
    for r in binned_rates(d, y, edges):
        r["lo_rad"], r["hi_rad"] = r.pop("lo"), r.pop("hi")
        out.append(r)
    return out


def foot_rotated(record: dict[str, Any]) -> bool:
    """Whether the run's foot rotated (``foot_rotation_time_s > 0``; ``None``, not measured: no)."""
    rot = record.get("foot_rotation_time_s")
    return rot is not None and rot > 0.0


def survival_statistics(y: np.ndarray, impulse: np.ndarray, direction_rad: np.ndarray, impulse_edges: np.ndarray,
                        sectors: int = 8) -> dict[str, Any]:
    """``{"survival", "vs_impulse", "logistic_impulse", "vs_direction"}`` of the outcomes ``y`` (1: survived)."""
    if not y.size:
        return {"survival": rate(0, 0), "vs_impulse": [], "logistic_impulse": logistic_fit([], []), "vs_direction": []}
    return {
        "survival": rate(int(y.sum()), y.size),
        "vs_impulse": binned_rates(impulse, y, impulse_edges),
        "logistic_impulse": logistic_fit(impulse, y),
        "vs_direction": direction_rates(direction_rad, y, sectors),
    }


def controller_summary(
    records: Sequence[dict[str, Any]],
    impulse_edges: np.ndarray,
    command: Callable[[dict[str, Any]], str],
    sectors: int = 8,
) -> dict[str, Any]:
    """Survival statistics of one controller's records; ``command(record)`` reproduces a run."""
    ok = [r for r in records if r["error"] is None]
    errors = [r for r in records if r["error"] is not None]
    y = np.array([0 if r["fell"] else 1 for r in ok], dtype=float)
    flat = np.array([0 if r["fell"] or foot_rotated(r) else 1 for r in ok], dtype=float)
    imp = np.array([r["push_impulse_Ns"] for r in ok], dtype=float)
    direc = np.array([r["push_direction_rad"] for r in ok], dtype=float)
    out: dict[str, Any] = {
        "tasks": len(records),
        "errors": len(errors),
        "error_examples": sorted({r["error"] for r in errors})[:3],
        **survival_statistics(y, imp, direc, impulse_edges, sectors),
        # survivors whose foot rotated: they count in survival, not in flat_foot
        "survived_foot_rotated": int(np.sum(y) - np.sum(flat)),
        "flat_foot": survival_statistics(flat, imp, direc, impulse_edges, sectors),
        "smallest_impulse_fall": None,
    }
    falls = [r for r in ok if r["fell"]]
    if falls:
        r = min(falls, key=lambda r: (r["push_impulse_Ns"], r["sample"]))
        out["smallest_impulse_fall"] = {
            "task_id": r["task_id"], "sample": r["sample"], "push_impulse_Ns": r["push_impulse_Ns"],
            "peak_force_N": r["peak_force_N"], "fall_time_s": r["fall_time_s"], "params": r["params"],
            "command": command(r),
        }
    for key in ("wall_time_s", "cpu_time_s"):
        vals = [r[key] for r in records if r[key] is not None]
        out["mean_" + key] = float(np.mean(vals)) if vals else None
    for key in ("fri_rms_m",):
        vals = {ax: [r[key][ax] for r in ok if r[key] and r[key][ax] is not None] for ax in ("x", "y")}
        out["median_" + key] = {ax: (float(np.median(v)) if v else None) for ax, v in vals.items()}
    return out
