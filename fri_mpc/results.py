"""What one run leaves on disk: :func:`write_run` writes what ``fri-mpc run`` and
:meth:`fri_mpc.SimulationResult.save` write, into a folder that
:func:`fri_mpc.io.prepare_output_dir` has checked before any work.
"""

from __future__ import annotations

from pathlib import Path

#: the files of one run, in the order they are written
RUN_FILES = ("metrics.json", "log.csv", "config.toml", "fig4_fri.png", "fig5_ude.png", "support.png")
#: the video of a run recorded for one (:func:`fri_mpc.render.prepare_video`), written last
VIDEO_FILE = "run.mp4"


def write_run(out: Path, cfg, run, log, metrics: dict, *, figures: bool = True, video: bool = False,
              quiet: bool = True) -> list[Path]:
    """Write metrics.json, log.csv, config.toml and, with ``figures``, fig4_fri.png, fig5_ude.png, support.png.

    With ``video`` (the run's plant recorded frames: :func:`fri_mpc.render.prepare_video`
    before the run) also ``run.mp4``, with a progress bar unless ``quiet``.
    """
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
    if video:
        from .render import write_video

        written.append(write_video(out / VIDEO_FILE, run, log, quiet=quiet))
    return written
