"""The imitation task over a batch of simulated worlds: reset (RSI), step, reward, termination.

This is the engine under both the gymnasium env (a batch of one) and the rsl-rl VecEnv (a batch
per process). Everything after the physics is vectorised over the batch, and the physics is
whichever backend ``env.backend`` names (:mod:`tiangou.sim.backends`).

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
from tiangou.sim.actions import action_targets, safe_target_window
from tiangou.sim.backends import worlds_for
from tiangou.sim.config import EnvConfig
from tiangou.sim.motion_table import MotionTable
from tiangou.sim.observations import critic_size, fill_observations, policy_size, reference_rows
from tiangou.sim.randomization import sample_physics
from tiangou.sim.reward import ImitationReward, size_scale
from tiangou.sim.termination import REASONS, termination_reasons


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
        self.horizon = np.asarray(cfg.ref_horizon, dtype=int)
        self.table = MotionTable.for_env(clips, cfg, self.spec.name,
                                         unroll_frames=cfg.max_episode_length + int(self.horizon.max()) + 1)
        self.kp = cfg.kp or self.spec.kp
        self.kd = cfg.kd if cfg.kd is not None else self.spec.kd
        limit = cfg.torque_limit if cfg.torque_limit is not None else self.spec.torque_limits
        self.worlds = worlds_for(cfg, self.spec, n, self.kp, self.kd, limit)
        if seed is None or isinstance(seed, (int, np.integer)):
            self.rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(n)]
        else:
            if len(seed) != n:
                raise ValueError(f"expected {n} seeds, got {len(seed)}")
            self.rngs = [np.random.default_rng(int(s)) for s in seed]
        self.policy_dim = policy_size(len(self.horizon))
        self.critic_dim = critic_size(len(self.horizon))
        self.size_scale = size_scale(cfg.reward, body_length(self.spec))
        self.reward_fn = ImitationReward(cfg.reward, self.size_scale)
        self._q_lower, self._q_upper = self.spec.q_lower, self.spec.q_upper
        t = self.table
        clip_of_row = np.repeat(np.arange(t.num_clips), t.lengths)
        self._clip_last_row = t.offsets + t.lengths - 1
        self._ref_fixed, self._ref_future_root = reference_rows(
            t.phase_command, t.q, t.root_pos, self._clip_last_row[clip_of_row], self.horizon)
        self._unit_offset = static_stand_torque(self.spec, 1.0, cfg.gravity_offset_share) / self.kp  # per kg of total mass
        w = self.table.durations if cfg.clip_sampling == "duration" else np.ones(self.table.num_clips)
        self._clip_p = w / w.sum()
        self.clip = np.zeros(n, dtype=int)
        self.row = np.zeros(n, dtype=int)  # reference row being tracked (not clamped to the clip)
        self.last_row = np.zeros(n, dtype=int)  # last row of each env's clip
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
        self.reset()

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
            last = int(t.loops[c]) if t.loop_mode == "wrap" else max(1, int(t.lengths[c]) - self.cfg.min_start_steps)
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
        rows = self.row
        self.target[ids] = self.table.q[rows[ids]] + self.offset[ids]
        out5, _ = self.reward_fn(self.worlds.state, self.table.state[rows])
        # new arrays, not writes into the old ones: step_autoreset has handed those out
        self.reward, self.terms, self.reasons = self.reward.copy(), self.terms.copy(), self.reasons.copy()
        self.reward[ids], self.terms[ids], self.reasons[ids] = out5[ids, 0], out5[ids, 1:], False
        self._observe(rows)

    def set_reference_state(self, i: int, clip: int, frame: int) -> None:
        """Teleport world ``i`` to frame ``frame`` of ``clip`` (pose and velocities of the reference)."""
        t = self.table
        r = int(t.offsets[clip] + min(frame, t.lengths[clip] - 1))
        self.clip[i], self.row[i], self.last_row[i] = clip, r, self._clip_last_row[clip]
        self.worlds.reset(i, t.q[r], t.dq[r], t.root_pos[r], t.root_quat[r], t.lin_vel[r], t.ang_vel[r])

    # -- stepping --------------------------------------------------------------------------------
    def step(self, actions: np.ndarray, time_out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Apply actions (n, 12), advance one control step; return (terminated, truncated), each (n,).

        Truncation is the clip's end, or ``time_out`` (n,) when given, else the internal time
        limit ``cfg.max_episode_length``. Rewards and terms land in :attr:`reward` / :attr:`terms`.
        """
        cfg, t, w = self.cfg, self.table, self.worlds
        self.row += 1
        self.steps += 1
        rows = np.minimum(self.row, self.last_row)
        ref = t.state[rows]
        previous = self.target
        a, self.target = action_targets(actions, ref[:, :12], cfg.action_mode, cfg.action_scale, cfg.action_clip,
                                        self._q_lower, self._q_upper, self.offset)
        sc = cfg.safety_clamp
        if sc.enabled:  # the deployed agent's limits (tiangou.deploy.safety), measured q of this step
            lo, hi = safe_target_window(w.q, previous, self._q_lower, self._q_upper, sc.torque_limit / self.kp,
                                        sc.max_target_rate * cfg.control_dt)
            hi = np.maximum(lo, hi)  # where the windows miss (the agent would damp), the lower bound wins
            self.target = np.minimum(np.maximum(self.target, lo), hi)
        w.step(self.target, cfg.substeps, previous, self.latency if cfg.randomization.enabled else None)
        w.read_state()
        self.action = a
        out5, err = self.reward_fn(w.state, ref)
        self.ep_sum += out5
        self.reward, self.terms = out5[:, 0], out5[:, 1:]
        self.reasons = termination_reasons(cfg.termination, err[:, 2], w.rot, w.other_contact)
        terminated = self.reasons.any(axis=1)
        truncated = self.row >= self.last_row
        truncated |= self.steps >= cfg.max_episode_length if time_out is None else time_out
        self._observe(rows)
        return terminated, np.greater(truncated, terminated)  # truncated and not terminated

    def step_autoreset(self, actions: np.ndarray, time_out: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """:meth:`step`, then reset the finished episodes; what a vectorised env returns.

        Keys: ``obs`` (n, critic_dim) after the resets, ``reward`` (n,), ``terminated``,
        ``truncated`` (n,) bool, ``terms`` (n, 4); for finished episodes ``episode_mean`` (n, 5)
        (mean total reward and terms per step), ``episode_steps`` (n,) and ``reasons`` (n, 3).
        """
        terminated, truncated = self.step(actions, time_out)
        # step() hands out fresh arrays for reward, terms and reasons, so no copies are needed
        out = {"reward": self.reward, "terminated": terminated, "truncated": truncated, "terms": self.terms,
               "reasons": self.reasons}
        done = terminated | truncated
        if done.any():
            out["episode_steps"] = self.steps.copy()
            out["episode_mean"] = self.ep_sum / np.maximum(self.steps, 1)[:, None]
            self.reset(np.flatnonzero(done))
        else:
            out["episode_steps"] = np.zeros(self.n, dtype=int)
            out["episode_mean"] = np.zeros((self.n, 5))
        out["obs"] = self.obs.copy()
        return out

    @property
    def frame(self) -> np.ndarray:
        """Frame index (n,) within each env's clip of the reference being tracked."""
        return self.row - self.table.offsets[self.clip]

    def compute_reward(self) -> tuple[np.ndarray, np.ndarray]:
        """Reward (n,) and terms (n, 4) of the current simulator state against the current frame."""
        self.worlds.read_state()
        out5, _ = self.reward_fn(self.worlds.state, self.table.state[np.minimum(self.row, self.last_row)])
        return out5[:, 0], out5[:, 1:]

    def _observe(self, rows: np.ndarray) -> None:
        w = self.worlds
        fill_observations(self.obs, w.state, w.rot, w.foot_contact, self.action, self._ref_fixed[rows],
                          self._ref_future_root[rows])

    @property
    def policy_obs(self) -> np.ndarray:
        """Policy group (n, policy_dim), a view of :attr:`obs`."""
        return self.obs[:, :self.policy_dim]

    def close(self) -> None:
        self.worlds.close()
