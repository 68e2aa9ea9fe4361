"""TiangouImitationEnv: a gymnasium.Env of Tiangou (legged mode, wheels undriven) imitating clips.

One episode: a clip is drawn (multi-clip), the robot starts at a random frame of it (RSI), and
each step a 12-vector action becomes PD targets for ``control_dt / sim_dt`` physics steps (see
:mod:`tiangou.sim.batch`). The observation is the policy group of :mod:`tiangou.sim.observations`
(float32, shape (policy_dim,)); ``info`` carries the reward terms, the privileged critic
observation, termination reasons and the clip/frame being tracked.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.robots.spec import RobotSpec
from tiangou.sim.batch import ImitationBatch
from tiangou.sim.config import EnvConfig
from tiangou.sim.reward import TERM_NAMES
from tiangou.sim.termination import REASONS

_TERM_KEYS = tuple(f"reward_{n}" for n in TERM_NAMES)
_REASON_KEYS = tuple(f"terminated_{n}" for n in REASONS)


class TiangouImitationEnv(gym.Env):
    """Imitation of ``clips`` by one simulated robot; ``cfg`` is the ``env`` section."""

    metadata = {"render_modes": []}

    def __init__(self, clips: list[MotionClip], cfg: EnvConfig | None = None, spec: RobotSpec | None = None,
                 seed: int | None = None):
        self.cfg = cfg or EnvConfig()
        self._clips = list(clips)
        self._spec = spec
        self._batch = ImitationBatch(self._clips, 1, self.cfg, spec, seed)
        bound = np.float32(self.cfg.action_clip)
        self.action_space = gym.spaces.Box(-bound, bound, shape=(12,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(self._batch.policy_dim,), dtype=np.float32)
        self._action = np.zeros((1, 12))
        self._seeded = seed is not None

    @property
    def batch(self) -> ImitationBatch:
        """The underlying batch of one (worlds, reference table, state arrays)."""
        return self._batch

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            # a fresh simulator too: PyBullet keeps contact caches between teleports, so only a new
            # world makes "same seed, same trajectory" exact
            self._batch.close()
            self._batch = ImitationBatch(self._clips, 1, self.cfg, self._spec, seed)
        self._batch.reset()
        return self._batch.policy_obs[0].copy(), self._info()

    def step(self, action):
        self._action[0] = action
        terminated, truncated = self._batch.step(self._action)
        info = self._info()
        return (self._batch.policy_obs[0].copy(), float(self._batch.reward[0]), bool(terminated[0]),
                bool(truncated[0]), info)

    def _info(self) -> dict[str, Any]:
        b = self._batch
        # one tolist() per array: scalar indexing costs a numpy call per entry
        info: dict[str, Any] = dict(zip(_TERM_KEYS, b.terms[0].tolist(), strict=True))
        info.update(zip(_REASON_KEYS, b.reasons[0].tolist(), strict=True))
        info["critic"] = b.obs[0].copy()
        info["clip"] = int(b.clip[0])
        info["frame"] = int(b.row[0] - b.table.offsets[b.clip[0]])
        return info

    def close(self) -> None:
        self._batch.close()
