"""The imitation task over a batch of PyBullet worlds: reset (RSI), step, reward, termination.

This is the engine under both the gymnasium env (a batch of one) and the rsl-rl VecEnv (a batch
per process). Everything after the physics is vectorised over the batch.

Actions (B, 12) are clipped to ±action_clip, then turned into PD targets:
- ``offset``: q* = q̂(k+1) + action_scale · a (q̂ the reference pose of the frame being tracked),
- ``absolute``: q* = a [rad],
clipped to the joint limits, plus — with ``gravity_offset`` — the static offset τ_static / Kp,
τ_static = Jᵀ(0, 0, -m g / 4) at the default pose for the episode's total mass m (payload
included). Without it the 80 kg Tiangou sags ~14 cm and saturates its knees at 57.5 N·m; with
it a zero action holds the reference pose, and the policy learns only the dynamic part.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.robots.spec import RobotSpec, load_robot
from tiangou.robots.stand import static_stand_torque
from tiangou.sim.config import EnvConfig
from tiangou.sim.motion_table import MotionTable
from tiangou.sim.observations import critic_size, fill_observations, policy_size
from tiangou.sim.randomization import sample_physics
from tiangou.sim.reward import imitation_reward, size_scale
from tiangou.sim.termination import REASONS, termination_reasons
from tiangou.sim.worlds import BulletWorlds


def body_length(spec: RobotSpec) -> float:
    """Front-to-rear hip distance [m] (the body length GenLoco's size factor refers to)."""
    from tiangou.robots.kinematics import Kinematics

    hips = Kinematics(spec).hip_positions
    return float(np.linalg.norm(hips[0] - hips[2]))


class ImitationBatch:
    """``n`` imitation episodes of ``clips`` (see module docstring).

    ``seed``: an int (each world gets a child of ``SeedSequence(seed)``), one seed per world
    (how a vectorised env hands slices to workers so results do not depend on the worker count),
    or None (fresh entropy).
    """

    def __init__(self, clips: list[MotionClip], n: int, cfg: EnvConfig, spec: RobotSpec | None = None,
                 seed: int | Sequence[int] | None = None):
        self.cfg = cfg
        self.spec = spec or load_robot(cfg.robot)
        self.n = n
        self.table = MotionTable(clips, cfg.control_dt, robot=self.spec.name)
        self.kp = cfg.kp or self.spec.kp
        self.kd = cfg.kd if cfg.kd is not None else self.spec.kd
        limit = cfg.torque_limit if cfg.torque_limit is not None else self.spec.torque_limits
        self.worlds = BulletWorlds(self.spec, n, cfg.sim_dt, self.kp, self.kd, limit)
        if seed is None or isinstance(seed, (int, np.integer)):
            self.rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n)]
        else:
            if len(seed) != n:
                raise ValueError(f"expected {n} seeds, got {len(seed)}")
            self.rngs = [np.random.default_rng(int(s)) for s in seed]
        self.horizon = np.asarray(cfg.ref_horizon, dtype=int)
        self.policy_dim = policy_size(len(self.horizon))
        self.critic_dim = critic_size(len(self.horizon))
        self.size_scale = size_scale(cfg.reward, body_length(self.spec))
        self._unit_offset = static_stand_torque(self.spec, 1.0) / self.kp  # per kg of total mass
        w = self.table.durations if cfg.clip_sampling == "duration" else np.ones(self.table.num_clips)
        self._clip_p = w / w.sum()
        self.clip = np.zeros(n, dtype=int)
        self.frame = np.zeros(n, dtype=int)
        self.steps = np.zeros(n, dtype=int)
        self.action = np.zeros((n, 12))
        self.target = np.zeros((n, 12))
        self.offset = np.zeros((n, 12))
        self.latency = np.zeros(n, dtype=int)
        self.obs = np.zeros((n, self.critic_dim), dtype=np.float32)
        self.reward = np.zeros(n)
        self.terms = np.zeros((n, 4))
        self.reasons = np.zeros((n, len(REASONS)), dtype=bool)
        self.ep_sum = np.zeros((n, 5))  # total and the 4 terms, summed over the episode

    # -- episodes --------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray | list[int] | None = None) -> None:
        """Start new episodes in worlds ``ids`` (all by default) and refresh the observations."""
        ids = np.arange(self.n) if ids is None else np.asarray(ids, dtype=int)
        if ids.size == 0:
            return
        t = self.table
        for i in ids.tolist():
            rng = self.rngs[i]
            c = int(rng.choice(t.num_clips, p=self._clip_p))
            last = max(1, int(t.lengths[c]) - self.cfg.min_start_steps)
            k = int(rng.integers(0, last)) if self.cfg.rsi else 0
            phys = sample_physics(self.cfg, self.worlds.base_mass0, rng)
            self.worlds.set_dynamics(i, phys.friction, phys.base_mass)
            self.latency[i] = phys.latency_steps
            self.offset[i] = self._unit_offset * self.worlds.total_mass(i) if self.cfg.gravity_offset else 0.0
            self.set_reference_state(i, c, k)
        self.steps[ids] = 0
        self.action[ids] = 0.0
        self.ep_sum[ids] = 0.0
        self.worlds.read_state()
        rows = self.table.row(self.clip, self.frame)
        self.target[ids] = self.table.q[rows[ids]] + self.offset[ids]
        reward, terms = self._reward(rows)
        self.reward[ids], self.terms[ids], self.reasons[ids] = reward[ids], terms[ids], False
        self._observe(rows)

    def set_reference_state(self, i: int, clip: int, frame: int) -> None:
        """Teleport world ``i`` to frame ``frame`` of ``clip`` (pose and velocities of the reference)."""
        t = self.table
        r = int(t.offsets[clip] + min(frame, t.lengths[clip] - 1))
        self.clip[i], self.frame[i] = clip, frame
        self.worlds.reset(i, t.q[r], t.dq[r], t.root_pos[r], t.root_quat[r], t.lin_vel[r], t.ang_vel[r])

    # -- stepping --------------------------------------------------------------------------------
    def step(self, actions: np.ndarray, time_out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Apply actions (n, 12), advance one control step; return (terminated, truncated), each (n,).

        Truncation is the clip's end, or ``time_out`` (n,) when given, else the internal time
        limit ``cfg.max_episode_length``. Rewards and terms land in :attr:`reward` / :attr:`terms`.
        """
        cfg, t, w = self.cfg, self.table, self.worlds
        a = np.clip(actions, -cfg.action_clip, cfg.action_clip)
        self.frame += 1
        self.steps += 1
        rows = t.row(self.clip, self.frame)
        base = t.q[rows] + cfg.action_scale * a if cfg.action_mode == "offset" else a
        previous = self.target
        self.target = np.clip(base, self.spec.q_lower, self.spec.q_upper) + self.offset
        delay = self.latency if cfg.randomization.enabled else None
        w.step(self.target, cfg.substeps, previous, delay)
        w.read_state()
        self.action[:] = a
        self.reward, terms = self._reward(rows)
        self.terms = terms
        self.ep_sum[:, 0] += self.reward
        self.ep_sum[:, 1:] += terms
        self.reasons = termination_reasons(cfg.termination, w.pos, w.quat, w.other_contact, t.root_pos[rows])
        terminated = self.reasons.any(axis=1)
        limit = self.steps >= cfg.max_episode_length if time_out is None else time_out
        truncated = (self.frame >= t.lengths[self.clip] - 1) | limit
        self._observe(rows)
        return terminated, truncated & ~terminated

    def step_autoreset(self, actions: np.ndarray, time_out: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """:meth:`step`, then reset the finished episodes; what a vectorised env returns.

        Keys: ``obs`` (n, critic_dim) after the resets, ``reward`` (n,), ``terminated``,
        ``truncated`` (n,) bool, ``terms`` (n, 4); for finished episodes ``episode_mean`` (n, 5)
        (mean total reward and terms per step), ``episode_steps`` (n,) and ``reasons`` (n, 3).
        """
        terminated, truncated = self.step(actions, time_out)
        done = terminated | truncated
        out = {"reward": self.reward.copy(), "terminated": terminated, "truncated": truncated,
               "terms": self.terms.copy(), "reasons": self.reasons.copy(), "episode_steps": self.steps.copy(),
               "episode_mean": self.ep_sum / np.maximum(self.steps, 1)[:, None]}
        self.reset(np.flatnonzero(done))
        out["obs"] = self.obs.copy()
        return out

    def compute_reward(self) -> tuple[np.ndarray, np.ndarray]:
        """Reward (n,) and terms (n, 4) of the current simulator state against the current frame."""
        self.worlds.read_state()
        return self._reward(self.table.row(self.clip, self.frame))

    def _reward(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w, t = self.worlds, self.table
        return imitation_reward(self.cfg.reward, self.size_scale, w.q, w.dq, w.pos, w.quat, w.lin_vel, w.ang_vel,
                                t.q[rows], t.dq[rows], t.root_pos[rows], t.root_quat[rows], t.lin_vel[rows],
                                t.ang_vel[rows])

    def _observe(self, rows: np.ndarray) -> None:
        t, w = self.table, self.worlds
        future = t.row(np.repeat(self.clip, len(self.horizon)), (self.frame[:, None] + self.horizon).ravel())
        future = future.reshape(self.n, -1)
        fill_observations(self.obs, w.q, w.dq, w.quat, w.lin_vel, w.ang_vel, w.pos, w.foot_contact, self.action,
                          t.phase[rows], t.command[rows], t.q[future], t.root_pos[future], privileged=True)

    @property
    def policy_obs(self) -> np.ndarray:
        """Policy group (n, policy_dim), a view of :attr:`obs`."""
        return self.obs[:, :self.policy_dim]

    def close(self) -> None:
        self.worlds.close()
