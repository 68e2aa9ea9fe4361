"""Rebuild the actor of a checkpoint without an environment, for evaluation and export."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict

from tiangou.errors import DataError
from tiangou.learn.config import PPOConfig
from tiangou.learn.rsl_config import train_cfg


def build_actor(ppo: PPOConfig, obs_dim: int, num_actions: int) -> torch.nn.Module:
    """An rsl-rl ``MLPModel`` actor as :func:`~tiangou.learn.rsl_config.train_cfg` configures it."""
    from rsl_rl.utils import resolve_class

    cls, kwargs = resolve_class(train_cfg_actor(ppo))
    obs = TensorDict({"policy": torch.zeros(1, obs_dim)}, batch_size=[1])
    return cls(obs, {"actor": ["policy"]}, "actor", num_actions, **kwargs)


def train_cfg_actor(ppo: PPOConfig) -> dict[str, Any]:
    from tiangou.learn.config import TrainConfig

    return train_cfg(ppo, TrainConfig(num_envs=1, num_steps_per_env=1))["actor"]


def load_actor(checkpoint: str | Path, ppo: PPOConfig) -> torch.nn.Module:
    """The actor (normaliser included) of an rsl-rl checkpoint written by the trainer, in eval mode.

    Input and output sizes are read from the weights; ``ppo`` gives the architecture, and a
    mismatch (other hidden sizes or activation) raises :class:`DataError` naming the file.
    """
    try:
        state = torch.load(str(checkpoint), map_location="cpu", weights_only=False)["actor_state_dict"]
    except (FileNotFoundError, KeyError) as exc:
        raise DataError(f"{checkpoint}: not a training checkpoint ({exc})") from exc
    linear = sorted((k for k in state if k.startswith("mlp.") and k.endswith(".weight")),
                    key=lambda k: int(k.split(".")[1]))
    obs_dim, num_actions = state[linear[0]].shape[1], state[linear[-1]].shape[0]
    actor = build_actor(ppo, obs_dim, num_actions)
    try:
        actor.load_state_dict(state)
    except RuntimeError as exc:
        raise DataError(f"{checkpoint}: weights do not match the ppo config's architecture: {exc}") from exc
    return actor.eval()
