"""Drawing sample ``i`` of a campaign from ``(seed, i)`` alone.

Each sample has its own generator, ``numpy.random.default_rng([seed, i])``
(numpy's SeedSequence mixes both words), so sample ``i``'s parameters do not
depend on which other samples were drawn, in what order, on which worker. The
distributions are drawn in the spec's fixed order (sorted by key and axis);
with ``fresh_seeds`` the noise and random-push seeds of the base are then
drawn from the same generator, so every sample has its own noise realisation.

The same sample's parameters are used for every controller (a paired design:
controllers are compared on identical pushes and model errors).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .spec import SEED_KEYS, CampaignSpec, Distribution, _thaw

#: seeds drawn for ``fresh_seeds`` lie in [0, 2**31)
_SEED_RANGE = 2**31


def draw_value(d: Distribution, rng: np.random.Generator) -> Any:
    """One draw of ``d`` (a Python float, int or the chosen value)."""
    if d.kind == "choice":
        return _thaw(d.args[int(rng.integers(len(d.args)))])
    if d.kind == "uniform":
        lo, hi = d.args
        if d.integer:
            return int(rng.integers(math.ceil(lo), math.floor(hi) + 1))
        return float(rng.uniform(lo, hi))
    if d.kind == "loguniform":
        lo, hi = d.args
        v = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    else:  # normal, optionally truncated to its bounds
        mean, std = d.args
        if d.bounds is None:
            v = float(rng.normal(mean, std))
        else:
            from scipy.stats import truncnorm

            lo, hi = d.bounds
            v = float(truncnorm.rvs((lo - mean) / std, (hi - mean) / std, loc=mean, scale=std, random_state=rng))
    if d.integer:
        lo, hi = d.extremes()
        return int(min(max(round(v), lo), hi))
    return v


def draw_sample(spec: CampaignSpec, i: int) -> dict[str, Any]:
    """The sampled parameters of sample ``i``: ``{"section.key": value}``, in a fixed key order."""
    rng = np.random.default_rng([spec.seed, i])
    params: dict[str, Any] = {}
    for d in spec.distributions:
        v = draw_value(d, rng)
        if d.axis is None:
            params[d.key] = v
        else:
            pair = params.get(d.key) or [float(x) for x in spec.base_value(d.key)]
            pair[d.axis] = v
            params[d.key] = pair
    if spec.fresh_seeds:
        for key in SEED_KEYS:
            if key not in params:
                params[key] = int(rng.integers(_SEED_RANGE))
    return params
