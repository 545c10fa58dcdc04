"""run.mp4 (fri_mpc.render): what a MuJoCo run records, the video drawn from it, and the two refusals.

The video tests run the command in a subprocess: MuJoCo picks its OpenGL
backend when first imported, and this process may have imported it already
without one. The subprocess starts with MUJOCO_GL unset and no display, so the
command itself must choose EGL.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

import fri_mpc
from fri_mpc.build import build_run
from fri_mpc.cli import main
from fri_mpc.config import PlantSettings, load_config
from fri_mpc.config.settings import VideoSettings
from fri_mpc.errors import ConfigError
from fri_mpc.model import LIPMParameters

DURATION_S = 0.5
PUSH_S = (0.1, 0.3)  # the push acts over [0.1, 0.3) s
#: a short MuJoCo run in double support under one lateral 15 N push, no other disturbance
OVERRIDES = {
    "plant.engine": "mujoco",
    "simulation.duration_s": DURATION_S,
    "simulation.transient_s": 0.0,
    "disturbance.push_force_N": 15.0,
    "disturbance.push_start_s": PUSH_S[0],
    "disturbance.push_duration_s": PUSH_S[1] - PUSH_S[0],
    "disturbance.random_push_count": 0,
}
SETS = [arg for key, value in OVERRIDES.items() for arg in ("--set", f"{key}={value}")]
VIDEO = VideoSettings()
#: frames at k / fps for every k with k / fps within the run: periods start at 0, T, ..., duration_s
N_FRAMES = math.floor(DURATION_S * VIDEO.fps + 1e-9) + 1
NAO_ZC_M = LIPMParameters.from_settings(PlantSettings()).com_height_m
FOVY_DEG = 45.0  # MuJoCo's default <visual><global fovy/>, which the generated model keeps
CAPTION_ROWS = 22  # the legend band at the top of each frame (fri_mpc.render.caption)


def _run_cli(args, **env_changes):
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    env.update(env_changes)
    return subprocess.run([sys.executable, "-m", "fri_mpc.cli", *args], check=False, capture_output=True, text=True, env=env,
                          timeout=600)


def _frames(path):
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return meta, [np.frombuffer(raw, np.uint8).reshape(h, w, 3) for raw in reader]


def _red_pixels(frame) -> int:
    """Pixels of the push arrow's saturated red below the caption (the legend has a red square too)."""
    body = frame[CAPTION_ROWS:].astype(int)
    return int(np.sum((body[..., 0] > 150) & (body[..., 1] < 70) & (body[..., 2] < 70)))


@pytest.fixture(scope="module")
def filmed(tmp_path_factory):
    """The folder of one ``fri-mpc run push ... --video``, and the decoded frames of its run.mp4."""
    out = tmp_path_factory.mktemp("video") / "run"
    proc = _run_cli(["run", "push", *SETS, "--out", str(out), "--video", "--quiet"])
    assert proc.returncode == 0, proc.stderr
    assert "run.mp4" in proc.stdout
    meta, frames = _frames(out / "run.mp4")
    return out, meta, frames


