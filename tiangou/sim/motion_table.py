"""Reference clips resampled at the control rate, concatenated into flat arrays for indexing.

Resampling once at construction means a control step reads its reference by integer indexing
(no interpolation in the hot loop). Frame ``k`` of clip ``c`` is row ``offsets[c] + k``; all
arrays have G = Σ lengths rows:

- ``q`` (G, 12) [rad], ``dq`` (G, 12) [rad/s]
- ``root_pos`` (G, 3) [m], ``root_quat`` (G, 4) (x, y, z, w)
- ``lin_vel`` (G, 3) [m/s] and ``ang_vel`` (G, 3) [rad/s], both in the world frame
- ``command`` (G, 3): forward and lateral velocity [m/s] in the root's heading frame, yaw rate [rad/s]
- ``phase`` (G, 2): (sin, cos) of 2π · progress through the clip (``loop="none"``) or through its
  loop (``loop="wrap"``)
- ``state`` (G, 37): q, dq, root_pos, root_quat, lin_vel, ang_vel side by side, the layout of
  :data:`tiangou.sim.worlds.STATE_SLICES`; ``phase_command`` (G, 5): phase then command

**Looping** (``loop="wrap"``, motion_imitation's ``LoopMode: Wrap``): a cyclic gait repeats from
frame 0 after its loop frame ``L`` (:func:`loop_frame`), its root carried over: lap ``n`` continues
from where lap ``n-1`` ended, turned by the heading it gained, so a clip lasts any length. With
``unroll_frames`` the table holds each clip unrolled to ``L + unroll_frames`` frames (the env
starts an episode anywhere in the first lap and never reaches the end); without, each clip keeps
its own K frames (what a deploy bundle stores; the robot-side player wraps them the same way,
:class:`tiangou.deploy.reference.ReferenceClip`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from tiangou.errors import DataError
from tiangou.motion.clip import MotionClip
from tiangou.transforms import quat_conjugate, quat_multiply, to_heading, yaw_of

if TYPE_CHECKING:
    from tiangou.sim.config import EnvConfig


def stand_clip(clip_command: np.ndarray, tolerance: float = 0.1) -> int | None:
    """The clip whose mean command (C, 3) is nearest zero, when it is within ``tolerance`` (a Stand clip)."""
    norm = np.linalg.norm(clip_command[:, :2], axis=1) + 0.5 * np.abs(clip_command[:, 2])
    c = int(np.argmin(norm))
    return c if norm[c] <= tolerance else None


#: a switch reverses the base velocity when the two clips' mean (vx, vy) are more than this many degrees apart
REVERSAL_DEG = 120.0
#: the base speed [m/s] both clips of a reversal have (a turn's drift is not a direction: the committed policy's
#: turn clips drift at 0.24 m/s)
MOVING = 0.3


def reverses(command_a: np.ndarray, command_b: np.ndarray) -> bool:
    """Whether switching from a clip of mean command ``command_a`` (3,) to one of ``command_b`` reverses the base
    velocity: both planar speeds at least :data:`MOVING`, their directions more than :data:`REVERSAL_DEG` apart
    (forward to backward and back; never a turn's drift). The robot agent's and the env's reversal pass
    through Stand (``deploy.agent.reverse_via_stand_s``, ``env.switch.via_stand_s``) both use it."""
    u, v = np.asarray(command_a, dtype=float)[:2], np.asarray(command_b, dtype=float)[:2]
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    return min(nu, nv) >= MOVING and float(u @ v) / (nu * nv) < np.cos(np.radians(REVERSAL_DEG))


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


def _loop_cost(q: np.ndarray, start: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Squared joint-angle error plus 4 × squared per-frame velocity error between frames s and s+L."""
    v0 = q[start + 1] - q[start]
    vl = q[start + length + 1] - q[start + length]
    return np.sum((q[start + length] - q[start]) ** 2, axis=-1) + 4.0 * np.sum((vl - v0) ** 2, axis=-1)


def loop_segment(q: np.ndarray, min_fraction: float = 0.5, max_start_fraction: float = 0.25) -> tuple[int, int]:
    """The loop (start S, length L) of joint angles ``q`` (K, 12): frames S..S+L-1 repeat.

    Over starts S in the first ``max_start_fraction`` of the clip and lengths L ≥ ``min_fraction`` · K
    (with S + L + 1 < K), the pair whose frame S+L best matches frame S in pose and joint velocity
    (:func:`_loop_cost`), so a whole number of gait cycles lies in S..S+L-1 and the wrap is smooth
    even where the clip's first frame is not on the cycle (a transient or an odd step).
    """
    k = len(q)
    if k < 4:
        return 0, max(1, k - 1)
    lo = max(2, int(k * min_fraction))
    starts = np.arange(0, max(1, int(k * max_start_fraction) + 1))
    s_grid, l_grid = np.meshgrid(starts, np.arange(lo, k - 1), indexing="ij")
    ok = s_grid + l_grid + 1 < k
    if not ok.any():
        return 0, k - 1
    cost = np.full(s_grid.shape, np.inf)
    cost[ok] = _loop_cost(q, s_grid[ok], l_grid[ok])
    i, j = np.unravel_index(int(np.argmin(cost)), cost.shape)
    return int(s_grid[i, j]), int(l_grid[i, j])


def loop_frame(q: np.ndarray, min_fraction: float = 0.5) -> int:
    """The loop frame L of joint angles ``q`` (K, 12) for a loop that starts at frame 0 (frames 0..L-1
    repeat): :func:`loop_segment` with the start fixed."""
    return loop_segment(q, min_fraction, max_start_fraction=0.0)[1]


def _yaw_quat(yaw: np.ndarray) -> np.ndarray:
    return np.stack([np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)


def _rotate_z(v: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)


def unroll(part: dict[str, np.ndarray], loop: int, frames: int) -> dict[str, np.ndarray]:
    """Frames 0..frames-1 of a resampled clip ``part`` wrapped at ``loop`` (module docstring).

    Frame j = n·L + m is data row m, its root position and heading carried over from the n laps
    before it: each lap adds the displacement frame 0 → L, turned by the heading gained so far.
    Matches :meth:`tiangou.deploy.reference.ReferenceClip.virtual` frame for frame.
    """
    j = np.arange(frames)
    laps, m = np.divmod(j, loop)
    yaw = np.unwrap(yaw_of(part["root_quat"]))
    step_yaw = yaw[loop] - yaw[0]
    step_p = part["root_pos"][loop] - part["root_pos"][0]
    n_laps = int(laps.max()) + 1
    lap_start = np.zeros((n_laps, 3))  # root position where lap n starts, relative to frame 0
    for n in range(1, n_laps):
        lap_start[n] = lap_start[n - 1] + _rotate_z(step_p[None], np.array([(n - 1) * step_yaw]))[0]
    turn = laps * step_yaw
    rel = _rotate_z(part["root_pos"][m] - part["root_pos"][0], turn)
    pos = part["root_pos"][0] + lap_start[laps] + rel
    pos[:, 2] = part["root_pos"][m, 2]
    out = {name: part[name][m] for name in ("q", "dq", "command", "phase")}
    out["root_pos"] = pos
    out["root_quat"] = quat_multiply(_yaw_quat(turn), part["root_quat"][m])
    out["lin_vel"] = _rotate_z(part["lin_vel"][m], turn)
    out["ang_vel"] = _rotate_z(part["ang_vel"][m], turn)
    return out


def resample(clip: MotionClip, dt: float, loop: str = "none", min_fraction: float = 0.5,
             trim_start_s: float = 0.0) -> dict[str, np.ndarray]:
    """The clip at times 0, dt, 2 dt, … ≤ its duration, with velocities (see module docstring).

    ``trim_start_s`` [s] drops the clip's first seconds first (a gait's start-up transient, which
    is not part of its cycle); the clip must keep at least 2 frames.

    Under ``loop="wrap"`` the frames before the loop's start (:func:`loop_segment`) are dropped too,
    so frame 0 is the loop's first; ``out["loop"]`` (a 0-d int array) is its length L (K - 1 under
    ``"none"``), and the phase runs over frames 0..L-1.
    """
    if trim_start_s > 0:
        keep = int(np.searchsorted(clip.t - clip.t[0], trim_start_s - 1e-9))
        if len(clip) - keep < 2:
            raise DataError(f"clip of {clip.robot} ({clip.meta.get('source', '?')}): {clip.duration:.2f} s, "
                            f"nothing left after trimming its first {trim_start_s} s (env.loop.trim_start_s)")
        clip = clip.slice(keep, len(clip))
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
    heading = to_heading(out["lin_vel"][:, :2], yaw_of(out["root_quat"]))
    out["command"] = np.concatenate([heading, out["ang_vel"][:, 2:3]], axis=1)
    if loop == "wrap":
        start, period = loop_segment(out["q"], min_fraction)
        out = {name: v[start:] for name, v in out.items()}
        k -= start
        progress = 2 * np.pi * (np.arange(k) % period) / period
    elif loop == "none":
        period = k - 1
        progress = 2 * np.pi * tk / max(tk[-1] + dt, dt)
    else:
        raise ValueError(f"loop must be 'wrap' or 'none', got {loop!r}")
    out["phase"] = np.stack([np.sin(progress), np.cos(progress)], axis=1)
    out["loop"] = np.asarray(max(1, period))
    return out


class MotionTable:
    """Clips resampled at ``dt`` [s] and concatenated (see module docstring).

    ``loop``: ``"wrap"`` or ``"none"``; ``trim_start_s``: see :func:`resample`; ``unroll_frames``: with ``"wrap"``, each clip is unrolled to
    its loop frame plus this many frames (None: each keeps its own frames). :attr:`loops` holds L
    per clip, :attr:`lengths` the rows each clip has in the table.
    """

    FIELDS = ("q", "dq", "root_pos", "root_quat", "lin_vel", "ang_vel", "command", "phase")
    # the FIELDS, one row per frame of every clip (set from them in __init__)
    q: np.ndarray
    dq: np.ndarray
    root_pos: np.ndarray
    root_quat: np.ndarray
    lin_vel: np.ndarray
    ang_vel: np.ndarray
    command: np.ndarray
    phase: np.ndarray

    def __init__(self, clips: list[MotionClip], dt: float, robot: str | None = None, loop: str = "none",
                 min_fraction: float = 0.5, unroll_frames: int | None = None, trim_start_s: float = 0.0):
        if not clips:
            raise DataError("the imitation environment needs at least one reference clip")
        for n, clip in enumerate(clips):
            if robot is not None and clip.robot != robot:
                raise DataError(f"clip {n}: made for robot {clip.robot!r}, the environment simulates {robot!r}")
        parts = [resample(c, dt, loop, min_fraction, trim_start_s) for c in clips]
        self.loop_mode = loop
        self.loops = np.array([int(p["loop"]) for p in parts])
        #: each clip's mean command over its loop (C, 3): what the robot agent selects a clip by
        self.clip_command = np.array([p["command"][: int(p["loop"])].mean(axis=0) for p in parts])
        #: each clip's name: its gait label, else its first frame's gait
        names = [str(c.meta.get("gait") or (c.gaits[0] if len(c) else f"clip {n}")) for n, c in enumerate(clips)]
        self.names = [f"{x} ({n})" if names.count(x) > 1 else x for n, x in enumerate(names)]  # unique
        #: each clip's own duration [s] (before any unrolling)
        self.durations = np.array([(len(p["q"]) - 1) * dt for p in parts])
        if loop == "wrap" and unroll_frames is not None:
            parts = [unroll(p, int(p["loop"]), int(p["loop"]) + int(unroll_frames)) for p in parts]
        self.dt = dt
        self.lengths = np.array([len(p["q"]) for p in parts])
        self.offsets = np.concatenate([[0], np.cumsum(self.lengths)[:-1]])
        for name in self.FIELDS:
            setattr(self, name, np.concatenate([p[name] for p in parts]))
        self.state = np.concatenate([self.q, self.dq, self.root_pos, self.root_quat, self.lin_vel, self.ang_vel], axis=1)
        self.phase_command = np.concatenate([self.phase, self.command], axis=1)

    @classmethod
    def for_env(cls, clips: list[MotionClip], env_cfg: EnvConfig, robot: str, unroll_frames: int | None = None) -> MotionTable:
        """The table of the env section ``env_cfg`` (its control rate and ``loop`` settings)."""
        lc = env_cfg.loop
        return cls(clips, env_cfg.control_dt, robot=robot, loop=lc.mode, min_fraction=lc.min_fraction,
                   unroll_frames=unroll_frames if lc.mode == "wrap" else None, trim_start_s=lc.trim_start_s)

    @property
    def num_clips(self) -> int:
        return len(self.lengths)

    def row(self, clip: np.ndarray, frame: np.ndarray) -> np.ndarray:
        """Global rows of frames ``frame`` of clips ``clip`` (both (B,) ints), clamped to each clip."""
        return self.offsets[clip] + np.minimum(frame, self.lengths[clip] - 1)
