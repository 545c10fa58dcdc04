"""Solve-time statistics in constant memory.

A long run must not grow memory, so per-step times go into a histogram with
logarithmic bins (1 % wide, 0.1 us to 10 s) instead of a list. Percentiles are
read off the bins (geometric bin centre, so within 0.5 % of the true value);
the maximum is exact.

The step itself only stores the duration in a preallocated buffer (one item
assignment); the buffer is binned in one vectorised pass when it is full and
before any statistic is read. Binning each sample as it came (a logarithm, a
histogram increment and a comparison in Python) cost about 0.6 us per sample,
twice per MPC step.
"""

from __future__ import annotations

import math

import numpy as np

_LO_US = 0.1
_HI_US = 1e7
_RATIO = 1.01
#: samples held before they are binned (8 kB)
_BUFFER = 1024


class LatencyHistogram:
    """Histogram of durations in [us]."""

    def __init__(self) -> None:
        self._log_ratio = math.log(_RATIO)
        self._nbins = int(math.ceil(math.log(_HI_US / _LO_US) / self._log_ratio)) + 1
        self._buf = np.empty(_BUFFER)
        self.reset()

    def reset(self) -> None:
        self._counts = np.zeros(self._nbins, dtype=np.int64)
        self._count = 0
        self._max_us = 0.0
        self._pending = 0

    def add(self, duration_us: float) -> None:
        """Record one duration, in [us] (binned later, in bulk)."""
        i = self._pending
        self._buf[i] = duration_us
        self._pending = i + 1
        if i + 1 == _BUFFER:
            self._flush()

    def _bins(self, durations_us: np.ndarray) -> np.ndarray:
        d = np.maximum(durations_us, _LO_US)
        return np.minimum((np.log(d / _LO_US) / self._log_ratio).astype(np.int64), self._nbins - 1)

    def _flush(self) -> None:
        n = self._pending
        if n == 0:
            return
        d = self._buf[:n]
        self._counts += np.bincount(self._bins(d), minlength=self._nbins)
        self._count += n
        self._max_us = max(self._max_us, float(d.max()))
        self._pending = 0

    @property
    def count(self) -> int:
        """Samples recorded."""
        return self._count + self._pending

    @property
    def max_us(self) -> float:
        """Longest duration recorded, in [us] (0 when empty)."""
        self._flush()
        return self._max_us

    def merge(self, other: "LatencyHistogram") -> None:
        """Add the samples of ``other`` (e.g. several runs of one controller)."""
        self._flush()
        other._flush()
        self._counts += other._counts
        self._count += other._count
        self._max_us = max(self._max_us, other._max_us)

    def percentile(self, q: float) -> float:
        """``q``-th percentile (0..100), in [us]; NaN when empty."""
        self._flush()
        if self._count == 0:
            return math.nan
        rank = max(1, int(math.ceil(q / 100.0 * self._count)))
        i = int(np.searchsorted(np.cumsum(self._counts), rank))
        return min(_LO_US * _RATIO ** (i + 0.5), self._max_us)

    def share_above(self, duration_us: float) -> float:
        """Fraction of the samples longer than ``duration_us`` (to the 1 % bin width); NaN when empty."""
        self._flush()
        if self._count == 0:
            return math.nan
        i = int(self._bins(np.array([float(duration_us)]))[0])
        return float(self._counts[i + 1 :].sum()) / self._count

    def summary(self) -> dict[str, float]:
        """``{"median", "p95", "p99", "max"}`` in [us]."""
        self._flush()
        return {
            "median": self.percentile(50),
            "p95": self.percentile(95),
            "p99": self.percentile(99),
            "max": self._max_us if self._count else math.nan,
        }
