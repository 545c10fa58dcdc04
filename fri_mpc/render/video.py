"""``run.mp4``: a run replayed offscreen through MuJoCo's renderer and encoded to H.264.

The run is not slowed or changed by filming it: the plant only keeps its
``qpos`` (and the push) at the video's frame rate (:class:`~.frames.FrameRecorder`);
after the run each frame's pose is put back into a fresh ``MjData``,
``mj_forward`` recomputes the geometry, :class:`mujoco.Renderer` draws it with
the overlays of :mod:`.scene` and the caption of :mod:`.caption`, and
imageio-ffmpeg's ``write_frames`` encodes the frames (libx264, yuv420p) at
the frame rate, so the file plays in real time.

OpenGL: MuJoCo picks its context from ``MUJOCO_GL`` when it is first
imported. :func:`prepare_gl` (called before the run is built) sets
``MUJOCO_GL=egl`` (headless, no display needed) when nothing is set, there
is no display and MuJoCo is not imported yet, and imports MuJoCo;
:func:`prepare_video` (after the build, before the run) makes a tiny
renderer to learn whether drawing is possible at all.
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

import numpy as np

from ..config.settings import VideoSettings
from ..errors import ConfigError
from ..progress import progress_bar
from .frames import VideoSource

#: the offscreen backend chosen when MUJOCO_GL is unset and there is no display (software EGL works headless)
HEADLESS_GL = "egl"


def _has_display() -> bool:
    if sys.platform.startswith(("win", "darwin")):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def choose_gl_backend() -> None:
    """``MUJOCO_GL=egl`` when it is unset, there is no display and MuJoCo is not imported yet; else nothing."""
    if "MUJOCO_GL" in os.environ or _has_display() or "mujoco" in sys.modules:
        return
    os.environ["MUJOCO_GL"] = HEADLESS_GL


def _one_line(exc: BaseException, limit: int = 160) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _gl_where() -> str:
    backend = os.environ.get("MUJOCO_GL", "")
    return f"MUJOCO_GL={backend!r}" if backend else "MUJOCO_GL unset"


def _no_gl(name: str, problem: str) -> ConfigError:
    return ConfigError(name, True, f"an OpenGL context for MuJoCo's offscreen renderer, and none can be made "
                                   f"({problem}); set MUJOCO_GL=egl or osmesa before MuJoCo is imported")


def prepare_gl(name: str = "video") -> None:
    """Before the run is built: choose the GL backend (:func:`choose_gl_backend`) and import MuJoCo with it.

    MuJoCo refuses an unknown ``MUJOCO_GL`` when imported; that is refused
    here as a :class:`~fri_mpc.errors.ConfigError` naming ``name``, before a
    MuJoCo plant's own import of it would fail.
    """
    choose_gl_backend()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import mujoco  # noqa: F401
    except Exception as exc:  # noqa: BLE001  (RuntimeError: invalid value for environment variable MUJOCO_GL)
        raise _no_gl(name, f"{_gl_where()}: {type(exc).__name__}: {_one_line(exc)}") from None


def gl_problem() -> str | None:
    """Why MuJoCo cannot draw offscreen here (one line), or None when a tiny renderer draws a frame."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # GLFW reports its failures as warnings too; the line below says it
            import mujoco

            model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
            renderer = mujoco.Renderer(model, 16, 16)
            try:
                renderer.update_scene(mujoco.MjData(model))
                renderer.render()
            finally:
                renderer.close()
    except Exception as exc:  # noqa: BLE001  (any failure to make a context: a missing library, no display, a bad MUJOCO_GL)
        return f"{_gl_where()}: {type(exc).__name__}: {_one_line(exc)}"
    return None


def prepare_video(plant, settings: VideoSettings | None = None, *, name: str = "video") -> None:
    """After the run is built and before it runs: refuse what cannot be filmed, else start recording.

    Refused, each with a :class:`~fri_mpc.errors.ConfigError` naming
    ``name`` (``"--video"`` on the command line): a plant that is not a
    :class:`~.frames.VideoSource` (the LIPM engine), a missing
    imageio-ffmpeg, and a machine where no OpenGL context can be made (a
    tiny renderer is tried).
    """
    if not isinstance(plant, VideoSource):
        engine = getattr(plant, "engine", type(plant).__name__)
        raise ConfigError(name, True, f"a MuJoCo engine (plant.engine = 'mujoco'): the {engine!r} engine has "
                                      "no bodies to draw")
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as exc:
        raise ConfigError(name, True, "imageio-ffmpeg and its ffmpeg to encode run.mp4 "
                                      f"(pip install 'fri-mpc[video]'; {_one_line(exc)})") from None
    problem = gl_problem()
    if problem is not None:
        raise _no_gl(name, problem)
    plant.record_video((settings or VideoSettings()).fps)


def _cop_rows(log, times_s: np.ndarray) -> np.ndarray:
    """The log rows of the frames: the sample at (or just after) each frame time."""
    t = log.signals["time_s"]
    rows = np.searchsorted(t, times_s - 1e-9)
    return np.clip(rows, 0, len(t) - 1)


def _measured_cop(log) -> np.ndarray:
    sig = log.signals
    return sig["cop_measured_m"] if "cop_measured_m" in sig else sig["cop_applied_m"]


