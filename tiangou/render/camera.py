"""The tracking camera: where it looks each frame, and the pinhole model that puts world points on the image.

The camera looks at a target that follows the tracked base in x and y (smoothed, at a fixed height
``target_z``), from ``distance`` [m] at yaw ψ and pitch θ [deg]: its forward direction is
f = (cos θ cos ψ, cos θ sin ψ, sin θ) and its eye e = target − distance · f. That is MuJoCo's free
camera (``lookat``, ``distance``, ``azimuth`` ψ, ``elevation`` θ) and PyBullet's
``computeViewMatrix(e, target, up=z)`` alike, so both simulators film the same view, and
:meth:`View.project` (right r = f × z / |f × z|, up u = r × f, focal length (H/2)/tan(fov/2) [px])
draws the overlays on either image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tiangou.render.settings import camera_view


@dataclass(frozen=True)
class View:
    """One frame's camera: ``target`` (3,) [m], ``distance`` [m], ``yaw``/``pitch`` [deg], ``fov`` [deg],
    image ``width`` × ``height`` [px]."""

    target: np.ndarray
    distance: float
    yaw: float
    pitch: float
    fov: float
    width: int
    height: int

    @property
    def forward(self) -> np.ndarray:
        ps, ts = math.radians(self.yaw), math.radians(self.pitch)
        return np.array([math.cos(ts) * math.cos(ps), math.cos(ts) * math.sin(ps), math.sin(ts)])

    @property
    def eye(self) -> np.ndarray:
        return np.asarray(self.target, dtype=float) - self.distance * self.forward

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Right, up and forward unit vectors (3,) each."""
        f = self.forward
        r = np.cross(f, [0.0, 0.0, 1.0])
        r /= np.linalg.norm(r)
        return r, np.cross(r, f), f

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (N, 2) (x right, y down) of world points (N, 3) [m], and whether each lies in
        front of the camera (N,)."""
        p = np.atleast_2d(np.asarray(points, dtype=float)) - self.eye
        r, u, f = self.basis()
        x, y, z = p @ r, p @ u, p @ f
        focal = 0.5 * self.height / math.tan(math.radians(self.fov) / 2)
        zs = np.where(z > 1e-6, z, 1e-6)
        return np.stack([0.5 * self.width + focal * x / zs, 0.5 * self.height - focal * y / zs], axis=1), z > 1e-6


class TrackingCamera:
    """Follows a base through a walk (module docstring). ``camera``: a named view (:data:`CAMERAS`);
    ``smoothing`` the target's time constant [s] (0: rigidly on the base)."""

    def __init__(self, camera: str, distance: float, pitch: float, fov: float, width: int, height: int,
                 target_z: float = 0.35, smoothing: float = 0.3):
        self.yaw0, self.follows_heading = camera_view(camera)
        self.distance, self.pitch, self.fov = float(distance), float(pitch), float(fov)
        self.width, self.height, self.target_z, self.smoothing = int(width), int(height), float(target_z), float(smoothing)

    def views(self, t: np.ndarray, base_xy: np.ndarray, heading: np.ndarray) -> list[View]:
        """One :class:`View` per frame time ``t`` (F,) [s] for the base's ``base_xy`` (F, 2) [m] and
        ``heading`` (F,) [rad]; the target follows through a first-order filter (no jitter of the gait)."""
        out = []
        xy = np.asarray(base_xy[0], dtype=float).copy()
        yaw = float(heading[0]) if len(heading) else 0.0
        for k in range(len(t)):
            a = 1.0 if self.smoothing <= 0 or k == 0 else 1.0 - math.exp(-(t[k] - t[k - 1]) / self.smoothing)
            xy += a * (np.asarray(base_xy[k], dtype=float) - xy)
            yaw += a * ((heading[k] - yaw + math.pi) % (2 * math.pi) - math.pi)
            cam_yaw = self.yaw0 + (math.degrees(yaw) if self.follows_heading else 0.0)
            out.append(View(np.array([xy[0], xy[1], self.target_z]), self.distance, cam_yaw, self.pitch, self.fov,
                            self.width, self.height))
        return out
