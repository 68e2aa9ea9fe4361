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

**Episodes like deployment** (all off by default; ``env.switch``, ``env.start``, ``env.leash``): each
world's reference root is the table's moved by a planar transform (yaw θ, offset t), identity at a
plain RSI start. A clip switch moves to another clip at its phase-consistent frame and sets the
transform so the new reference root continues from the old one; the leash pulls the transform
towards the robot as the robot agent's reference player does; a rest start zeroes the velocities;
a Stand start begins on the Stand clip and switches to the drawn one. With none of them on, the
transform stays the identity and is never applied (the hot loop is as before).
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
from tiangou.sim.motion_table import MotionTable, reverses, stand_clip
from tiangou.sim.observations import critic_size, fill_observations, policy_size, reference_rows
from tiangou.sim.randomization import sample_physics
from tiangou.sim.reward import TERM_NAMES, ImitationReward, command_kernel, size_scale
from tiangou.sim.termination import REASONS, termination_reasons
from tiangou.transforms import quat_multiply, to_heading, yaw_of

_NEVER = np.iinfo(np.int64).max // 2  # a step count no episode reaches


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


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
        self.worlds = worlds_for(cfg, self.spec, n, self.kp, self.kd, np.asarray(limit, dtype=float))
        #: the agent's window the safety clamp applies (the robot's limits unless env.safety_clamp sets them)
        self.safety = cfg.safety_clamp.limits(self.spec) if cfg.safety_clamp.enabled else None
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
        self._shaped = cfg.switch.enabled or cfg.start.stand > 0 or cfg.leash.enabled
        self.stand_clip = stand_clip(t.clip_command)
        if cfg.start.stand > 0 and (self.stand_clip is None or t.num_clips < 2):
            raise ValueError(f"env.start.stand={cfg.start.stand} needs a Stand clip (mean command ~0) besides the others; "
                             f"the clips' mean commands are {np.round(t.clip_command, 2).tolist()}")
        if cfg.switch.enabled and cfg.switch.via_stand_s > 0 and self.stand_clip is None:
            raise ValueError(f"env.switch.via_stand_s={cfg.switch.via_stand_s} needs a Stand clip (mean command ~0) to "
                             f"pass a reversal through; the clips' mean commands are "
                             f"{np.round(t.clip_command, 2).tolist()}")
        self.ref_yaw = np.zeros(n)  # the planar transform of each world's reference (module docstring)
        self.ref_xy = np.zeros((n, 2))
        self.next_switch = np.full(n, _NEVER, dtype=np.int64)
        self.pending_clip = np.full(n, -1, dtype=int)  # the clip a Stand start switches to (-1: any other)
        dr = cfg.randomization
        self._pushes = dr.enabled and dr.push.enabled
        self.next_push = np.full(n, _NEVER, dtype=np.int64)
        self._payload_high: float | None = None
        if dr.enabled and dr.payload_cap == "feasible" and dr.payload_kg[1] > dr.payload_kg[0]:
            from tiangou.robots.load import STANCES, max_payload

            self._payload_high = max(0.0, max_payload(self.spec, STANCES["4 legs"], dr.payload_margin) - cfg.payload_kg)
        #: how much of the payload range new episodes draw from (the trainer's curriculum sets it; 1: all)
        self.payload_fraction = dr.payload_fraction(0)
        self.commands = np.zeros((n, 3))  # the command each world's clip stands for (its mean command)
        #: (n,) clip per world at every reset instead of a draw (the evaluation's per-clip coverage); None: drawn
        self.fixed_clip: np.ndarray | None = None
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
        self.terms = np.zeros((n, len(TERM_NAMES)))
        self.reasons = np.zeros((n, len(REASONS)), dtype=bool)
        self.ep_sum = np.zeros((n, 1 + len(TERM_NAMES)))  # total and the terms, summed over the episode
        self.reset()

    # -- episodes --------------------------------------------------------------------------------
    def reset(self, ids: np.ndarray | list[int] | None = None) -> None:
        """Start new episodes in worlds ``ids`` (all by default) and refresh the observations."""
        ids = np.arange(self.n) if ids is None else np.asarray(ids, dtype=int)
        if ids.size == 0:
            return
        t, cfg = self.table, self.cfg
        for i in ids.tolist():
            rng = self.rngs[i]
            c = int(rng.choice(t.num_clips, p=self._clip_p))
            if self.fixed_clip is not None:  # drawn all the same: the other draws stay as they were
                c = int(self.fixed_clip[i])
            self.pending_clip[i] = -1
            if cfg.start.stand > 0 and c != self.stand_clip and rng.random() < cfg.start.stand:
                self.pending_clip[i], c = c, int(self.stand_clip)  # type: ignore[arg-type]
                self.next_switch[i] = self._steps_in(rng, cfg.start.stand_s)
            elif cfg.switch.enabled:
                self.next_switch[i] = self._steps_in(rng, cfg.switch.interval_s)
            k = int(rng.integers(0, self._start_frames(c))) if cfg.rsi else 0
            rest = cfg.start.rest > 0 and rng.random() < cfg.start.rest
            phys = sample_physics(cfg, self.worlds.base_mass0, rng, self._payload_high, self.payload_fraction)
            self.worlds.set_dynamics(i, phys.friction, phys.base_mass)
            self.latency[i] = phys.latency_steps
            self.offset[i] = self._unit_offset * self.worlds.total_mass(i) if cfg.gravity_offset else 0.0
            self.set_reference_state(i, c, k, rest=rest)
            if self._pushes:
                self.next_push[i] = self._steps_in(rng, cfg.randomization.push.interval_s)
        self.steps[ids] = 0
        self.action[ids] = 0.0
        self.ep_sum[ids] = 0.0
        self.worlds.read_state()
        rows = self.row
        self.target[ids] = self.table.q[rows[ids]] + self.offset[ids]
        reward, terms = self._reward(self._reference(rows))[:2]
        # new arrays, not writes into the old ones: step_autoreset has handed those out
        self.reward, self.terms, self.reasons = self.reward.copy(), self.terms.copy(), self.reasons.copy()
        self.reward[ids], self.terms[ids], self.reasons[ids] = reward[ids], terms[ids], False
        self._observe(rows)

    def _steps_in(self, rng: np.random.Generator, interval_s: tuple[float, float]) -> int:
        """A uniform draw in ``interval_s`` [s], in control steps (at least one)."""
        return self._steps(rng.uniform(*interval_s))

    def _steps(self, seconds: float) -> int:
        """``seconds`` in control steps (at least one)."""
        return max(1, int(round(seconds / self.cfg.control_dt)))

    def _start_frames(self, c: int) -> int:
        t = self.table
        return int(t.loops[c]) if t.loop_mode == "wrap" else max(1, int(t.lengths[c]) - self.cfg.min_start_steps)

    def set_reference_state(self, i: int, clip: int, frame: int, rest: bool = False) -> None:
        """Teleport world ``i`` to frame ``frame`` of ``clip`` (pose and velocities of the reference; zero
        velocities when ``rest``); its reference transform becomes the identity."""
        t = self.table
        r = int(t.offsets[clip] + min(frame, t.lengths[clip] - 1))
        self.clip[i], self.row[i], self.last_row[i] = clip, r, self._clip_last_row[clip]
        self.commands[i] = t.clip_command[clip]
        self.ref_yaw[i], self.ref_xy[i] = 0.0, 0.0
        if rest:
            z3, z12 = np.zeros(3), np.zeros(12)
            self.worlds.reset(i, t.q[r], z12, t.root_pos[r], t.root_quat[r], z3, z3)
        else:
            self.worlds.reset(i, t.q[r], t.dq[r], t.root_pos[r], t.root_quat[r], t.lin_vel[r], t.ang_vel[r])

    # -- the reference transform -------------------------------------------------------------------
    def _to_world(self, xy: np.ndarray, ids: np.ndarray | slice = slice(None)) -> np.ndarray:
        """Table positions (B, 2) of worlds ``ids`` through their reference transforms."""
        return to_heading(xy, -self.ref_yaw[ids]) + self.ref_xy[ids]  # rotated by +yaw, then moved

    def _reference(self, rows: np.ndarray) -> np.ndarray:
        """Reference state rows (n, 37) of each world's reference: the table's, moved by its transform."""
        ref = self.table.state[rows]
        if not self._shaped:
            return ref
        yaw = self.ref_yaw
        ref[:, 24:26] = self._to_world(ref[:, 24:26])
        half = np.zeros((self.n, 4))
        half[:, 2], half[:, 3] = np.sin(yaw / 2), np.cos(yaw / 2)
        ref[:, 27:31] = quat_multiply(half, ref[:, 27:31])
        for a in (31, 34):  # linear and angular velocity: rotated, not moved
            ref[:, a:a + 2] = to_heading(ref[:, a:a + 2], -yaw)
        return ref

    def reference_state(self) -> np.ndarray:
        """The reference (n, 37) each world tracks now (q, dq, root pose and velocity in the world)."""
        return self._reference(np.minimum(self.row, self.last_row))

    def _switch(self, ids: np.ndarray) -> None:
        """Move worlds ``ids`` to their next clip at its phase-consistent frame, reference root continuous."""
        t, cfg = self.table, self.cfg
        for i in ids.tolist():
            rng = self.rngs[i]
            old = self.clip[i]
            new = int(self.pending_clip[i])
            if new < 0:
                p = self._clip_p.copy()
                p[old] = 0.0
                new = int(rng.choice(t.num_clips, p=p / p.sum())) if p.sum() > 0 else old
            self.pending_clip[i] = -1
            through_stand = (cfg.switch.via_stand_s > 0 and self.stand_clip is not None
                             and reverses(t.clip_command[old], t.clip_command[new]))
            if through_stand:  # a reversal: Stand first, then the drawn clip (the robot agent's pass)
                self.pending_clip[i], new = new, int(self.stand_clip)  # type: ignore[arg-type]
            r_old = int(min(self.row[i], self.last_row[i]))
            pos = self._to_world(t.root_pos[r_old:r_old + 1, :2], np.array([i]))[0]
            yaw = float(yaw_of(t.root_quat[r_old]) + self.ref_yaw[i])
            loop = t.offsets[new] + np.arange(self._start_frames(new))
            r_new = int(loop[np.argmin(np.sum(np.square(t.q[loop] - self.worlds.q[i]), axis=1))])
            self.clip[i], self.row[i], self.last_row[i] = new, r_new, self._clip_last_row[new]
            self.commands[i] = t.clip_command[new]
            self.ref_yaw[i] = yaw - float(yaw_of(t.root_quat[r_new]))
            self.ref_xy[i] = 0.0
            self.ref_xy[i] = pos - self._to_world(t.root_pos[r_new:r_new + 1, :2], np.array([i]))[0]
            if through_stand:
                self.next_switch[i] = self.steps[i] + self._steps(cfg.switch.via_stand_s)
            else:
                self.next_switch[i] = (self.steps[i] + self._steps_in(rng, cfg.switch.interval_s)
                                       if cfg.switch.enabled else _NEVER)

    def _apply_leash(self, rows: np.ndarray) -> None:
        """Pull each reference root onto the leash around the robot (the agent's rule), by its transform."""
        lc, w, t = self.cfg.leash, self.worlds, self.table
        pos = self._to_world(t.root_pos[rows, :2])
        off = pos - w.pos[:, :2]
        dist = np.linalg.norm(off, axis=1)
        far = dist > lc.distance
        if far.any():
            pos[far] = w.pos[far, :2] + off[far] * (lc.distance / dist[far])[:, None]
        yaw_ref = yaw_of(t.root_quat[rows]) + self.ref_yaw
        dyaw = _wrap(yaw_ref - yaw_of(w.quat))
        turn = np.abs(dyaw) > lc.yaw
        self.ref_yaw[turn] -= dyaw[turn] - np.sign(dyaw[turn]) * lc.yaw
        if far.any() or turn.any():  # keep (or put) the root where the leash says, under the new yaw
            self.ref_xy[:] = 0.0
            self.ref_xy[:] = pos - self._to_world(t.root_pos[rows, :2])

    def _reward(self, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Total reward (n,), terms (n, 5) in TERM_NAMES order and Eq. 13's errors (n, 6) of the current state."""
        w, cc = self.worlds, self.cfg.reward.command
        out5, err = self.reward_fn(w.state, ref)
        cmd = command_kernel(cc, self.commands, to_heading(w.lin_vel[:, :2], yaw_of(w.quat)), w.ang_vel[:, 2])
        total = out5[:, 0] if cc.weight == 0 else (1.0 - cc.weight) * out5[:, 0] + cc.weight * cmd
        return total, np.concatenate([out5[:, 1:], cmd[:, None]], axis=1), err

    # -- stepping --------------------------------------------------------------------------------
    def step(self, actions: np.ndarray, time_out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Apply actions (n, 12), advance one control step; return (terminated, truncated), each (n,).

        Truncation is the clip's end, or ``time_out`` (n,) when given, else the internal time
        limit ``cfg.max_episode_length``. Rewards and terms land in :attr:`reward` / :attr:`terms`.
        """
        cfg, w = self.cfg, self.worlds
        self.row += 1
        self.steps += 1
        if self._shaped:
            due = np.flatnonzero(self.steps >= self.next_switch)
            if due.size:
                self._switch(due)
        rows = np.minimum(self.row, self.last_row)
        if cfg.leash.enabled:
            self._apply_leash(rows)
        ref = self._reference(rows)
        if self._pushes:
            self._push(np.flatnonzero(self.steps >= self.next_push))
        previous = self.target
        a, self.target = action_targets(actions, ref[:, :12], cfg.action_mode, cfg.action_scale, cfg.action_clip,
                                        self._q_lower, self._q_upper, self.offset)
        sc = self.safety
        if sc is not None:  # the deployed agent's limits (tiangou.deploy.safety), measured q of this step
            lo, hi = safe_target_window(w.q, previous, self._q_lower, self._q_upper, sc.torque_limit / self.kp,
                                        sc.max_target_rate * cfg.control_dt)
            hi = np.maximum(lo, hi)  # where the windows miss (the agent would damp), the lower bound wins
            self.target = np.minimum(np.maximum(self.target, lo), hi)
        w.step(self.target, cfg.substeps, previous, self.latency if cfg.randomization.enabled else None)
        w.read_state()
        self.action = a
        self.reward, self.terms, err = self._reward(ref)
        self.ep_sum[:, 0] += self.reward
        self.ep_sum[:, 1:] += self.terms
        heading = _wrap(yaw_of(ref[:, 27:31]) - yaw_of(w.quat)) if cfg.termination.max_heading_error else None
        self.reasons = termination_reasons(cfg.termination, err[:, 2], w.rot, w.other_contact, heading)
        terminated = self.reasons.any(axis=1)
        truncated = self.row >= self.last_row
        truncated |= self.steps >= cfg.max_episode_length if time_out is None else time_out
        self._observe(rows)
        return np.asarray(terminated), np.greater(truncated, terminated)  # truncated and not terminated

    def step_autoreset(self, actions: np.ndarray, time_out: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """:meth:`step`, then reset the finished episodes; what a vectorised env returns.

        Keys: ``obs`` (n, critic_dim) after the resets, ``reward`` (n,), ``terminated``,
        ``truncated`` (n,) bool, ``terms`` (n, 5); for finished episodes ``episode_mean`` (n, 6)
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
            out["episode_mean"] = np.zeros((self.n, 1 + len(TERM_NAMES)))
        out["obs"] = self.obs.copy()
        return out

    @property
    def frame(self) -> np.ndarray:
        """Frame index (n,) within each env's clip of the reference being tracked."""
        return self.row - self.table.offsets[self.clip]

    def compute_reward(self) -> tuple[np.ndarray, np.ndarray]:
        """Reward (n,) and terms (n, 4) of the current simulator state against the current frame."""
        self.worlds.read_state()
        reward, terms, _ = self._reward(self.reference_state())
        return reward, terms

    def _push(self, ids: np.ndarray) -> None:
        """Kick worlds ``ids``' base velocity (randomization.push) and draw their next push."""
        pc, w = self.cfg.randomization.push, self.worlds
        for i in ids.tolist():
            rng = self.rngs[i]
            kick = np.zeros(3)
            kick[:2] = rng.uniform(-pc.max_velocity, pc.max_velocity, size=2)
            w.set_base_state(i, w.pos[i].copy(), w.quat[i].copy(), w.lin_vel[i] + kick, w.ang_vel[i].copy())
            self.next_push[i] = self.steps[i] + self._steps_in(rng, pc.interval_s)

    def _observe(self, rows: np.ndarray) -> None:
        w = self.worlds
        future = self._ref_future_root[rows]
        if self._shaped:
            b, h = future.shape[:2]
            future[:, :, :2] = self._to_world(future[:, :, :2].reshape(b * h, 2), np.repeat(np.arange(b), h)).reshape(b, h, 2)
        fill_observations(self.obs, w.state, w.rot, w.foot_contact, self.action, self._ref_fixed[rows], future)

    @property
    def policy_obs(self) -> np.ndarray:
        """Policy group (n, policy_dim), a view of :attr:`obs`."""
        return self.obs[:, :self.policy_dim]

    def close(self) -> None:
        self.worlds.close()
