"""What one run leaves on disk: the output folder, checked before any work, and its files.

:func:`check_out_dir` refuses an output location that cannot be written
(a file of that name, a parent that cannot be created, no write permission)
with a :class:`~fri_mpc.errors.ConfigError` on ``--out``, so the CLI exits
with code 2 before simulating anything. :func:`write_run` writes what
``fri-mpc run`` and :meth:`fri_mpc.SimulationResult.save` write.
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import ConfigError

#: the files of one run, in the order they are written
RUN_FILES = ("metrics.json", "log.csv", "config.toml", "fig4_fri.png", "fig5_ude.png", "support.png")


def check_out_dir(path: str | Path, key: str = "--out") -> Path:
    """Create ``path`` (and its parents) if needed and make sure files can be written there."""
    if not isinstance(path, (str, Path)) or str(path) == "":
        raise ConfigError(key, path, "a folder path")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(key, str(p), "a folder (a file of that name exists)")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ConfigError(key, str(p), "a folder (a file stands in its path)") from None
    except OSError as exc:
        raise ConfigError(key, str(p), f"a folder that can be created ({exc.strerror})") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise ConfigError(key, str(p), "a folder this user may write to")
    return p


def write_run(out: Path, cfg, run, log, metrics: dict, *, figures: bool = True) -> list[Path]:
    """Write metrics.json, log.csv, config.toml and, with ``figures``, fig4_fri.png, fig5_ude.png, support.png."""
    from .config import to_toml
    from .io import atomic_write_text, write_json, write_log_csv

    write_json(out / "metrics.json", metrics)
    write_log_csv(out / "log.csv", log)
    atomic_write_text(out / "config.toml", to_toml(cfg))
    written = [out / n for n in RUN_FILES[:3]]
    if figures:
        from .plots import plot_fri, plot_support, plot_ude

        title = f"{cfg.name}: {run.controller_name}"
        plot_fri(log, out / "fig4_fri.png", title=f"{title}: FRI trajectory tracking (grey: transient, not in metrics)")
        plot_ude(log, out / "fig5_ude.png", title=f"{title}: disturbance and its estimate")
        plot_support(log, run.support, out / "support.png", title=f"{title}: demanded CoP and the support polygon")
        written += [out / n for n in RUN_FILES[3:]]
    return written
