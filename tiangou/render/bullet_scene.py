"""Frames from PyBullet's TinyRenderer: a CPU rasteriser, headless, no GL (``ER_TINY_RENDERER``).

The robots are loaded into a DIRECT client of their own (never the simulation's) and posed by
teleporting their base and joints, so filming cannot change a simulation. The floor is
``pybullet_data``'s plane, whose checker texture is the grid that makes speed visible. A ghost is a
second copy of the robot, tinted pale orange (TinyRenderer draws no transparency). Shadows are off: they
double the cost of a frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pybullet as pb
import pybullet_data

from tiangou.render.camera import View

GHOST_RGBA = (1.0, 0.85, 0.55, 1.0)


class BulletScene:
    """One PyBullet client holding the floor and the robots a panel shows (:meth:`pose`, :meth:`render`)."""

    simulator = "pybullet"

    def __init__(self, width: int, height: int):
        self.width, self.height = int(width), int(height)
        self.client = pb.connect(pb.DIRECT)
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        pb.loadURDF("plane.urdf", physicsClientId=self.client)
        self._robots: dict[tuple[str, int], Any] = {}

    def _robot(self, spec: Any, slot: int, ghost: bool) -> Any:
        from tiangou.robots.pybullet_model import BulletRobot

        key = (spec.name, slot)
        if key not in self._robots:
            r = BulletRobot(spec, self.client, base_pos=(0.0, 0.0, -10.0 - slot))
            if ghost:
                for link in range(-1, pb.getNumJoints(r.id, physicsClientId=self.client)):
                    pb.changeVisualShape(r.id, link, rgbaColor=GHOST_RGBA, physicsClientId=self.client)
            self._robots[key] = r
        return self._robots[key]

    def pose(self, spec: Any, slot: int, pos: np.ndarray, quat: np.ndarray, q: np.ndarray,
             ghost: bool = False) -> np.ndarray:
        """Put robot ``slot`` (one per robot shown in this scene) at a pose; its feet in the world (4, 3) [m]."""
        r = self._robot(spec, slot, ghost)
        r.reset(np.asarray(q, dtype=float), [float(v) for v in pos], [float(v) for v in quat])
        return r.foot_positions()

    def render(self, view: View) -> np.ndarray:
        """The frame (height, width, 3) uint8 seen from ``view``."""
        vm = pb.computeViewMatrix(view.eye.tolist(), np.asarray(view.target, dtype=float).tolist(), [0, 0, 1])
        pm = pb.computeProjectionMatrixFOV(view.fov, self.width / self.height, 0.05, 60.0)
        _, _, rgba, _, _ = pb.getCameraImage(self.width, self.height, vm, pm, shadow=0, renderer=pb.ER_TINY_RENDERER,
                                             flags=pb.ER_NO_SEGMENTATION_MASK, physicsClientId=self.client)
        return np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3].copy()

    def close(self) -> None:
        if self.client is not None:
            pb.disconnect(self.client)
            self.client = None
