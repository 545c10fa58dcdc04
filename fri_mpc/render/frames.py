"""What a filmed MuJoCo plant records during a run: its pose at the video's frame rate.

:class:`FrameRecorder` is what a plant keeps while it runs (a few appends per
simulated second, nothing drawn); :class:`VideoFrames` is what it hands the
renderer afterwards; :class:`VideoSource` is the protocol a plant implements
to be filmed (see :mod:`fri_mpc.render`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import check_positive


@dataclass(frozen=True)
class VideoFrames:
    """The recorded frames of one run, one row per frame.

    Attributes
    ----------
    fps:
        Frames per simulated second, in [1/s]: frame ``k`` stands for the time ``k / fps``.
    time_s:
        ``(n,)`` the start of the control period whose pose the frame holds, in [s]
        (the first period starting at or after ``k / fps``).
    qpos:
        ``(n, nq)`` MuJoCo's ``qpos`` at that time.
    push_force_N:
        ``(n, 3)`` the external force on the robot over that period, in [N] (world frame; zero when none acts).
    push_point_m:
        ``(n, 3)`` the world point where that force acts, in [m].
    """

    fps: float
    time_s: np.ndarray
    qpos: np.ndarray
    push_force_N: np.ndarray
    push_point_m: np.ndarray

    def __len__(self) -> int:
        return len(self.time_s)


class FrameRecorder:
    """Keeps a plant's ``qpos`` and push once per frame period; the plant calls :meth:`due` every period.

    ``due(time_s)`` is one comparison, so a plant that records pays next to
    nothing per control period; :meth:`add` copies what it is given.
    """

    def __init__(self, fps: float) -> None:
        self.fps = check_positive("video.fps", fps, "1/s")
        self.clear()

    def clear(self) -> None:
        """Forget every frame (a plant calls this from ``reset``): the next frame is the one of time 0."""
        self._time: list[float] = []
        self._qpos: list[np.ndarray] = []
        self._force: list[np.ndarray] = []
        self._point: list[np.ndarray] = []
        #: the time at or after which the next frame is due, in [s] (less a round-off margin)
        self.next_s = -math.inf

    def due(self, time_s: float) -> bool:
        return time_s >= self.next_s

    def add(self, time_s: float, qpos, push_force_N=(0.0, 0.0, 0.0), push_point_m=(0.0, 0.0, 0.0)) -> None:
        """Record the frame of the period starting at ``time_s`` (the pose at that time, the push over it)."""
        self._time.append(float(time_s))
        self._qpos.append(np.array(qpos, dtype=float))
        self._force.append(np.array(push_force_N, dtype=float))
        self._point.append(np.array(push_point_m, dtype=float))
        # the frame after the one this period serves; a margin of 1e-9 frame keeps a period that starts on
        # the frame time (k / fps rounded) from being missed
        k = math.floor(time_s * self.fps + 1e-9) + 1
        self.next_s = (k - 1e-9) / self.fps

    def frames(self) -> VideoFrames:
        n = len(self._time)
        nq = len(self._qpos[0]) if n else 0
        return VideoFrames(
            self.fps,
            np.array(self._time, dtype=float),
            np.array(self._qpos, dtype=float).reshape(n, nq),
            np.array(self._force, dtype=float).reshape(n, 3),
            np.array(self._point, dtype=float).reshape(n, 3),
        )


@runtime_checkable
class VideoSource(Protocol):
    """A MuJoCo plant that can be filmed: it records its pose during the run, the video is drawn after it."""

    #: name of the body the camera follows (its world position is read from the replayed pose)
    video_body: str

    def record_video(self, fps: float) -> None:
        """Keep a frame ``fps`` times per simulated second from the next ``reset`` on (a :class:`FrameRecorder`)."""
        ...

    def video_frames(self) -> VideoFrames:
        """The frames recorded since the last ``reset`` (none if :meth:`record_video` was never called)."""
        ...

    def video_model(self):
        """The ``mujoco.MjModel`` to draw: the plant's, or a copy with visual-only additions, with the same ``qpos``."""
        ...
