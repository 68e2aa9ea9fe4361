"""TiangouVecEnv: the imitation task as an rsl-rl 5.x ``VecEnv``.

- ``get_observations()`` → TensorDict with groups ``policy`` (num_envs, policy_dim) and ``critic``
  (num_envs, critic_dim) = policy + privileged (base linear velocity, foot contacts, height);
  a runner's ``obs_groups`` of ``{"actor": ["policy"], "critic": ["critic"]}`` is the intended use.
  With ``history=H`` (not None) also ``policy_history`` (num_envs, H·policy_dim): the last H policy
  observations, oldest first, refilled with the first observation of each new episode
  (:class:`~tiangou.sim.history.ObsHistory`; the Transformer actor reads it).
- ``step(actions)`` → (obs, rewards (N,), dones (N,) long 0/1, extras); finished environments are
  reset inside ``step`` and their new observation returned. ``extras["time_outs"]`` (N,) marks
  truncations (time limit via ``episode_length_buf``, or the clip's end) for value bootstrapping;
  ``extras["log"]`` holds episode statistics of the environments that finished at this step
  (``Episode_Reward/<term>`` mean per step, ``Episode_Termination/<reason>`` fraction,
  ``Episode/length_s``).
- ``episode_length_buf`` (N,) is the time-limit counter; rsl-rl may randomise it
  (``init_at_random_ep_len``) and the env honours it.

``workers=1`` steps every world in this process; ``workers=k>1`` spreads them over k subprocesses
(forked; ``start_method="spawn"`` or ``"forkserver"`` where the caller's threads make fork unsafe,
which then needs the usual ``if __name__ == "__main__":`` guard in scripts). Every environment has
its own seed, so results do not depend on the number of workers.
"""

from __future__ import annotations

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from tiangou.motion.clip import MotionClip
from tiangou.robots.spec import RobotSpec, load_robot
from tiangou.sim.batch import ImitationBatch
from tiangou.sim.config import EnvConfig
from tiangou.sim.history import ObsHistory
from tiangou.sim.observations import critic_size, policy_size
from tiangou.sim.reward import TERM_NAMES
from tiangou.sim.termination import REASONS
from tiangou.sim.workers import WorkerPool


