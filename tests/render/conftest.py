"""Render fixtures: both simulators' renderers (MuJoCo's skipped, saying what to install, where EGL is missing)."""

from __future__ import annotations

import numpy as np
import pytest

SIMULATORS = ["pybullet", "mujoco"]


def require(simulator: str) -> None:
    """Skip a MuJoCo test on a machine without EGL (the message says what to install)."""
    if simulator != "mujoco":
        return
    from tiangou.render.mujoco_scene import MujocoScene, RenderUnavailable

    try:
        MujocoScene(64, 48).close()
    except RenderUnavailable as exc:
        pytest.skip(str(exc))


def standing_track(robot: str = "tiangou", seconds: float = 1.0, rate: float = 50.0, vx: float = 0.0):
    """A track of ``robot`` in its default pose, its base moving at ``vx`` [m/s] (0: standing still)."""
    from tiangou.render.track import Track
    from tiangou.robots.spec import load_robot

    spec = load_robot(robot)
    t = np.arange(int(round(seconds * rate))) / rate
    n = len(t)
    pos = np.stack([vx * t, np.zeros(n), np.full(n, 0.5 if robot == "tiangou" else 0.3)], axis=1)
    contacts = np.ones((n, 4), bool)
    return Track(robot, t, pos, np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)), np.tile(spec.default_q, (n, 1)), contacts,
                 cmd=np.tile([vx, 0.0], (n, 1)), caption=["stand"] * n)
