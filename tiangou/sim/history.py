"""The ``policy_history`` observation: the last H policy observations of each env, oldest first.

A policy that reads a window of its past observations (the Transformer actor, ``ppo.arch:
transformer``) gets it from :class:`ObsHistory`, which the vectorised env, the evaluation and the
robot-side agent all use, so the window means the same in training and on the robot:

- row ``i`` of :attr:`ObsHistory.flat` is ``[o_{t-H+1}, …, o_{t-1}, o_t]`` flattened, shape (H·d,);
- at an episode start (or when the agent's policy takes over) the window is filled with the first
  observation (a robot standing still has a constant past; zeros would be a past no policy saw).
"""

from __future__ import annotations

import numpy as np


class ObsHistory:
    """``length`` observations of ``dim`` values for ``n`` envs (see the module docstring)."""

    def __init__(self, n: int, dim: int, length: int):
        if length < 1:
            raise ValueError("history length must be at least 1")
        self.length, self.dim = int(length), int(dim)
        self.buf = np.zeros((int(n), self.length, self.dim), dtype=np.float32)

    def reset(self, obs: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Fill the windows of ``rows`` (a bool mask or indices; None: all) with ``obs`` (n, dim)."""
        obs = np.asarray(obs, dtype=np.float32)
        if rows is None:
            self.buf[:] = obs[:, None, :]
        else:
            self.buf[rows] = obs[rows][:, None, :]
        return self.flat

    def push(self, obs: np.ndarray, fresh: np.ndarray | None = None) -> np.ndarray:
        """Append ``obs`` (n, dim) to every window; ``fresh`` rows (new episodes) start over with it."""
        self.buf[:, :-1] = self.buf[:, 1:]
        self.buf[:, -1] = obs
        if fresh is not None and np.any(fresh):
            self.reset(obs, fresh)
        return self.flat

    @property
    def flat(self) -> np.ndarray:
        """(n, length·dim), oldest first."""
        return self.buf.reshape(self.buf.shape[0], -1)
