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
  robot's measured ones (a phase-consistent point), not at frame 0.
- **Reversals through Stand** (``via_stand_steps``, beyond the paper). A switch that reverses the base
  velocity (:func:`tiangou.sim.motion_table.reverses`: forward to backward and back, the clips' mean (vx, vy)
  each of at least 0.3 m/s, more than 120° apart) first plays the still clip (Stand) for that many control steps, then switches on
  (``deploy.agent.reverse_via_stand_s``). A new command during the pass ends it (the selection switches as
  usual). With no still clip (:func:`tiangou.sim.motion_table.stand_clip`, the env's Stand) or ``via_stand_steps`` 0 every
  switch is direct. Measured on the committed command policy over 12 switch times (``bench/bench_switches.py``,
  README "Command switches"): forward to backward held at 9 direct and 12 through 0.5 s of Stand; backward
  to forward at 3 and 2 (the policy sinks in Stand after walking backward); turn left to turn right, direct,
  at 12.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiangou.sim.motion_table import loop_frame, reverses, stand_clip  # noqa: F401  (loop_frame re-exported)
from tiangou.transforms import yaw_of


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
    """Plays ``clips`` frame by frame (see module docstring); ``horizon`` are the observed future frames.

    The reference root lives in the world: its pose for the current frame is carried forward by the
    clip's own displacement each step, from where it was anchored (the robot's pose at the start).
    ``leash`` [m] and ``yaw_leash`` [rad] bound how far it may run from the robot: beyond them it is
    pulled back onto the leash, so the policy still sees the lag it learnt to correct (its training
    episodes ended at 0.6 m), but never an error it did not train on. ``leash=0`` re-anchors at the
    robot every step (for a bridge that estimates no position).
    """

    def __init__(self, clips: list[ReferenceClip], horizon: list[int], yaw_weight: float = 0.5,
                 leash: float = 0.3, yaw_leash: float = 0.5, via_stand_steps: int = 0):
        if not clips:
            raise ValueError("a reference player needs at least one clip")
        if via_stand_steps < 0:
            raise ValueError(f"via_stand_steps must be >= 0, got {via_stand_steps}")
        self.clips = clips
        self.horizon = [int(h) for h in horizon]
        self.yaw_weight = float(yaw_weight)
        self.leash, self.yaw_leash = float(leash), float(yaw_leash)
        self.via_stand_steps = int(via_stand_steps)
        self.clip = self.select(np.zeros(3))
        self.frame = 0
        self.world: tuple[np.ndarray, float] | None = None  # reference root (x, y) and yaw of the current frame
        self.still = stand_clip(np.array([c.command for c in clips]))  # the clip a reversal passes through
        self.passing = 0  # control steps left of a reversal's pass through the still clip
        self._pending = self.clip  # the clip that pass leads to

    @property
    def current(self) -> ReferenceClip:
        return self.clips[self.clip]

    def select(self, command: np.ndarray) -> int:
        """Index of the clip whose mean command is nearest to ``command`` (3,)."""
        cmd = np.asarray(command, dtype=float)
        dist = [np.linalg.norm(c.command[:2] - cmd[:2]) + self.yaw_weight * abs(c.command[2] - cmd[2]) for c in self.clips]
        return int(np.argmin(dist))

    def reverses(self, a: int, b: int) -> bool:
        """Whether switching from clip ``a`` to clip ``b`` reverses the base velocity (module docstring); never
        for the still clip."""
        return self.still not in (a, b) and reverses(self.clips[a].command, self.clips[b].command)

    def set_command(self, command: np.ndarray, q_measured: np.ndarray | None = None) -> bool:
        """Switch to the clip ``command`` selects, at the frame nearest to the robot's measured joint angles
        (or, without them, to the current reference frame's); a reversal passes through the still clip first
        (module docstring). True if the clip changed."""
        new = self.select(command)
        if self.passing:
            if new == self._pending:
                return False
            self.passing = 0
        if new == self.clip:
            return False
        if self.via_stand_steps and self.still is not None and self.reverses(self.clip, new):
            self._pending, self.passing, new = new, self.via_stand_steps, self.still
        q_now = self.current.q[self.frame] if q_measured is None else np.asarray(q_measured, float)
        target = self.clips[new]
        self.frame = int(np.argmin(np.sum((target.q[: target.loop] - q_now) ** 2, axis=1)))
        self.clip = new
        return True

    def anchor(self, base_pos: np.ndarray, base_yaw: float) -> None:
        """Put the reference root of the current frame at the robot."""
        self.world = (np.asarray(base_pos[:2], float).copy(), float(base_yaw))

    def advance(self) -> None:
        """One control step forward, wrapping at the loop frame; the world reference moves with the clip."""
        c, k = self.current, self.frame
        if self.world is not None:
            p0, y0, _ = c.virtual(k)
            p1, y1, _ = c.virtual(k + 1)
            xy, yaw = self.world
            self.world = (xy + (_rot(yaw - y0) @ (p1 - p0))[:2], yaw + (y1 - y0))
        self.frame = (k + 1) % c.loop
        self.passing = max(0, self.passing - 1)

    def q_target(self) -> np.ndarray:
        """Reference joint angles (12,) of the current frame (what an offset action is added to)."""
        return self.current.q[self.frame]

    def _leash(self, base_pos: np.ndarray, base_yaw: float) -> None:
        if self.world is None or self.leash <= 0:
            self.anchor(base_pos, base_yaw)
            return
        xy, yaw = self.world
        off = xy - base_pos[:2]
        dist = float(np.linalg.norm(off))
        if dist > self.leash:
            xy = base_pos[:2] + off * (self.leash / dist)
        dyaw = (yaw - base_yaw + np.pi) % (2 * np.pi) - np.pi
        if abs(dyaw) > self.yaw_leash:
            yaw = base_yaw + np.sign(dyaw) * self.yaw_leash
        self.world = (xy, float(yaw))

    def rows(self, base_pos: np.ndarray, base_yaw: float, command: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The observation's reference part for the current frame.

        Returns ``fixed`` (5 + 12H,) = phase (2), command (3: the clip's, or ``command``), future joint
        angles; and ``future_root`` (H, 3), world positions [m] of the reference root at frames k+h.
        """
        self._leash(np.asarray(base_pos, float), float(base_yaw))
        c, k = self.current, self.frame
        pos_k, yaw_k, _ = c.virtual(k)
        assert self.world is not None  # _leash anchors it
        xy, yaw = self.world
        fixed = [c.phase_command[k, :2], c.phase_command[k, 2:5] if command is None else np.asarray(command, float)]
        future = np.empty((len(self.horizon), 3))
        turn = _rot(yaw - yaw_k)
        for i, h in enumerate(self.horizon):
            pos_h, _, row = c.virtual(k + h)
            fixed.append(c.q[row])
            d = turn @ (pos_h - pos_k)
            future[i] = [xy[0] + d[0], xy[1] + d[1], pos_h[2]]
        return np.concatenate(fixed), future
