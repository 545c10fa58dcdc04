"""``tasks.jsonl``: one validated record per finished task, appended and flushed as tasks complete.

The client is the only writer. Each record is validated
(:func:`~fri_mpc.campaign.task.validate_record`) before it is appended; a
task id already in the file is not appended again (a task that Dask ran twice
after a worker died is recorded once). On ``--resume`` the file is read back:
a line cut short by a kill is dropped, as are lines that do not parse or
validate and repeats; if any was dropped the file is rewritten atomically
with the good records only, and the count is reported.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Iterable

from ..errors import ConfigError
from ..io import atomic_write_text, check_output_dir
from .task import RecordError, validate_record

TASKS_FILE = "tasks.jsonl"


def check_out_dir(out: Path, resume: bool) -> None:
    """Refuse an output folder that cannot be used, before any work.

    The folder's own checks are :func:`fri_mpc.io.check_output_dir`'s, the
    ones ``fri-mpc run`` makes (a file, a folder that cannot be created, as
    under ``/proc`` or ``/sys``, or a folder without write permission); then
    a ``tasks.jsonl`` that cannot be appended to, or, without ``resume``, one
    that holds a campaign.
    """
    check_output_dir(out, "--out")
    tasks = out / TASKS_FILE
    if tasks.exists() and not os.access(tasks, os.W_OK):
        raise ConfigError("--out", str(out), f"a writable {TASKS_FILE}")
    if tasks.exists() and tasks.stat().st_size > 0 and not resume:
        raise ConfigError("--out", str(out), f"a folder without {TASKS_FILE} (it holds a campaign: add --resume, or choose another --out)")


class TaskStore:
    """The records of one campaign folder, keyed by task id."""

    def __init__(self, out: Path) -> None:
        self.path = Path(out) / TASKS_FILE
        self.records: dict[str, dict[str, Any]] = {}
        self.dropped_lines = 0
        self.duplicates = 0
        self._fh = None

    def load(self) -> None:
        """Read the existing file (resume); drop and count lines that are cut, invalid or repeated."""
        if not self.path.exists():
            return
        text = self.path.read_text(encoding="utf-8", errors="replace")
        for line in text.splitlines():
            if not line.strip():
                continue
            try:
                rec = validate_record(json.loads(line))
            except (json.JSONDecodeError, RecordError):
                self.dropped_lines += 1
                continue
            if rec["task_id"] in self.records:
                self.dropped_lines += 1
                continue
            self.records[rec["task_id"]] = rec
        if self.dropped_lines or (text and not text.endswith("\n")):
            atomic_write_text(self.path, "".join(json.dumps(r, allow_nan=False) + "\n" for r in self.records.values()))

    def open(self) -> "TaskStore":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = self.path.open("a", encoding="utf-8")
        return self

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> "TaskStore":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    def __contains__(self, task_id: str) -> bool:
        return task_id in self.records

    def append(self, record: dict[str, Any]) -> bool:
        """Append a validated record and flush; ``False`` (and counted) if its task is already recorded."""
        if record["task_id"] in self.records:
            self.duplicates += 1
            return False
        self._fh.write(json.dumps(record, allow_nan=False) + "\n")
        self._fh.flush()
        self.records[record["task_id"]] = record
        return True

    def select(self, task_ids: Iterable[str]) -> list[dict[str, Any]]:
        """The records of ``task_ids`` that are present, in that order."""
        return [self.records[t] for t in task_ids if t in self.records]
