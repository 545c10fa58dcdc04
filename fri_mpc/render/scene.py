"""What the video draws over MuJoCo's own picture: user geoms added to an ``mjvScene``.

Each function appends geoms after :meth:`mujoco.Renderer.update_scene` has
filled the scene from the model, so they are drawn in the same pass (lit,
depth-tested) and never touch the model or the data. Colours are RGBA in
[0, 1]; :data:`COLOURS` names them, and the caption's legend uses the same.
"""

from __future__ import annotations

import mujoco
import numpy as np

#: what each overlay is drawn in (the legend of the caption says the same)
COLOURS = {
    "push": (0.90, 0.10, 0.10, 1.0),
    "support polygon": (1.00, 1.00, 1.00, 1.0),
    "demanded CoP": (1.00, 0.55, 0.00, 1.0),
    "measured CoP": (0.00, 0.75, 1.00, 1.0),
}

_IDENTITY = np.eye(3).ravel()
_GEOM = mujoco.mjtGeom


class SceneFull(RuntimeError):
    """The scene has no room for another geom (raise ``max_geom`` of the renderer)."""


def _next_geom(scene: mujoco.MjvScene):
    if scene.ngeom >= scene.maxgeom:
        raise SceneFull(f"mjvScene holds at most {scene.maxgeom} geoms")
    geom = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    return geom


def _finish(geom, emission: float) -> None:
    geom.emission = emission  # partly self-lit: the overlays read against a shaded ground
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR


def add_connector(scene: mujoco.MjvScene, kind: int, width_m: float, start_m, end_m, rgba, emission: float = 0.4):
    """A capsule, cylinder, arrow or line of ``width_m`` from ``start_m`` to ``end_m`` (world, [m])."""
    geom = _next_geom(scene)
    mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), _IDENTITY, np.asarray(rgba, dtype=np.float32))
    mujoco.mjv_connector(geom, kind, float(width_m), np.asarray(start_m, dtype=float), np.asarray(end_m, dtype=float))
    _finish(geom, emission)
    return geom


def add_disc(scene: mujoco.MjvScene, centre_xy_m, radius_m: float, z_m: float, rgba, emission: float = 0.6):
    """A flat disc of ``radius_m`` lying on the plane ``z = z_m`` at ``centre_xy_m`` ([m])."""
    geom = _next_geom(scene)
    thickness = 0.05 * radius_m
    pos = np.array([centre_xy_m[0], centre_xy_m[1], z_m + thickness])
    mujoco.mjv_initGeom(geom, _GEOM.mjGEOM_CYLINDER, np.array([radius_m, thickness, 0.0]), pos, _IDENTITY,
                        np.asarray(rgba, dtype=np.float32))
    _finish(geom, emission)
    return geom


def add_pin(scene: mujoco.MjvScene, centre_xy_m, radius_m: float, height_m: float, z_m: float, rgba) -> None:
    """A ground marker seen over a foot: a disc at ``centre_xy_m`` on ``z = z_m``, a thin stem up to ``height_m``
    and a ball of ``radius_m`` on top."""
    add_disc(scene, centre_xy_m, radius_m, z_m, rgba)
    base = np.array([centre_xy_m[0], centre_xy_m[1], z_m])
    top = base + (0.0, 0.0, height_m)
    add_connector(scene, _GEOM.mjGEOM_CYLINDER, 0.15 * radius_m, base, top, rgba)
    geom = _next_geom(scene)
    mujoco.mjv_initGeom(geom, _GEOM.mjGEOM_SPHERE, np.array([radius_m, 0.0, 0.0]), top, _IDENTITY,
                        np.asarray(rgba, dtype=np.float32))
    _finish(geom, 0.6)


def add_polygon_outline(scene: mujoco.MjvScene, vertices_xy_m, width_m: float, z_m: float, rgba) -> None:
    """The closed outline of a polygon lying on ``z = z_m``: one thin capsule per edge."""
    verts = np.asarray(vertices_xy_m, dtype=float)
    z = np.full((len(verts), 1), z_m + 0.5 * width_m)
    pts = np.hstack([verts, z])
    for a, b in zip(pts, np.roll(pts, -1, axis=0)):
        add_connector(scene, _GEOM.mjGEOM_CAPSULE, 0.5 * width_m, a, b, rgba)


def add_push_arrow(scene: mujoco.MjvScene, point_m, force_N, length_m: float, width_m: float, rgba,
                   gap_m: float = 0.0) -> bool:
    """An arrow of ``length_m`` along ``force_N`` ending ``gap_m`` short of ``point_m``; False (nothing drawn) for no force."""
    f = np.asarray(force_N, dtype=float)
    norm = float(np.linalg.norm(f))
    if not norm > 0.0 or not length_m > 0.0:
        return False
    tip = np.asarray(point_m, dtype=float) - f * (gap_m / norm)
    add_connector(scene, _GEOM.mjGEOM_ARROW, width_m, tip - f * (length_m / norm), tip, rgba, emission=0.5)
    return True
