"""Result files, written atomically, and the output folder checked before any work.

Every file is written to a temporary file in the same folder and renamed into
place, so an interrupted run never leaves a half-written ``metrics.json``. The
file gets the mode any other program's would: ``0o666`` less the process's
umask (a temporary file alone would be private, ``0o600``).

:func:`prepare_output_dir` creates the output folder and proves it writable
before a command starts its work, so a bad ``--out`` is refused in one line
rather than after a whole run.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import threading
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ConfigError
from .paths import path_kind
from .simulation import SIGNALS, SimulationLog

_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process's umask, read without changing it where the system allows.

    Linux reports it in ``/proc/self/status`` (``Umask:`` line, octal). Elsewhere
    the only route is to set and restore it (``os.umask`` returns the old
    value); that is done under a lock so two writer threads of this module
    cannot observe each other's temporary value.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _UMASK_LOCK:
        old = os.umask(0o077)
        os.umask(old)
    return old


def check_output_dir(path: str | Path, key: str = "--out") -> Path:
    """Refuse an output folder that cannot work, without creating anything.

    ``path`` may not be an existing file; its nearest existing ancestor must
    be a folder this process may write to. The ``ConfigError`` names ``key``.
    :func:`prepare_output_dir` then creates the folder and proves it writable.
    """
    if not str(path).strip():  # Path("") is ".": an empty --out must not fall back to some folder silently
        raise ConfigError(key, str(path), "a folder name (empty given)")
    p = Path(path)
    found = path_kind(p, key)
    if found not in ("dir", "missing"):
        raise ConfigError(key, str(path), "an output folder, not an existing file")
    parent, kind = p.absolute(), found
    while kind == "missing" and parent != parent.parent:  # the nearest ancestor that is there
        parent = parent.parent
        kind = path_kind(parent, key)
    if kind != "dir":
        raise ConfigError(key, str(path), f"a folder that can be created ({parent} is a file)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(key, str(path), f"a folder where files can be written ({parent} is not writable)")
    if found == "missing":  # prove the folder can be made there (/proc refuses though root may write), leaving nothing
        try:
            os.rmdir(tempfile.mkdtemp(prefix=".fri-mpc-probe.", dir=parent))
        except OSError as exc:
            raise ConfigError(key, str(path), f"a folder that can be created ({exc.strerror or exc})") from None
    return p


def prepare_output_dir(path: str | Path, key: str = "--out") -> Path:
    """Create the output folder ``path`` and check that a file can be written in it.

    Raises :class:`~fri_mpc.errors.ConfigError` naming ``key`` when ``path`` is
    an existing file, cannot be created (``/proc/x``, a parent that is a file)
    or is not writable. Call it after the configuration is validated and
    before any work.
    """
    p = check_output_dir(path, key)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(key, str(path), f"a folder that can be created ({exc.strerror or exc})") from None
    try:
        with tempfile.TemporaryFile(dir=p, prefix=".fri-mpc-probe."):
            pass
    except OSError as exc:
        raise ConfigError(key, str(path), f"a folder where files can be written ({exc.strerror or exc})") from None
    return p


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    The file's mode follows the umask (``0o666 & ~umask``, e.g. ``0o644`` under
    the usual ``0o022``), set on the temporary file before the rename.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~current_umask())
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


def column_layout(log: SimulationLog) -> list[tuple[str, str, int | None]]:
    """``(column name, signal, axis)`` of every ``log.csv`` column, in order.

    A per-axis signal ``com_m`` becomes ``com_x_m`` and ``com_y_m`` (axis 0
    and 1); a scalar signal keeps its name (axis None). The engine's own
    signals (MuJoCo: foot tilt, ...) come last.
    """
    out: list[tuple[str, str, int | None]] = []
    for name in (*SIGNALS, *log.extra_signals):
        if log.signals[name].ndim == 1:
            out.append((name, name, None))
        else:
            stem, _, unit = name.rpartition("_")
            out += [(f"{stem}_{axis}_{unit}", name, i) for i, axis in enumerate("xy")]
    return out


def log_columns(log: SimulationLog) -> tuple[list[str], np.ndarray]:
    """Column names (with units) and the data matrix of a log."""
    layout = column_layout(log)
    cols = [log.signals[sig] if axis is None else log.signals[sig][:, axis] for _, sig, axis in layout]
    return [name for name, _, _ in layout], np.column_stack(cols)


def write_log_csv(path: str | Path, log: SimulationLog) -> None:
    """The full per-step log as CSV, one column per signal and axis, units in names."""
    names, data = log_columns(log)
    import io as _io

    buf = _io.StringIO()
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.9g")
    atomic_write_text(path, buf.getvalue())
