"""Reference clips resampled at the control rate, concatenated into flat arrays for indexing.

Resampling once at construction means a control step reads its reference by integer indexing
(no interpolation in the hot loop). Frame ``k`` of clip ``c`` is row ``offsets[c] + k``; all
arrays have G = Σ lengths rows:

- ``q`` (G, 12) [rad], ``dq`` (G, 12) [rad/s]
- ``root_pos`` (G, 3) [m], ``root_quat`` (G, 4) (x, y, z, w)
- ``lin_vel`` (G, 3) [m/s] and ``ang_vel`` (G, 3) [rad/s], both in the world frame
- ``command`` (G, 3): forward and lateral velocity [m/s] in the root's heading frame, yaw rate [rad/s]
- ``phase`` (G, 2): (sin, cos) of 2π · progress through the clip
- ``state`` (G, 37): q, dq, root_pos, root_quat, lin_vel, ang_vel side by side, the layout of
  :data:`tiangou.sim.worlds.STATE_SLICES`; ``phase_command`` (G, 5): phase then command
"""

from __future__ import annotations

import numpy as np

from tiangou.errors import DataError
from tiangou.motion.clip import MotionClip
from tiangou.transforms import quat_conjugate, quat_multiply, yaw_of


def _nlerp(q0: np.ndarray, q1: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Normalised linear quaternion interpolation (shortest arc), batched (N, 4)."""
    q1 = np.where((np.sum(q0 * q1, axis=1) < 0)[:, None], -q1, q1)
    out = (1 - w)[:, None] * q0 + w[:, None] * q1
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def angular_velocity(quat: np.ndarray, t: np.ndarray) -> np.ndarray:
    """World-frame angular velocity [rad/s] (T, 3) of an orientation track (T, 4) by central differences."""
    n = len(t)
    if n < 2:
        return np.zeros((n, 3))
    i0 = np.clip(np.arange(n) - 1, 0, n - 1)
    i1 = np.clip(np.arange(n) + 1, 0, n - 1)
    dq = quat_multiply(quat[i1], quat_conjugate(quat[i0]))
    dq = np.where((dq[:, 3] < 0)[:, None], -dq, dq)
    angle = 2 * np.arctan2(np.linalg.norm(dq[:, :3], axis=1), dq[:, 3])
    norm = np.linalg.norm(dq[:, :3], axis=1)
    axis = np.divide(dq[:, :3], norm[:, None], out=np.zeros_like(dq[:, :3]), where=norm[:, None] > 1e-12)
    return axis * (angle / (t[i1] - t[i0]))[:, None]


def resample(clip: MotionClip, dt: float) -> dict[str, np.ndarray]:
    """The clip at times 0, dt, 2 dt, … ≤ its duration, with velocities (see module docstring)."""
    if len(clip) < 2:
        raise DataError(f"clip of {clip.robot} ({clip.meta.get('source', '?')}): needs at least 2 frames, has {len(clip)}")
    t = clip.t - clip.t[0]
    k = int(np.floor(t[-1] / dt + 1e-9)) + 1
    tk = np.arange(k) * dt
    i = np.clip(np.searchsorted(t, tk, side="right") - 1, 0, len(t) - 2)
    w = np.clip((tk - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)
    lerp = lambda a: a[i] + w.reshape(-1, *([1] * (a.ndim - 1))) * (a[i + 1] - a[i])  # noqa: E731
    dq_clip = np.gradient(clip.q, t, axis=0)
    vel_clip = np.gradient(clip.root_pos, t, axis=0)
    out = {
        "q": lerp(clip.q),
        "dq": lerp(dq_clip),
        "root_pos": lerp(clip.root_pos),
        "root_quat": _nlerp(clip.root_quat[i], clip.root_quat[i + 1], w),
        "lin_vel": lerp(vel_clip),
        "ang_vel": lerp(angular_velocity(clip.root_quat, t)),
    }
    yaw = yaw_of(out["root_quat"])
    c, s = np.cos(yaw), np.sin(yaw)
    v = out["lin_vel"]
    out["command"] = np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], out["ang_vel"][:, 2]], axis=1)
    progress = 2 * np.pi * tk / max(tk[-1] + dt, dt)
    out["phase"] = np.stack([np.sin(progress), np.cos(progress)], axis=1)
    return out


class MotionTable:
    """Clips resampled at ``dt`` [s] and concatenated (see module docstring)."""

    FIELDS = ("q", "dq", "root_pos", "root_quat", "lin_vel", "ang_vel", "command", "phase")

    def __init__(self, clips: list[MotionClip], dt: float, robot: str | None = None):
        if not clips:
            raise DataError("the imitation environment needs at least one reference clip")
        for n, clip in enumerate(clips):
            if robot is not None and clip.robot != robot:
                raise DataError(f"clip {n}: made for robot {clip.robot!r}, the environment simulates {robot!r}")
        parts = [resample(c, dt) for c in clips]
        self.dt = dt
        self.lengths = np.array([len(p["q"]) for p in parts])
        self.offsets = np.concatenate([[0], np.cumsum(self.lengths)[:-1]])
        for name in self.FIELDS:
            setattr(self, name, np.concatenate([p[name] for p in parts]))
        self.durations = (self.lengths - 1) * dt
        self.state = np.concatenate([self.q, self.dq, self.root_pos, self.root_quat, self.lin_vel, self.ang_vel], axis=1)
        self.phase_command = np.concatenate([self.phase, self.command], axis=1)

    @property
    def num_clips(self) -> int:
        return len(self.lengths)

    def row(self, clip: np.ndarray, frame: np.ndarray) -> np.ndarray:
        """Global rows of frames ``frame`` of clips ``clip`` (both (B,) ints), clamped to each clip."""
        return self.offsets[clip] + np.minimum(frame, self.lengths[clip] - 1)
