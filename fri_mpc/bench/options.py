"""What a benchmark runs: :class:`BenchOptions`, read from ``fri-mpc bench``'s options or built in Python."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

#: ``progress(done, total, text)`` of the speed stage; ``total`` is None while unknown
StageProgress = Callable[[int, "int | None", str], None]

#: the speed stage: ``stage(out_dir, quick, progress) -> (speed_markdown, peers_markdown)``
SpeedStage = Callable[[Path, bool, StageProgress], "tuple[str | None, str | None]"]


@dataclass(frozen=True)
class BenchOptions:
    out: Path
    quick: bool = False
    controllers: Sequence[str] | None = None
    scenarios: Sequence[str] | None = None
    jobs: int = 1
    scenario_dir: Path | None = None
    capability: bool = True
    ude_sweep: bool = True
    speed: bool = True
    engines: bool = True
    #: the stepping sweep (fri_mpc/bench/stepping.py); runs with the capability sweeps only
    stepping: bool = True
    #: the humanoid (G1) section, run with the capability stage (fri_mpc/bench/humanoid.py)
    humanoid: bool = True
    progress: bool | None = None
    #: where the scenario matrix runs: "local" (process pool) or "dask" (a loopback LocalCluster)
    engine: str = "local"
    #: the speed stage; None: :func:`package_speed_stage` (the package's tables, then peers if present)
    speed_stage: SpeedStage | None = None
