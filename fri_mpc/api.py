"""The Python API: one call from a configuration to a closed-loop result.

The paper's scenario with the plain SFC for 2 s (the test suite runs these
lines as a doctest):

>>> import fri_mpc
>>> result = fri_mpc.simulate("paper", {"controller.name": "sfc", "simulation.duration_s": 2.0})
>>> result.fell
False
>>> f"{result.metrics['axes']['x']['fri_error_rms_m']:.1e}"      # the same dict as metrics.json, in [m]
'1.1e-03'
>>> result.log["fri_eq9_m"].shape                                 # a signal per axis, units in the name
(2001, 2)
>>> result.log.columns[:3]                                        # the columns of log.csv
['time_s', 'com_x_m', 'com_y_m']
>>> import pathlib, tempfile
>>> out = result.save(pathlib.Path(tempfile.mkdtemp()) / "my_run", figures=False)  # what ``fri-mpc run`` writes
>>> sorted(path.name for path in out.iterdir())
['config.toml', 'log.csv', 'metrics.json']
>>> import shutil; shutil.rmtree(out.parent)                      # (the example cleans up after itself)

Importing :mod:`fri_mpc` and simulating an SFC loads neither the MPC's solver
stack (CasADi, OSQP, DAQP, qpsolvers) nor matplotlib; :meth:`SimulationResult.save`
imports matplotlib for the figures, without changing its backend.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from .build import Run, build_run
from .config import Config, load_config, to_toml
from .errors import ConfigError
from .io import column_layout
from .simulation import SimulationLog


class SignalTable(Mapping):
    """The per-step signals of a run: ``name -> array``, as ``log.csv`` has them.

    Keys are the signal names with their unit (``"com_m"``, ``"fri_eq9_m"``,
    ...): per-axis signals are ``(n, 2)`` arrays, the others ``(n,)``. The
    CSV's own column names (``"com_x_m"``, ``"com_y_m"``) are accepted too and
    give one column.
    """

    def __init__(self, log: SimulationLog) -> None:
        self._signals = log.signals
        self._layout = column_layout(log)
        self._columns = {name: (sig, axis) for name, sig, axis in self._layout if axis is not None}

    def __getitem__(self, key: str) -> np.ndarray:
        if key in self._signals:
            return self._signals[key]
        if key in self._columns:
            name, i = self._columns[key]
            return self._signals[name][:, i]
        raise KeyError(f"{key!r}: not a signal of this run; signals: {', '.join(self._signals)}")

    def __iter__(self) -> Iterator[str]:
        return iter(self._signals)

    def __len__(self) -> int:
        return len(self._signals)

    @property
    def columns(self) -> list[str]:
        """The column names of ``log.csv``, in its order."""
        return [name for name, _, _ in self._layout]


@dataclass
class SimulationResult:
    """One closed-loop run: its configuration, metrics and signals."""

    config: Config
    run: Run
    raw_log: SimulationLog
    metrics: dict
    #: whether the plant recorded frames for ``run.mp4`` (``simulate(..., video=True)``)
    video: bool = False

    @property
    def log(self) -> SignalTable:
        """Signal name -> numpy array (units in the names; the columns of ``log.csv``)."""
        return SignalTable(self.raw_log)

    @property
    def fell(self) -> bool:
        return bool(self.metrics["fell"])

    def save(self, out_dir: str | Path, *, figures: bool = True) -> Path:
        """Write ``metrics.json``, ``log.csv``, ``config.toml``, (with ``figures``) the three figures, and
        ``run.mp4`` when the run was simulated with ``video=True``."""
        from .io import prepare_output_dir
        from .results import write_run

        out = prepare_output_dir(out_dir, "out_dir")
        write_run(out, self.config, self.run, self.raw_log, self.metrics, figures=figures, video=self.video)
        return out


def simulate(config: str | Path | Mapping[str, Any] | Config, overrides: Mapping[str, Any] | None = None, *,
             progress: Callable[[float], None] | None = None, video: bool = False) -> SimulationResult:
    """Build and run one closed loop.

    Parameters
    ----------
    config:
        A TOML file, the name of a packaged configuration (``"paper"``,
        ``"walk"``, ``"push"``, ...; :func:`fri_mpc.config_names` lists them), a
        dict of sections (validated exactly like a file), or a
        :class:`~fri_mpc.config.Config`.
    overrides:
        Dotted keys and values applied on top, e.g.
        ``{"controller.name": "mpc_ude", "plant.mass_kg": 30.0}``.
    progress:
        Called with the completed fraction about 100 times.
    video:
        Record the run for ``run.mp4``, which :meth:`SimulationResult.save`
        then writes (MuJoCo engines only; see :mod:`fri_mpc.render`). The
        run itself is the same with or without.

    Raises
    ------
    fri_mpc.errors.ConfigError
        (a ``ValueError``) naming the first bad key, before anything runs;
        with ``video``, also for the LIPM engine and when no OpenGL context
        can be made.
    """
    if overrides is not None and not isinstance(overrides, Mapping):
        raise ConfigError("overrides", overrides, "a mapping of dotted keys to values, e.g. {'plant.mass_kg': 30.0}")
    if not isinstance(video, bool):
        raise ConfigError("video", video, "True or False")
    cfg = load_config(config, overrides or {})
    if video:
        from .render import prepare_gl

        prepare_gl("video")  # before build_run imports MuJoCo
    run = build_run(cfg)
    if video:
        from .render import prepare_video

        prepare_video(run.plant, name="video")  # refused before the run, else the plant records
    log, metrics = run.simulate(progress)
    return SimulationResult(cfg, run, log, metrics, video)


__all__ = ["SignalTable", "SimulationResult", "simulate", "to_toml"]