def test_a_half_second_run_writes_an_mp4_of_every_frame_with_the_push_drawn_while_it_acts(filmed):
    """--video writes run.mp4: 640x480 at 30 fps, one frame per 1/30 s simulated, not blank, arrow only in the push."""
    out, meta, frames = filmed
    assert meta["size"] == (VIDEO.width_px, VIDEO.height_px)
    assert meta["fps"] == pytest.approx(VIDEO.fps)
    assert len(frames) == N_FRAMES  # 16: real-time playback of the 0.5 s
    first = frames[0]
    assert first.std() > 20.0  # a picture, not a flat colour
    assert len(np.unique(first.reshape(-1, 3) // 16, axis=0)) > 50
    times = np.arange(N_FRAMES) / VIDEO.fps
    pushed = (times >= PUSH_S[0]) & (times < PUSH_S[1] - 1e-9)
    reds = np.array([_red_pixels(f) for f in frames])
    assert reds[pushed].min() > 100, reds
    assert reds[~pushed].max() < 10, reds
    assert not (out / "run.partial.mp4").exists()


def _pixel(point_m, lookat_m, settings: VideoSettings, scale_m: float, fovy_deg: float, size_px) -> tuple[int, int]:
    """Where MuJoCo's free camera puts a world point (pinhole, vertical field of view ``fovy_deg``; row 0 on top).

    The camera frame is MuJoCo's (mjv_updateCamera): forward ``(ce ca, ce sa, se)``, up ``(-se ca, -se sa, ce)``,
    eye at ``lookat - distance forward`` (a = azimuth, e = elevation).
    """
    a, e = math.radians(settings.camera_azimuth_deg), math.radians(settings.camera_elevation_deg)
    forward = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    up = np.array([-math.sin(e) * math.cos(a), -math.sin(e) * math.sin(a), math.cos(e)])
    right = np.cross(forward, up)
    eye = np.asarray(lookat_m) - settings.camera_distance_heights * scale_m * forward
    rel = np.asarray(point_m) - eye
    w, h = size_px
    focal_px = 0.5 * h / math.tan(math.radians(fovy_deg) / 2)
    depth = rel @ forward
    return round(0.5 * w + focal_px * (rel @ right) / depth), round(0.5 * h - focal_px * (rel @ up) / depth)


def test_the_cop_pins_are_drawn_where_the_camera_projects_them(filmed):
    """The balls atop the demanded (orange) and measured (blue) CoP pins sit at the pixels a pinhole model gives."""
    import csv

    out, meta, frames = filmed
    with open(out / "log.csv") as fh:
        rows = list(csv.DictReader(fh))
    col = {name: np.array([float(r[name]) for r in rows]) for name in
           ("time_s", "com_x_m", "com_y_m", "cop_demanded_x_m", "cop_demanded_y_m", "cop_measured_x_m", "cop_measured_y_m")}
    scale = NAO_ZC_M  # the robot's height, its highest body origin (the CoM) at time 0, within the contact's 24 um sink
    # the frame whose CoPs lie farthest from the leg (pushed sideways), so that nothing hides the balls
    k = int(np.argmax([abs(col["cop_demanded_y_m"][_row(col, i)]) for i in range(N_FRAMES)]))
    i = _row(col, k)
    lookat = (col["com_x_m"][i], col["com_y_m"][i], 0.5 * scale)
    ground_z = 0.0005 * scale  # fri_mpc.render.video: the pins stand on z = 2 and 3 ground_z, 0.30 and 0.18 high
    checks = (("demanded", 2 * ground_z + 0.30 * scale, lambda c: c[0] > 170 and c[1] > 80 and c[2] < 90),
              ("measured", 3 * ground_z + 0.18 * scale, lambda c: c[0] < 90 and c[1] > 120 and c[2] > 170))
    for which, z, looks_right in checks:
        ball = (col[f"cop_{which}_x_m"][i], col[f"cop_{which}_y_m"][i], z)
        u, v = _pixel(ball, lookat, VIDEO, scale, FOVY_DEG, meta["size"])
        colour = frames[k][v - 1 : v + 2, u - 1 : u + 2].reshape(-1, 3).mean(axis=0)
        assert looks_right(colour), (which, k, (u, v), colour)


def _row(col, k: int) -> int:
    """The log row of frame k: the first sample at or after k / fps."""
    return int(np.searchsorted(col["time_s"], k / VIDEO.fps - 1e-9))


def test_recording_leaves_the_run_unchanged_and_its_poses_replay_to_the_logged_com():
    """The plant's frames: one per 1/fps, each the pose at its period's start; the run is bit for bit the same."""
    cfg = load_config("push", OVERRIDES)
    plain_log, _ = build_run(cfg).simulate()
    run = build_run(cfg)
    run.plant.record_video(VIDEO.fps)
    log, _ = run.simulate()
    for name, values in plain_log.signals.items():
        if name != "controller_step_us":  # wall time
            np.testing.assert_array_equal(log.signals[name], values, err_msg=name)
    frames = run.plant.video_frames()
    T = cfg.simulation.control_period_s
    k = np.arange(N_FRAMES)
    assert len(frames) == N_FRAMES
    # frame k holds the first control period starting at or after k / fps
    assert np.all(frames.time_s >= k / VIDEO.fps - 1e-9) and np.all(frames.time_s < k / VIDEO.fps + T)
    model = run.plant.video_model()
    assert model.nq == run.plant.model.nq
    data = mujoco.MjData(model)
    rows = np.rint(frames.time_s / T).astype(int)
    com = model.body(run.plant.video_body).id
    for i, row in enumerate(rows):
        data.qpos[:] = frames.qpos[i]
        mujoco.mj_forward(model, data)
        # an independent route to the CoM: the log's com_m is the plant's state() at that sample
        np.testing.assert_allclose(data.xpos[com][:2], log.signals["com_m"][row], rtol=0, atol=1e-12)
    # the push as the plant applies it: m d on the CoM, over the push only
    force = np.linalg.norm(frames.push_force_N, axis=1)
    on = (frames.time_s >= PUSH_S[0]) & (frames.time_s < PUSH_S[1])
    np.testing.assert_allclose(force[on], 15.0, rtol=1e-12)
    assert np.all(force[~on] == 0.0)


def test_the_lipm_engine_refuses_video_with_one_line_before_the_run(tmp_path, capsys, monkeypatch):
    """--video on plant.engine = 'lipm': exit 2, one line naming the option and the MuJoCo engine, nothing written."""
    monkeypatch.setenv("MUJOCO_GL", "egl")  # the command would otherwise choose it for this process
    out = tmp_path / "out"
    rc = main(["run", "paper", "--out", str(out), "--video", "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("fri-mpc: option refused: --video")
    assert "plant.engine = 'mujoco'" in err
    assert not out.exists()


@pytest.mark.parametrize("backend", ["nogl", "glx"])
def test_without_opengl_video_is_refused_with_one_line_before_the_run(tmp_path, backend):
    """No GL context ('nogl': a backend MuJoCo does not know; 'glx': X without a display): exit 2, one line."""
    out = tmp_path / "out"
    proc = _run_cli(["run", "push", *SETS, "--out", str(out), "--video", "--quiet"], MUJOCO_GL=backend)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("fri-mpc: option refused: --video") and "OpenGL" in lines[0]
    assert f"MUJOCO_GL='{backend}'" in lines[0]
    assert not out.exists()


def test_the_python_api_records_with_video_true_and_save_writes_run_mp4(tmp_path):
    """fri_mpc.simulate(..., video=True).save(dir) writes run.mp4 beside metrics.json (in a fresh process)."""
    out = tmp_path / "api"
    script = ("import json, sys, fri_mpc; "
              "fri_mpc.simulate('push', json.loads(sys.argv[2]), video=True).save(sys.argv[1], figures=False)")
    overrides = json.dumps({**OVERRIDES, "simulation.duration_s": 0.2})
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-c", script, str(out), overrides], check=False, capture_output=True,
                          text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert {"metrics.json", "run.mp4"} <= {p.name for p in out.iterdir()}
    _, frames = _frames(out / "run.mp4")
    assert len(frames) == math.floor(0.2 * VIDEO.fps + 1e-9) + 1  # 7


def test_the_python_api_refuses_video_on_the_lipm_engine(monkeypatch):
    """simulate(..., video=True) on the LIPM engine: a ConfigError naming 'video', before the run."""
    monkeypatch.setenv("MUJOCO_GL", "egl")
    with pytest.raises(ConfigError, match=r"^video = True: expected a MuJoCo engine"):
        fri_mpc.simulate("paper", {"simulation.duration_s": 1.0}, video=True)
    with pytest.raises(ConfigError, match=r"^video = 'yes': expected True or False"):
        fri_mpc.simulate("paper", {"simulation.duration_s": 1.0}, video="yes")


def test_the_humanoid_films_whole_with_the_pelvis_push_drawn(tmp_path):
    """A 0.3 s G1 run pushed at the pelvis over [0.1, 0.2) s: one frame per 1/30 s, a picture, the arrow while pushed.

    The frame count is that of the telescopic test's rule (k / fps within the run); the arrow's red only
    while the push acts, as on the telescopic plant.
    """
    duration, push = 0.3, (0.1, 0.2)
    sets = {"simulation.duration_s": duration, "simulation.transient_s": 0.0, "disturbance.push_force_N": 60.0,
            "disturbance.push_start_s": push[0], "disturbance.push_duration_s": push[1] - push[0],
            "disturbance.pulse_mps2": "[0.0, 0.0]"}
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    out = tmp_path / "g1"
    proc = _run_cli(["run", "g1_push", *args, "--out", str(out), "--video", "--quiet"])
    assert proc.returncode == 0, proc.stderr
    meta, frames = _frames(out / "run.mp4")
    assert len(frames) == math.floor(duration * VIDEO.fps + 1e-9) + 1
    first = frames[0][CAPTION_ROWS:]
    assert first.std() > 20.0 and len(np.unique(first.reshape(-1, 3) // 16, axis=0)) > 50
    times = np.arange(len(frames)) / VIDEO.fps
    pushed = (times >= push[0]) & (times < push[1] - 1e-9)
    reds = np.array([_red_pixels(f) for f in frames])
    assert reds[pushed].min() > 100 and reds[~pushed].max() < 10, reds
