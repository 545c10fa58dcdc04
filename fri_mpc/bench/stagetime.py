"""Where a benchmark's time goes: wall and CPU time of each stage, and the machine's load around it.

CPU time is what a stage costs whatever else the machine runs: it is this
process's user + system time plus that of its children (pool workers and
subprocesses) that have been waited for, which every stage does before it
returns (:func:`fri_mpc.bench.runner.pool_map` shuts its pool down, the
scripts and clips are waited for). On a shared machine the wall time grows
with the load; the CPU time does not (much). The load is the 1-minute load
average at the stage's start and end.
"""

from __future__ import annotations

import contextlib
import os
import resource
import time
from dataclasses import asdict, dataclass
from typing import Iterator


def cpu_seconds() -> float:
    """User + system CPU time of this process and of its waited-for children so far [s]."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def load_average() -> float | None:
    """The machine's 1-minute load average, or None where the system has none."""
    try:
        return float(os.getloadavg()[0])
    except (AttributeError, OSError):
        return None


@dataclass(frozen=True)
class StageTime:
    """One stage's cost: ``wall_s`` and ``cpu_s`` [s], the 1-minute load at its start and end."""

    stage: str
    wall_s: float
    cpu_s: float
    load_start: float | None
    load_end: float | None

    def line(self) -> str:
        """``bench: stage NAME: wall W s, CPU C s (load L0 -> L1)``, printed after the stage."""
        load = ("" if self.load_start is None or self.load_end is None
                else f" (load {self.load_start:.1f} -> {self.load_end:.1f})")
        return f"bench: stage {self.stage}: wall {self.wall_s:.1f} s, CPU {self.cpu_s:.1f} s{load}"


class StageClock:
    """Times the stages of one benchmark: ``with clock.stage("name"): ...``; ``clock.times`` in order.

    A stage's line is printed when it ends (``echo=True``), also when it ends
    by an exception (an interrupted stage still took its time).
    """

    def __init__(self, echo: bool = True) -> None:
        self.echo = echo
        self.times: list[StageTime] = []

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        load0, cpu0, wall0 = load_average(), cpu_seconds(), time.perf_counter()
        try:
            yield
        finally:
            t = StageTime(name, time.perf_counter() - wall0, cpu_seconds() - cpu0, load0, load_average())
            self.times.append(t)
            if self.echo:
                print(t.line(), flush=True)

    def as_records(self) -> list[dict]:
        """The stages for ``results.json``'s header: one dict per stage, in the order they ran."""
        return [asdict(t) for t in self.times]
