"""Result files, written atomically.

Every file is written to a temporary file in the same folder and renamed into
place, so an interrupted run never leaves a half-written ``metrics.json``.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .simulation import SIGNALS, SimulationLog


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def write_json(path: str | Path, obj: Any) -> None:
    """JSON with non-finite numbers written as null (valid JSON for any reader)."""
    atomic_write_text(path, json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n")


def log_columns(log: SimulationLog) -> tuple[list[str], np.ndarray]:
    """Column names (with units) and the data matrix of a log."""
    names, cols = [], []
    for name in (*SIGNALS, *log.extra_signals):  # the engine's own signals (MuJoCo: foot tilt, ...) last
        data = log.signals[name]
        if data.ndim == 1:
            names.append(name)
            cols.append(data)
        else:
            stem, _, unit = name.rpartition("_")
            for i, axis in enumerate("xy"):
                names.append(f"{stem}_{axis}_{unit}")
                cols.append(data[:, i])
    return names, np.column_stack(cols)


def write_log_csv(path: str | Path, log: SimulationLog) -> None:
    """The full per-step log as CSV, one column per signal and axis, units in names."""
    names, data = log_columns(log)
    import io as _io

    buf = _io.StringIO()
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.9g")
    atomic_write_text(path, buf.getvalue())
