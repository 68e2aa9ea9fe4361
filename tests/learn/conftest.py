"""Tiny training sizes shared by the learn tests (2 envs, 8 steps, 32-wide networks)."""

from __future__ import annotations

import os

import pytest

# the ephemeral Prefect server needs more than its default 20 s to start on a loaded 2-core machine
os.environ.setdefault("PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS", "120")

TINY_PPO = {"actor_hidden_dims": [32, 32], "critic_hidden_dims": [32, 32], "learning_rate": 1e-3,
            "batch_size": 8, "num_learning_epochs": 1}
TINY_TRAIN = {"num_envs": 2, "num_steps_per_env": 8, "total_env_steps": 32, "save_interval": 1,
              "eval_episodes": 2, "eval_max_steps": 10}


@pytest.fixture(scope="session")
def trot_clips():
    from tiangou.learn import reference_clips

    return reference_clips([])


@pytest.fixture()
def tiny(trot_clips):
    """(ppo, train, env) section dicts of a 2-iteration training."""
    from tiangou.learn import EnvConfig, PPOConfig, TrainConfig

    return (PPOConfig(**TINY_PPO).model_dump(mode="json"), TrainConfig(**TINY_TRAIN).model_dump(mode="json"),
            EnvConfig().model_dump(mode="json"))
