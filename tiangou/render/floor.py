"""The floor's picture, computed per pixel: a checker of ``TILE_M`` squares with grid lines, fading into a sky.

Each pixel's ray from the camera (:class:`~tiangou.render.camera.View`: d = f + x·r + y·u, x and y
its offsets from the image centre over the focal length) meets the ground z = 0 at
e + (−e_z / d_z)·d; the square it falls in gives the colour, the distance to the squares' edges
the grid line (blended over a pixel's footprint, at least ``LINE_M``), and rays that never reach the ground (d_z ≥ 0) the sky. The grid
moves under a walking robot while the tracking camera keeps the robot still, which is what makes
speed visible. The rays of a camera at fixed angles are the same every frame (only the eye moves), so
they are computed once. This is what PyBullet's frames show behind the robots (TinyRenderer spends most of a
frame on a textured ground plane; this costs a few milliseconds), and MuJoCo's floor texture matches
it (:mod:`tiangou.render.mujoco_scene`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from tiangou.render.camera import View

TILE_M = 0.4         #: side of a checker square [m] (not a divisor of 1 m: a 1 m walk shows)
LINE_M = 0.012       #: width of a grid line [m]
LIGHT = np.array([209, 214, 219], dtype=np.float32)
DARK = np.array([179, 186, 194], dtype=np.float32)
LINE = np.array([89, 97, 107], dtype=np.float32)
SKY = np.array([222, 230, 240], dtype=np.float32)
FADE_M = 25.0        #: beyond this distance the floor fades into the sky colour [m]


@functools.lru_cache(maxsize=8)
def _rays(yaw: float, pitch: float, fov: float, width: int, height: int, eye_z: float) -> tuple[np.ndarray, ...]:
    """Per pixel: whether its ray meets the ground, the hit's offset (x, y) from the eye [m], the ray's length
    to it [m] and the width of a one-pixel line there [m]; the same for every frame of a fixed-angle camera."""
    view = View(np.array([0.0, 0.0, eye_z]), 0.0, yaw, pitch, fov, width, height)
    r, u, f = view.basis()
    focal = 0.5 * height / math.tan(math.radians(fov) / 2)
    xs = (np.arange(width) + 0.5 - 0.5 * width) / focal
    ys = (0.5 * height - np.arange(height) - 0.5) / focal
    d = f[None, None, :] + xs[None, :, None] * r[None, None, :] + ys[:, None, None] * u[None, None, :]
    hit = d[..., 2] < -1e-6
    t = np.where(hit, -eye_z / np.where(hit, d[..., 2], -1.0), 0.0)
    length = t * np.linalg.norm(d, axis=-1)
    width_m = np.maximum(LINE_M, length / focal)  # a pixel's footprint on the ground, at least a line's width
    fade = np.clip(length / FADE_M, 0.0, 1.0)[..., None].astype(np.float32)
    return hit, (t * d[..., 0]).astype(np.float32), (t * d[..., 1]).astype(np.float32), width_m.astype(np.float32), fade


def floor_image(view: View) -> np.ndarray:
    """The floor and sky seen from ``view``, (height, width, 3) uint8."""
    e = view.eye
    hit, dx, dy, width_m, fade = _rays(round(view.yaw, 3), round(view.pitch, 3), view.fov, view.width, view.height,
                                       round(float(e[2]), 6))
    gx, gy = (dx + np.float32(e[0])) / TILE_M, (dy + np.float32(e[1])) / TILE_M
    checker = ((np.floor(gx) + np.floor(gy)) % 2)[..., None]
    colour = DARK + (LIGHT - DARK) * checker
    edge = np.minimum(np.abs(gx - np.round(gx)), np.abs(gy - np.round(gy))) * TILE_M
    # a line about a pixel wide at any distance, its edge blended over a pixel (no flicker, fewer bits to encode)
    colour += (LINE - colour) * np.clip(1.0 - edge / width_m, 0.0, 1.0)[..., None]
    colour += (SKY - colour) * fade
    return np.where(hit[..., None], colour, SKY).astype(np.uint8)
