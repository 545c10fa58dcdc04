"""Repository scripts run as a stage of the benchmark: a subprocess whose stderr lines are its progress.

``benchmarks/peers.py`` is such a script: it has its own extra (``peers``),
writes ``--json`` with a ``markdown`` table and exits 3 when its extra is
missing.
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from pathlib import Path
from typing import Sequence

from .options import StageProgress


def run_script_table(path: Path, out: Path, quick: bool, progress: StageProgress, optional: bool = False,
                     args: Sequence[str] = ()) -> str | None:
    """Run ``<script> --json [args]`` (its stderr lines as progress) and return its Markdown table (None when absent)."""
    if not path.exists():
        return None
    script = path.name
    json_path = out / (path.stem + ".json")
    cmd = [sys.executable, str(path), "--json", str(json_path), *args]
    if quick:
        cmd.append("--quick")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    tail: list[str] = []
    done = 0
    stdout_parts: list[str] = []
    reader = threading.Thread(target=lambda: stdout_parts.append(proc.stdout.read()), daemon=True)
    reader.start()
    try:
        for line in proc.stderr:
            line = line.rstrip()
            if not line:
                continue
            tail = (tail + [line])[-40:]
            done += 1
            progress(done, None, f"{script}: {' '.join(line.split())}")
        proc.wait()
    except BaseException:
        proc.kill()
        raise
    reader.join()
    stdout = "".join(stdout_parts)
    if proc.returncode != 0:
        if optional and proc.returncode == 3:  # the optional extra is not installed
            print(f"bench: {script} skipped (its extra is not installed: pip install 'fri-mpc[bench]')", flush=True)
            return None
        err = "\n".join(tail)[-2000:]
        return f"`{script}` failed (exit {proc.returncode}):\n\n```\n{err}\n```"
    try:
        text = json.loads(json_path.read_text()).get("markdown") or stdout
    except (OSError, ValueError):
        text = stdout
    # the script's own headings sit below results.md's "## Speed" / "## Peers"
    return "\n".join("##" + line if line.startswith("#") else line for line in text.splitlines())
