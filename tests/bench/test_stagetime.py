"""The bench's time per stage (fri_mpc/bench/stagetime.py) and its table in results.md (report.stage_time_lines)."""

import time

import pytest

from fri_mpc.bench.report import stage_time_lines
from fri_mpc.bench.stagetime import StageClock


def test_a_stage_is_timed_also_when_it_ends_by_an_exception():
    """An interrupted stage still took its time: it is recorded, in order, and its wall time covers the sleep."""
    clock = StageClock(echo=False)
    with clock.stage("a"):
        time.sleep(0.02)
    with pytest.raises(KeyboardInterrupt), clock.stage("b"):
        raise KeyboardInterrupt
    names = [t.stage for t in clock.times]
    assert names == ["a", "b"]
    assert clock.times[0].wall_s >= 0.02 and clock.times[1].wall_s < clock.times[0].wall_s
    assert all(t.cpu_s >= 0.0 for t in clock.times)


def test_the_table_adds_the_stages_up():
    """The total row is the sum of the stages' wall and CPU times; its load runs from the first start to the last end."""
    stages = [{"stage": "checks", "wall_s": 1.25, "cpu_s": 2.0, "load_start": 1.0, "load_end": 1.5},
              {"stage": "capability", "wall_s": 100.0, "cpu_s": 190.5, "load_start": 1.5, "load_end": 2.5}]
    lines = stage_time_lines(stages).splitlines()
    assert len(lines) == 4 and lines[0].split() == ["stage", "wall", "[s]", "CPU", "[s]"]
    assert lines[-1].split() == ["total", "101.2", "192.5", "load", "1.0", "->", "2.5"]  # 101.25 to one decimal, half to even