class TiangouVecEnv(VecEnv):
    """``num_envs`` imitation environments of ``clips`` (see module docstring)."""

    def __init__(self, clips: list[MotionClip], num_envs: int, cfg: EnvConfig | None = None, device: str = "cpu",
                 workers: int = 1, seed: int = 0, spec: RobotSpec | None = None, start_method: str = "fork",
                 history: int | None = None):
        self.cfg = cfg or EnvConfig()
        spec = spec or load_robot(self.cfg.robot)
        self.num_envs = int(num_envs)
        self.num_actions = 12
        self.max_episode_length = self.cfg.max_episode_length
        self.device = torch.device(device)
        self._on_cpu = self.device.type == "cpu"
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        self._lengths_of: torch.Tensor | None = None
        horizon = len(self.cfg.ref_horizon)
        self.num_obs, self.num_privileged_obs = policy_size(horizon), critic_size(horizon)
        workers = max(1, min(int(workers), self.num_envs))
        # one seed per environment, so a run does not depend on how many workers share the envs
        seeds = [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(self.num_envs)]
        self._batch: ImitationBatch | None = None
        self._pool: WorkerPool | None = None
        if workers == 1:
            self._batch = ImitationBatch(clips, self.num_envs, self.cfg, spec, seeds)
            obs = self._batch.obs.copy()
        else:
            parts = np.array_split(np.arange(self.num_envs), workers)
            self._pool = WorkerPool(clips, [len(p) for p in parts], self.cfg.model_dump(mode="json"), spec.source,
                                    [[seeds[i] for i in p] for p in parts], start_method)
            obs = np.concatenate(self._pool.observations())
        self.payload_fraction = self.cfg.randomization.payload_fraction(0)  # what its worlds start at
        self._history = ObsHistory(self.num_envs, self.num_obs, history) if history else None
        if self._history is not None:
            self._history.reset(obs[:, :self.num_obs])
        self._obs = self._to_obs(obs)

    # -- VecEnv ----------------------------------------------------------------------------------
    def get_observations(self) -> TensorDict:
        return self._obs

    def reset(self) -> TensorDict:
        """Start new episodes everywhere (rsl-rl never calls it; handy for evaluation)."""
        if self._batch is not None:
            self._batch.reset()
            obs = self._batch.obs.copy()
        else:
            assert self._pool is not None
            obs = np.concatenate(self._pool.reset())
        self.episode_length_buf.zero_()
        if self._history is not None:
            self._history.reset(obs[:, :self.num_obs])
        self._obs = self._to_obs(obs)
        return self._obs

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        a = actions.detach().cpu().numpy()
        lengths = self._lengths()
        lengths += 1
        time_out = lengths >= self.max_episode_length
        if self._batch is not None:
            r = self._batch.step_autoreset(a, time_out)
        else:
            assert self._pool is not None
            parts = self._pool.step(a, time_out)
            r = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        done = r["terminated"] | r["truncated"]
        if done.any():
            lengths[done] = 0
        if self._history is not None:
            self._history.push(r["obs"][:, :self.num_obs], done)
        if not self._on_cpu:
            self.episode_length_buf.copy_(torch.from_numpy(lengths))
        self._obs = self._to_obs(r["obs"])
        extras = {"time_outs": self._tensor(r["truncated"]), "log": self._episode_log(r, done)}
        return self._obs, self._tensor(r["reward"].astype(np.float32)), self._tensor(done.astype(np.int64)), extras

    def set_payload_fraction(self, fraction: float) -> None:
        """Open this much of ``randomization.payload_kg`` to the episodes that start from now on (0-1).

        The payload curriculum's hook (``randomization.payload_from_env_steps``): the trainer sets it
        from its env-step count before each iteration. Episodes under way keep their payload.
        """
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"payload fraction: expected 0-1, got {fraction}")
        if self._batch is not None:
            self._batch.payload_fraction = float(fraction)
        else:
            assert self._pool is not None
            self._pool.set_payload_fraction(fraction)
        self.payload_fraction = float(fraction)

    # -- helpers ---------------------------------------------------------------------------------
    def _lengths(self) -> np.ndarray:
        """Episode lengths as numpy (N,); on the CPU a view of ``episode_length_buf``.

        rsl-rl may assign a new tensor to ``episode_length_buf`` (``init_at_random_ep_len``), so
        the view is rebuilt whenever the attribute is no longer the tensor it was made from.
        """
        buf = self.episode_length_buf
        if buf is not self._lengths_of:
            self._lengths_of = buf
            self._lengths_np = buf.numpy() if self._on_cpu else buf.cpu().numpy()
        elif not self._on_cpu:
            self._lengths_np = buf.cpu().numpy()
        return self._lengths_np

    def _tensor(self, a: np.ndarray) -> torch.Tensor:
        t = torch.from_numpy(a)
        return t if self._on_cpu else t.to(self.device)

    def _to_obs(self, obs: np.ndarray) -> TensorDict:
        t = self._tensor(np.ascontiguousarray(obs, dtype=np.float32))
        groups = {"policy": t[:, :self.num_obs], "critic": t}
        if self._history is not None:
            groups["policy_history"] = self._tensor(self._history.flat.copy())
        return TensorDict(groups, batch_size=[self.num_envs], device=self.device)

    def _episode_log(self, r: dict[str, np.ndarray], done: np.ndarray) -> dict[str, float]:
        if not done.any():
            return {}
        mean = r["episode_mean"][done].mean(axis=0)
        log = {"Episode_Reward/total": float(mean[0])}
        log.update({f"Episode_Reward/{n}": float(mean[i + 1]) for i, n in enumerate(TERM_NAMES)})
        log.update({f"Episode_Termination/{n}": float(r["reasons"][done, i].mean()) for i, n in enumerate(REASONS)})
        log["Episode_Termination/time_out"] = float(r["truncated"][done].mean())
        log["Episode/length_s"] = float(r["episode_steps"][done].mean() * self.cfg.control_dt)
        if self.cfg.randomization.payload_curriculum:  # the curriculum's stage, as a training metric
            log["Curriculum/payload_fraction"] = self.payload_fraction
        return log

    def worker_cpu_seconds(self) -> float:
        """CPU time [s] used by the worker processes (0 when stepping in-process)."""
        return self._pool.cpu_seconds() if self._pool is not None else 0.0

    def close(self) -> None:
        if self._batch is not None:
            self._batch.close()
        if self._pool is not None:
            self._pool.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
