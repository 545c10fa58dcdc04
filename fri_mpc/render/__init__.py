"""Videos of MuJoCo runs: ``fri-mpc run CONFIG --video`` and ``fri_mpc.simulate(..., video=True)``.

How it works, for any MuJoCo plant
----------------------------------
1. Before the run is built, :func:`prepare_gl` picks ``MUJOCO_GL`` and
   imports MuJoCo; before it runs, :func:`prepare_video` refuses a plant that is not a
   :class:`VideoSource` (the LIPM engine) and a machine where MuJoCo cannot
   make an OpenGL context, each with one line; then it asks the plant to
   record.
2. During the run the plant keeps, once per frame period, its ``qpos`` and
   the push acting over that control period (:class:`FrameRecorder`). Nothing
   is drawn, so the simulated run is the same with or without a video.
3. After the run, :func:`render_video` replays the poses through
   ``mj_forward``, draws them offscreen with ``mujoco.Renderer`` and encodes
   them with imageio-ffmpeg (H.264, yuv420p) into ``run.mp4``, at the frame
   rate the frames were taken (real-time playback).

The :class:`VideoSource` protocol (what a plant implements to be filmed)
------------------------------------------------------------------------
``video_body: str``
    The body the camera follows horizontally (the telescopic plant:
    ``"com"``; a humanoid: its pelvis or torso). The video's unit of size
    (camera distance, marker and arrow sizes) is the robot's height at time
    0, taken as its highest body origin.
``record_video(fps)``
    Make a ``FrameRecorder(fps)``; clear it in ``reset``. In ``advance(time_s,
    ...)``, once the period's push is set: ``if rec is not None and
    rec.due(time_s): rec.add(time_s, data.qpos, push_force_N, push_point_m)``
    (the push in world coordinates, [N], and the point it acts at, [m];
    zeros when none acts).
``video_frames() -> VideoFrames``
    ``recorder.frames()``.
``video_model() -> mujoco.MjModel``
    The model to draw with the same ``qpos`` layout: the plant's own model,
    or a copy with visual-only geoms or materials (the telescopic plant adds
    a leg, a ball at the CoM and a chequered floor, through ``mujoco.MjSpec``;
    give the floor some contrast: the overlays are light on dark). The
    renderer may raise its offscreen buffer size and sets its multisampling.

The CoPs drawn come from the run's log (``cop_demanded_m``, and
``cop_measured_m`` or else ``cop_applied_m``), the support polygon from the
run's support schedule, both on the ground plane ``z = 0``.

Colours (also the legend in each frame's top band): push red arrow, support
polygon white outline, demanded CoP orange disc with the taller pin,
measured CoP blue disc with the shorter pin.
"""

from .frames import FrameRecorder, VideoFrames, VideoSource
from .video import (
    choose_gl_backend,
    gl_problem,
    prepare_gl,
    prepare_video,
    render_video,
    write_video,
)

__all__ = [
    "FrameRecorder", "VideoFrames", "VideoSource", "choose_gl_backend", "gl_problem", "prepare_gl", "prepare_video",
    "render_video", "write_video",
]
