"""What the controller measures: the true CoM state, late and noisy.

The controller sees the CoM position and velocity ``delay_steps`` control
periods late, plus white Gaussian noise of the configured standard deviations
(``[sensor]``), drawn from ``seed`` up front so the same seed gives the same
run bit for bit.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .config.settings import SensorSettings
from .controllers.base import Measurement
from .plants.base import PlantState


class Sensor:
    """Delayed, noisy measurements of ``n_samples`` samples."""

    def __init__(self, settings: SensorSettings, n_samples: int) -> None:
        self.settings = settings
        rng = np.random.default_rng(settings.seed)
        scale = np.array([settings.noise_com_m, settings.noise_com_velocity_mps])
        self._noise = rng.standard_normal((n_samples, 2, 2)) * scale  # (sample, axis, [position, velocity])
        self._noisy = bool(np.any(scale > 0))
        self._history: deque[PlantState] = deque()
        self._exact = not self._noisy and settings.delay_steps == 0  # the state itself, measured now

    def reset(self, state: PlantState) -> None:
        """Before the first sample: the states not yet seen are the initial one."""
        self._history = deque([state] * self.settings.delay_steps)

    def measure(self, k: int, time_s: float, state: PlantState) -> Measurement:
        """The measurement of sample ``k`` (the true state ``delay_steps`` samples ago, plus noise)."""
        if self._exact:
            return Measurement(time_s, state.com_m, state.com_velocity_mps)
        self._history.append(state)
        seen = self._history.popleft()
        if not self._noisy:
            return Measurement(time_s, seen.com_m, seen.com_velocity_mps)
        n = self._noise[k]
        return Measurement(time_s, seen.com_m + n[:, 0], seen.com_velocity_mps + n[:, 1])
