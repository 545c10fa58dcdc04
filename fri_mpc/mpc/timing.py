"""Solve-time statistics in constant memory.

A long run must not grow memory, so per-step times go into a histogram with
logarithmic bins (1 % wide, 0.1 us to 10 s) instead of a list. Percentiles are
read off the bins (geometric bin centre, so within 0.5 % of the true value);
the maximum is exact.
"""

from __future__ import annotations

import math

import numpy as np

_LO_US = 0.1
_HI_US = 1e7
_RATIO = 1.01


class LatencyHistogram:
    """Histogram of durations in [us]."""

    def __init__(self) -> None:
        self._log_ratio = math.log(_RATIO)
        self._nbins = int(math.ceil(math.log(_HI_US / _LO_US) / self._log_ratio)) + 1
        self.reset()

    def reset(self) -> None:
        self._counts = np.zeros(self._nbins, dtype=np.int64)
        self.count = 0
        self.max_us = 0.0

    def add(self, duration_us: float) -> None:
        d = max(float(duration_us), _LO_US)
        i = min(int(math.log(d / _LO_US) / self._log_ratio), self._nbins - 1)
        self._counts[i] += 1
        self.count += 1
        if duration_us > self.max_us:
            self.max_us = float(duration_us)

    def merge(self, other: "LatencyHistogram") -> None:
        """Add the samples of ``other`` (e.g. several runs of one controller)."""
        self._counts += other._counts
        self.count += other.count
        self.max_us = max(self.max_us, other.max_us)

    def percentile(self, q: float) -> float:
        """``q``-th percentile (0..100), in [us]; NaN when empty."""
        if self.count == 0:
            return math.nan
        rank = max(1, int(math.ceil(q / 100.0 * self.count)))
        i = int(np.searchsorted(np.cumsum(self._counts), rank))
        return min(_LO_US * _RATIO ** (i + 0.5), self.max_us)

    def share_above(self, duration_us: float) -> float:
        """Fraction of the samples longer than ``duration_us`` (to the 1 % bin width); NaN when empty."""
        if self.count == 0:
            return math.nan
        d = max(float(duration_us), _LO_US)
        i = min(int(math.log(d / _LO_US) / self._log_ratio), self._nbins - 1)
        return float(self._counts[i + 1 :].sum()) / self.count

    def summary(self) -> dict[str, float]:
        """``{"median", "p95", "p99", "max"}`` in [us]."""
        return {
            "median": self.percentile(50),
            "p95": self.percentile(95),
            "p99": self.percentile(99),
            "max": self.max_us if self.count else math.nan,
        }
