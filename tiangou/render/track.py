"""What a video shows, as plain arrays: the poses of a robot at the video's frame times, and what is drawn on them.

A :class:`Track` is one robot's motion sampled at the frames of a video: ``t`` (F,) [s], base
``pos`` (F, 3) [m] and ``quat`` (F, 4) (x, y, z, w), joint angles ``q`` (F, 12) [rad] in the
robot's joint order, foot ``contacts`` (F, 4) bool, and optionally the command ``cmd`` (F, 2)
(forward speed [m/s], yaw rate [rad/s]), a ``caption`` per frame, ``markers`` (F, K, 3) [m]
(reference points drawn as dots) and a ``ghost`` (another :class:`Track` of the same robot, drawn
translucent: a reference beside the simulated robot). A :class:`Panel` is what one camera films;
a video is one or more panels side by side at the same time base.

:class:`PoseRecorder` samples a running simulation's worlds at a frame rate. It only reads the
arrays the simulation already refreshed each step, so a walk recorded for a video is the walk
without one (tested).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tiangou.errors import ConfigError


@dataclass
class Track:
    robot: str
    t: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    q: np.ndarray
    contacts: np.ndarray
    cmd: np.ndarray | None = None
    caption: list[str] | None = None
    markers: np.ndarray | None = None
    ghost: Track | None = None

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float).reshape(-1)
        n = len(self.t)
        self.pos = np.asarray(self.pos, dtype=float).reshape(n, 3)
        self.quat = np.asarray(self.quat, dtype=float).reshape(n, 4)
        self.q = np.asarray(self.q, dtype=float).reshape(n, -1)
        self.contacts = np.asarray(self.contacts, dtype=bool).reshape(n, -1)
        if self.cmd is not None:
            self.cmd = np.asarray(self.cmd, dtype=float).reshape(n, 2)
        if self.markers is not None:
            self.markers = np.asarray(self.markers, dtype=float).reshape(n, -1, 3)
        if self.caption is not None and len(self.caption) != n:
            raise ConfigError(f"track of {self.robot}: {len(self.caption)} captions for {n} frames")
        if not np.all(np.isfinite(self.pos)) or not np.all(np.isfinite(self.q)):
            raise ConfigError(f"track of {self.robot}: non-finite base position or joint angle")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def heading(self) -> np.ndarray:
        """Yaw of the base (F,) [rad]."""
        x, y, z, w = self.quat.T
        return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    def at(self, frame_t: np.ndarray) -> Track:
        """This track at the times ``frame_t`` (each the latest sample at or before it; the first before the
        start): a track recorded at any rate onto a video's frames."""
        idx = np.clip(np.searchsorted(self.t, np.asarray(frame_t) + 1e-9, side="right") - 1, 0, len(self.t) - 1)

        def pick(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[idx]

        return Track(self.robot, np.asarray(frame_t, dtype=float), self.pos[idx], self.quat[idx], self.q[idx],
                     self.contacts[idx], pick(self.cmd), None if self.caption is None else [self.caption[i] for i in idx],
                     pick(self.markers), None if self.ghost is None else self.ghost.at(frame_t))


@dataclass
class Panel:
    """What one camera films: ``tracks`` (the first is followed by the camera), a ``title`` drawn on it."""

    tracks: list[Track]
    title: str = ""
    offsets: list[tuple[float, float]] = field(default_factory=list)  #: (x, y) [m] added to each track's base


def frame_times(duration: float, fps: float, start: float = 0.0) -> np.ndarray:
    """The frame times of a video of ``duration`` [s] at ``fps``: round(duration · fps) frames from ``start``."""
    n = max(1, int(round(duration * fps)))
    return start + np.arange(n) / fps


def clip_track(clip: Any, label: str = "") -> Track:
    """A :class:`~tiangou.motion.clip.MotionClip` as a track (time from its first frame, gait as caption)."""
    t = clip.t - clip.t[0]
    cap = [f"{label}{g}" for g in clip.gait]
    return Track(clip.robot, t, clip.root_pos, clip.root_quat, clip.q, clip.contacts, caption=cap,
                 markers=clip.foot_pos)


def go1_log_track(df: Any, t0: float = 0.0) -> Track:
    """A Go1 log (:mod:`tiangou.motion.go1_log`, with its ground truth) as a track, time ``t - t0`` [s]."""
    from tiangou.motion import go1_log as S

    missing = [c for c in (*S.BASE_POS, *S.IMU_QUAT, *S.Q, *S.CONTACT) if c not in df.columns]
    if missing:
        raise ConfigError(f"Go1 log: no {', '.join(missing)} column(s) to film (a log with ground truth is needed)")
    quat = df[["imu_qx", "imu_qy", "imu_qz", "imu_qw"]].to_numpy()
    cmd = df[["cmd_vx", "cmd_yaw_rate"]].to_numpy() if "cmd_vx" in df.columns else None
    cap = [str(g) for g in df["gait"]] if "gait" in df.columns else None
    return Track("go1", df["t"].to_numpy() - t0, df[S.BASE_POS].to_numpy(), quat, df[S.Q].to_numpy(),
                 df[S.CONTACT].to_numpy().astype(bool), cmd=cmd, caption=cap)


class PoseRecorder:
    """Samples worlds ``i`` of a running simulation every ``1/fps`` seconds of simulated time (module docstring)."""

    def __init__(self, fps: float, robot: str, world: int = 0):
        if not fps > 0:
            raise ConfigError(f"video fps must be > 0, got {fps}")
        self.period, self.robot, self.i = 1.0 / float(fps), robot, world
        self._next: float | None = None
        self._ghosts = False
        self.rows: list[tuple] = []

    def maybe_record(self, t: float, worlds: Any, cmd: tuple[float, float] = (0.0, 0.0), caption: str = "",
                     ghost: Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray] | None] | None = None) -> None:
        """Record the worlds' current state if a frame is due at simulated time ``t`` [s]; ``ghost``: called
        then for the reference's (base position, quaternion, joint angles), or None where there is none."""
        if self._next is not None and t < self._next - 1e-9:
            return
        self._next = (t if self._next is None else self._next) + self.period
        i = self.i
        pose = (worlds.pos[i].copy(), worlds.quat[i].copy(), worlds.q[i].copy())
        ref = ghost() if ghost is not None else None
        self.rows.append((t, *pose, worlds.foot_contact[i].copy(), cmd, caption, ref if ref is not None else pose))
        self._ghosts = self._ghosts or ref is not None

    def track(self) -> Track:
        if not self.rows:
            raise ConfigError("no poses were recorded (the walk ended before its first frame)")
        t, pos, quat, q, c, cmd, cap, ref = zip(*self.rows, strict=True)
        ghost = None
        if self._ghosts:
            gp, gq, gj = (np.array(x) for x in zip(*ref, strict=True))
            ghost = Track(self.robot, np.array(t), gp, gq, gj, np.zeros((len(t), 4), bool))
        return Track(self.robot, np.array(t), np.array(pos), np.array(quat), np.array(q), np.array(c),
                     cmd=np.array(cmd), caption=list(cap), ghost=ghost)
