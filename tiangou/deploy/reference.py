"""Reference playback on the robot: the clip a command selects, looped, and the rows the observation needs.

The policy's observation carries reference frames (phase, velocity command, future joint angles,
future root; :mod:`tiangou.sim.observations`), so the agent plays the retargeted clips the policy
was trained on, at the control rate:

- **Selection.** Each clip has a mean command (forward, lateral speed [m/s], yaw rate [rad/s]) over
  its loop; a command selects the nearest clip, distance ``|Δv| + yaw_weight · |Δω|`` (Stand for a
  zero command when a Stand clip was trained).
- **Looping.** A cyclic gait repeats from frame 0 after its loop frame ``L`` (:func:`loop_frame`: the
  frame in the second half whose pose and joint velocity best match frame 0). The root carries over
  (motion_imitation's ``LoopMode: Wrap``): frames past ``L`` continue from frame ``L``'s position
  and heading, so a clip plays for any length.
- **Switching.** A new clip starts at the frame of its loop whose joint angles are nearest to the
  current reference frame's (a phase-consistent point), not at frame 0.
- **Root rows.** The future root the observation needs is the clip's displacement from the current
  frame to frames k+h, turned into the robot's heading frame and added to the robot's position, with
  the clip's own height: the robot tracks the motion from where it is (a real robot has no world
  position to track against).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiangou.transforms import yaw_of


def loop_frame(q: np.ndarray, min_fraction: float = 0.5) -> int:
    """The loop frame L of joint angles ``q`` (K, 12): frames 0..L-1 repeat (K >= 4)."""
    k = len(q)
    if k < 4:
        return k - 1
    lo = max(2, int(k * min_fraction))
    cand = np.arange(lo, k - 1)
    if len(cand) == 0:
        return k - 1
    v0 = q[1] - q[0]
    pose = np.sum((q[cand] - q[0]) ** 2, axis=1)
    vel = np.sum(((q[cand + 1] - q[cand]) - v0) ** 2, axis=1)
    return int(cand[np.argmin(pose + 4.0 * vel)])


@dataclass
class ReferenceClip:
    """One clip at the control rate: ``q`` (K, 12) [rad], ``root_pos`` (K, 3) [m], ``root_quat`` (K, 4)
    (x, y, z, w), ``phase_command`` (K, 5) (sin, cos of the phase; command), ``loop`` (L), ``name``."""

    name: str
    q: np.ndarray
    root_pos: np.ndarray
    root_quat: np.ndarray
    phase_command: np.ndarray
    loop: int

    def __post_init__(self) -> None:
        self.yaw = np.unwrap(yaw_of(self.root_quat))
        self.command = self.phase_command[: self.loop, 2:5].mean(axis=0)

    def virtual(self, j: int) -> tuple[np.ndarray, float, int]:
        """Position, yaw and data row of looped frame ``j`` (j may pass the loop frame any number of times)."""
        loop = self.loop
        p, yaw = self.root_pos[0].copy(), self.yaw[0]
        laps, m = divmod(j, loop)
        step_p = self.root_pos[loop] - self.root_pos[0]
        step_yaw = self.yaw[loop] - self.yaw[0]
        for _ in range(laps):  # laps is 0 or 1 for the horizons observations use
            p = p + _rot(yaw - self.yaw[0]) @ step_p
            yaw = yaw + step_yaw
        d = _rot(yaw - self.yaw[0]) @ (self.root_pos[m] - self.root_pos[0])
        pos = p + d
        pos[2] = self.root_pos[m, 2]
        return pos, yaw + self.yaw[m] - self.yaw[0], m


def _rot(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class ReferencePlayer:
    """Plays ``clips`` frame by frame (see module docstring); ``horizon`` are the observed future frames."""

    def __init__(self, clips: list[ReferenceClip], horizon: list[int], yaw_weight: float = 0.5):
        if not clips:
            raise ValueError("a reference player needs at least one clip")
        self.clips = clips
        self.horizon = [int(h) for h in horizon]
        self.yaw_weight = float(yaw_weight)
        self.clip = self.select(np.zeros(3))
        self.frame = 0

    @property
    def current(self) -> ReferenceClip:
        return self.clips[self.clip]

    def select(self, command: np.ndarray) -> int:
        """Index of the clip whose mean command is nearest to ``command`` (3,)."""
        cmd = np.asarray(command, dtype=float)
        dist = [np.linalg.norm(c.command[:2] - cmd[:2]) + self.yaw_weight * abs(c.command[2] - cmd[2]) for c in self.clips]
        return int(np.argmin(dist))

    def set_command(self, command: np.ndarray) -> bool:
        """Switch to the clip ``command`` selects, at its nearest pose; True if the clip changed."""
        new = self.select(command)
        if new == self.clip:
            return False
        q_now = self.current.q[self.frame]
        target = self.clips[new]
        self.frame = int(np.argmin(np.sum((target.q[: target.loop] - q_now) ** 2, axis=1)))
        self.clip = new
        return True

    def advance(self) -> None:
        """One control step forward, wrapping at the loop frame."""
        self.frame = (self.frame + 1) % self.current.loop

    def q_target(self) -> np.ndarray:
        """Reference joint angles (12,) of the current frame (what an offset action is added to)."""
        return self.current.q[self.frame]

    def rows(self, base_pos: np.ndarray, base_yaw: float, command: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The observation's reference part for the current frame.

        Returns ``fixed`` (5 + 12H,) = phase (2), command (3: the clip's, or ``command``), future joint
        angles; and ``future_root`` (H, 3), world positions [m] anchored at the robot (module docstring).
        """
        c, k = self.current, self.frame
        pos_k, yaw_k, _ = c.virtual(k)
        fixed = [c.phase_command[k, :2], c.phase_command[k, 2:5] if command is None else np.asarray(command, float)]
        future = np.empty((len(self.horizon), 3))
        turn = _rot(float(base_yaw) - yaw_k)
        for i, h in enumerate(self.horizon):
            pos_h, _, row = c.virtual(k + h)
            fixed.append(c.q[row])
            d = turn @ (pos_h - pos_k)
            future[i] = [base_pos[0] + d[0], base_pos[1] + d[1], pos_h[2]]
        return np.concatenate(fixed), future
