"""SIGTERM to ``fri-mpc bench`` ends its pool's workers, as Ctrl-C does (fri_mpc/bench/cli.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def _children(pid: int) -> list[int]:
    """The live child processes of ``pid`` (Linux /proc)."""
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            continue
    return out


def _alive(pid: int) -> bool:
    """Running (not gone, not a zombie waiting for its parent to reap it)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_sigterm_ends_the_pool_workers(tmp_path):
    """The capability sweep runs on two workers; SIGTERM to the bench ends them and the bench exits 143
    (128 + SIGTERM) after writing the records it has, where Python's default would leave them running."""
    cmd = [sys.executable, "-m", "fri_mpc.cli", "bench", "--quick", "--jobs", "2", "--scenarios", "push",
           "--controllers", "mpc_ude", "--no-ude-sweep", "--no-engines", "--no-stepping", "--no-humanoid",
           "--no-speed", "--quiet", "--out", str(tmp_path / "bench")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 300
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            workers = [p for p in _children(proc.pid) if _alive(p)]
            time.sleep(0.1)
        assert len(workers) >= 2, "the bench never started its two workers"
        time.sleep(0.5)  # the workers are inside their runs
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=120)  # not communicate(): orphaned workers would hold its pipes open
        deadline = time.monotonic() + 10
        while any(_alive(p) for p in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        orphans = [p for p in workers if _alive(p)]
    finally:
        for p in [proc.pid, *workers]:  # whatever happened, nothing this test started is left running
            if _alive(p):
                os.kill(p, signal.SIGKILL)
        proc.wait()
    err = proc.stderr.read()
    assert not orphans, "pool workers outlived the bench"
    assert proc.returncode == 128 + signal.SIGTERM, err[-2000:]
    assert (tmp_path / "bench" / "results.json").is_file()
    assert "Traceback" not in err