def render_video(source: VideoSource, log, support, path: str | Path, settings: VideoSettings | None = None,
                 *, quiet: bool = False) -> Path:
    """Draw the frames ``source`` recorded over ``log`` (a :class:`~fri_mpc.simulation.SimulationLog`) into ``path``.

    Drawn on every frame: the support polygon of ``support`` (a
    :class:`~fri_mpc.support.SupportSchedule`) at the frame's time as a white
    outline on the ground, the demanded CoP (orange disc) and the measured
    CoP (blue disc, ``cop_measured_m`` of the log, else ``cop_applied_m``),
    each with a stem and a ball above it (the orange one taller) so that a
    foot over them does not hide them,
    and, while a push acts, a red arrow ending at its point, its length
    proportional to its force. The camera looks at the followed body's
    horizontal position, half the robot's height up, from a fixed distance
    and direction. Written to a temporary name and moved into
    place, so ``path`` never holds half a video.
    """
    import imageio_ffmpeg
    import mujoco

    from .caption import Caption
    from .scene import COLOURS, add_pin, add_polygon_outline, add_push_arrow

    settings = settings or VideoSettings()
    frames = source.video_frames()
    if len(frames) == 0:
        raise ValueError("the plant recorded no frame: call prepare_video before the run")
    path = Path(path)
    w, h = settings.width_px, settings.height_px
    model = source.video_model()
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), w)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), h)
    model.vis.quality.offsamples = settings.multisamples
    data = mujoco.MjData(model)
    body = model.body(source.video_body).id
    data.qpos[:] = frames.qpos[0]
    mujoco.mj_forward(model, data)
    # the video's unit of size: the robot's height at time 0, as its highest body origin (the CoM of the
    # telescopic model, about the head of a humanoid)
    scale_m = max(float(np.max(data.xpos[1:, 2])), 1e-3)
    weight_N = float(mujoco.mj_getTotalmass(model)) * float(np.linalg.norm(model.opt.gravity))

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance = settings.camera_distance_heights * scale_m
    cam.elevation = settings.camera_elevation_deg
    cam.azimuth = settings.camera_azimuth_deg
    lookat_z = 0.5 * scale_m

    rows = _cop_rows(log, frames.time_s)
    cop_dem = log.signals["cop_demanded_m"][rows]
    cop_meas = _measured_cop(log)[rows]
    marker_r = 0.03 * scale_m
    ground_z = 0.0005 * scale_m  # just above the ground plane, so the markers are not hidden in it
    caption = Caption(w)

    tmp = path.with_name(path.stem + ".partial" + path.suffix)
    writer = imageio_ffmpeg.write_frames(str(tmp), (w, h), fps=frames.fps, codec="libx264", pix_fmt_in="rgb24",
                                         pix_fmt_out="yuv420p", macro_block_size=1, quality=7,
                                         ffmpeg_log_level="error")
    writer.send(None)
    bar = progress_bar(len(frames), "video", enabled=False if quiet else None, unit="frame")
    renderer = mujoco.Renderer(model, h, w)
    done = False
    try:
        for k in range(len(frames)):
            t = float(frames.time_s[k])
            data.qpos[:] = frames.qpos[k]
            mujoco.mj_forward(model, data)
            x, y = data.xpos[body][:2]
            cam.lookat[:] = (x, y, lookat_z)
            renderer.update_scene(data, cam)
            scene = renderer.scene
            polygon = support.polygon_at(t)
            if polygon.is_bounded:
                add_polygon_outline(scene, polygon.vertices_m, 0.012 * scale_m, ground_z, COLOURS["support polygon"])
            # pins of two heights: both stay visible when the two CoPs coincide, and above a foot that hides the ground
            for cop, colour, z, pin_h in ((cop_dem[k], "demanded CoP", 2 * ground_z, 0.30 * scale_m),
                                          (cop_meas[k], "measured CoP", 3 * ground_z, 0.18 * scale_m)):
                if np.all(np.isfinite(cop)):
                    add_pin(scene, cop, marker_r, pin_h, z, COLOURS[colour])
            force = frames.push_force_N[k]
            f = float(np.linalg.norm(force))
            pushed = f > 1e-9 * weight_N and add_push_arrow(
                scene, frames.push_point_m[k], force, settings.arrow_heights_per_weight * scale_m * f / weight_N,
                0.04 * scale_m, COLOURS["push"], gap_m=0.08 * scale_m)
            image = renderer.render()
            text = f"t = {k / frames.fps:5.2f} s" + (f"   push {f:.3g} N" if pushed else "")
            if log.fell and k == len(frames) - 1:
                text += "   fell"
            writer.send(np.ascontiguousarray(caption.apply(image, text)))
            bar.update(1)
        done = True
    finally:
        renderer.close()
        writer.close()
        bar.close()
        if not done:
            tmp.unlink(missing_ok=True)
    os.replace(tmp, path)
    return path


def write_video(path: str | Path, run, log, settings: VideoSettings | None = None, *, quiet: bool = False) -> Path:
    """``run.mp4`` of a :class:`~fri_mpc.build.Run` whose plant recorded frames (:func:`prepare_video`)."""
    return render_video(run.plant, log, run.support, path, settings, quiet=quiet)
