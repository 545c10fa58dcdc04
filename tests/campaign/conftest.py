"""Campaign fixtures: a small campaign file of short runs, and a 2-worker Dask LocalCluster."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PUSH = ROOT / "configs" / "push.toml"

#: 1 s runs of the push scenario on rigid feet, a push of 0-40 N early in the run
SMALL = f"""
[campaign]
base = "{PUSH}"
controllers = CONTROLLERS
samples = SAMPLES
seed = 11

[campaign.fixed]
"plant.contact" = "rigid_foot"
"disturbance.random_push_count" = 0
"simulation.duration_s" = DURATION
"simulation.transient_s" = 0.2

[campaign.sample]
"disturbance.push_force_N" = {{ uniform = [0.0, 40.0] }}
"disturbance.push_direction_rad" = {{ uniform = [0.0, {2 * math.pi!r}] }}
"disturbance.push_start_s" = {{ uniform = [0.3, 0.5] }}
"disturbance.push_duration_s" = {{ uniform = [0.05, 0.2] }}
EXTRA
"""


def write_campaign(directory: Path, *, samples: int = 4, controllers=("sfc",), duration_s: float = 1.0,
                   extra: str = "", name: str = "small") -> Path:
    """A campaign file of short runs in ``directory``; ``extra`` is appended to [campaign.sample]."""
    text = (SMALL.replace("CONTROLLERS", "[" + ", ".join(f'"{c}"' for c in controllers) + "]")
            .replace("SAMPLES", str(samples)).replace("DURATION", repr(float(duration_s))).replace("EXTRA", extra))
    path = Path(directory) / f"{name}.toml"
    path.write_text(text)
    return path


@pytest.fixture(name="write_campaign", scope="session")
def write_campaign_fixture():
    return write_campaign


@pytest.fixture(scope="module")
def dask_engine():
    """A 2-worker LocalCluster shared by one test module."""
    from fri_mpc.campaign import DaskEngine

    eng = DaskEngine(workers=2)
    eng.start()
    yield eng
    eng.close()


def records_without_timing(path: Path) -> list[dict]:
    """tasks.jsonl records sorted by task id, the timing field removed."""
    import json

    from fri_mpc.campaign.task import TIMING_FIELDS

    out = []
    for line in Path(path).read_text().splitlines():
        r = json.loads(line)
        for k in TIMING_FIELDS:
            r.pop(k)
        out.append(r)
    return sorted(out, key=lambda r: r["task_id"])
