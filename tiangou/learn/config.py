"""Typed configuration of PPO imitation training: the ``ppo`` and ``train`` sections.

``ppo`` holds the knobs of the paper's Tables I and II (the ones Bayesian optimisation tunes, §III-D)
plus the few PPO settings the paper leaves at their defaults; ``train`` holds the budget (envs,
steps per env, total env steps), the seed, checkpointing and evaluation. Defaults of ``ppo`` come
from ``conf/ppo/baseline.yaml`` (Tables I/II baseline); ``conf/ppo/paper_optimum.yaml`` is Table III.
"""

from __future__ import annotations

import math
import os
from typing import Annotated, Any, Literal

from pydantic import Field, SerializerFunctionWrapHandler, field_validator, model_serializer, model_validator

from tiangou.config import Section

Activation = Literal["relu", "tanh", "elu"]
Arch = Literal["mlp", "ddpm", "transformer"]


class DDPMConfig(Section):
    """The DDPM actor (``ppo.arch: ddpm``; :mod:`tiangou.learn.models`): its denoiser is an MLP of
    ``actor_hidden_dims`` and ``activation``."""

    steps: int = Field(10, ge=1, le=1000, description="K: reverse (denoising) steps per action.")
    schedule: Literal["cosine", "linear"] = Field(
        "cosine", description="Noise schedule: cosine (Nichol & Dhariwal) or Ho et al.'s linear, rescaled to K steps.")
    embedding_dim: int = Field(16, ge=2, multiple_of=2, description="Sinusoidal step-embedding size.")


class TransformerConfig(Section):
    """The Transformer actor-critic (``ppo.arch: transformer``; :mod:`tiangou.learn.models`).

    ``actor_hidden_dims``/``critic_hidden_dims`` do not apply to it; ``activation`` neither (GELU blocks).
    """

    history: int = Field(8, ge=1, le=256, description=(
        "H: policy observations it attends over (the env's policy_history group; the robot-side "
        "agent keeps the same window)."))
    d_model: int = Field(64, ge=4, description="Token width.")
    heads: int = Field(4, ge=1, description="Attention heads (d_model must be a multiple).")
    layers: int = Field(2, ge=1, description="Encoder blocks.")
    ff_dim: int = Field(128, ge=1, description="Feed-forward width of a block.")
    pooling: Literal["last", "mean"] = Field("last", description="Output token: the newest observation's, or the mean.")

    @model_validator(mode="after")
    def _heads_divide(self) -> TransformerConfig:
        if self.d_model % self.heads:
            raise ValueError(f"d_model {self.d_model} is not a multiple of heads {self.heads}")
        return self


class PPOConfig(Section):
    """Network architecture and PPO hyperparameters (paper Tables I–III, Eq. 11)."""

    arch: Arch = Field("mlp", description=(
        "Actor-critic architecture: mlp (the paper's baseline and BO networks), ddpm (a DDPM actor, MLP critic) "
        "or transformer (Transformer actor and critic over an observation history); see tiangou/learn/models.py."))
    ddpm: DDPMConfig = Field(default_factory=DDPMConfig, description="Settings of arch ddpm.")
    transformer: TransformerConfig = Field(default_factory=TransformerConfig, description="Settings of arch transformer.")
    activation: Activation = Field("relu", description="Hidden-layer activation of actor and critic.")
    actor_hidden_dims: list[int] = Field([512, 512], description="Hidden layer widths of the actor MLP.")
    critic_hidden_dims: list[int] = Field([512, 512], description="Hidden layer widths of the critic MLP.")
    learning_rate: float = Field(1e-5, gt=0, description="Adam learning rate (initial value if adaptive).")
    schedule: Literal["fixed", "adaptive"] = Field(
        "fixed", description="fixed: the paper tunes the rate itself; adaptive: rsl-rl's KL-driven rate.")
    desired_kl: float = Field(0.01, gt=0, description="Target KL of the adaptive schedule.")
    clip_param: float = Field(0.2, gt=0, description="PPO clipping threshold epsilon of Eq. 11.")
    num_learning_epochs: int = Field(1, ge=1, description="Optimisation epochs over each rollout.")
    batch_size: int = Field(64, ge=1, description=(
        "The paper's batch size (Table II: 32-256), read as batch_reading says: samples per mini-batch "
        "(mapped to num_mini_batches), or the mini-batch count itself."))
    batch_reading: Literal["samples", "minibatches"] = Field("samples", description=(
        "What batch_size counts. samples: samples per mini-batch, num_mini_batches = num_envs * num_steps_per_env "
        "/ batch_size (rounded); minibatches: num_mini_batches = batch_size (capped at the rollout). Left out of "
        "the section's dump and hash at its default, so cache keys and BO study files made before it stand "
        "(tiangou/learn/rsl_config.py)."))
    gamma: float = Field(0.95, gt=0, le=1, description="Discount factor of Eq. 1.")
    lam: float = Field(0.95, ge=0, le=1, description="GAE lambda.")
    entropy_coef: float = Field(0.0, ge=0, description="Entropy bonus weight.")
    value_loss_coef: float = Field(1.0, ge=0, description="Value-loss weight.")
    max_grad_norm: float = Field(1.0, gt=0, description="Gradient-norm clip.")
    init_noise_std: float = Field(0.5, gt=0, description="Initial action std (action units of the env).")
    obs_normalization: bool = Field(True, description="Empirical observation normaliser in actor and critic.")

    @field_validator("actor_hidden_dims", "critic_hidden_dims")
    @classmethod
    def _widths_positive(cls, v: list[int]) -> list[int]:
        if not v or any(w < 1 for w in v):
            raise ValueError("hidden sizes must be a non-empty list of positive integers")
        return v

    @model_serializer(mode="wrap")
    def _omit_default_reading(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        """The dump without ``batch_reading`` at its default: the section's hash (every train cache key, every BO
        study file name) is what it was before the key existed."""
        data = handler(self)
        if isinstance(data, dict) and data.get("batch_reading") == "samples":
            del data["batch_reading"]
        return data

    @property
    def history(self) -> int | None:
        """The ``policy_history`` window the actor reads: H for the Transformer, None (only ``policy``) else."""
        return self.transformer.history if self.arch == "transformer" else None


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one, else the machine's count)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


class TrainConfig(Section):
    """Training budget, seeding, checkpoints and evaluation."""

    num_envs: int = Field(64, ge=1, description="Parallel environments.")
    num_steps_per_env: int = Field(24, ge=1, description="Control steps per env per PPO iteration.")
    total_env_steps: int = Field(2_000_000, ge=1, description="Budget: env steps over all envs.")
    seed: int = Field(0, description="Seed of torch, the env and the evaluation.")
    device: str = Field("cpu", description="Torch device of the networks.")
    torch_threads: int = Field(1, ge=0, description=(
        "torch intra-op threads (0: torch's default). The simulator steps in the same process; on a "
        "few cores torch's spinning worker threads take CPU from it (2.3x slower rollouts on 2 cores)."))
    workers: int = Field(1, ge=1, description="Subprocess workers of the vectorised env.")
    update_threads: Annotated[int, Field(ge=1)] | Literal["workers"] | None = Field(None, description=(
        "torch intra-op threads during the PPO update only (GAE, the epochs of mini-batches, the normaliser); "
        "the rollout keeps torch_threads. None: as torch_threads left them. 'workers': as many as train.workers "
        "(capped at the CPUs this process may run on): with workers > 1 their simulators idle during the update, "
        "so the update takes their cores, which pays on cores nothing else uses; on a loaded 2-core machine 2 "
        "threads made the update 8x slower (README, Training speed). 1 and 2 trained bitwise alike in our checks."))
    fused_adam: bool = Field(True, description=(
        "Adam's fused kernel (one pass over the parameters per step, ~4x faster on the CPU than torch's "
        "per-tensor loop): the same update up to float rounding; false gives the loop's numerics bit for bit."))
    split_update: bool | Literal["auto"] = Field(False, description=(
        "PPO's update with the critic's half (forward, value loss, backward, clip, Adam step) on a second thread "
        "beside the actor's (tiangou.learn.split_update; beyond rsl-rl): bitwise rsl-rl's weights, two cores "
        "during the update. true: split, an error where it does not apply (recurrent networks, RND, symmetry, "
        "mixed precision, shared parameters, an optimizer other than Adam); 'auto': split where it applies and "
        "this process may use 2 CPUs or more; false: rsl-rl's update."))
    save_interval: int = Field(50, ge=1, description="Checkpoint every this many iterations.")
    eval_episodes: int = Field(8, ge=1, description="M deterministic episodes of the evaluation (Algorithm 2).")
    eval_max_steps: int | None = Field(None, ge=1, description="Step cap per eval episode (None: env limit).")
    clips: list[str] = Field([], description="Reference clip files; empty: the synthetic trot reference.")
    register_name: str = Field("tiangou-policy", description="MLflow registered-model name of exports.")
    register_alias: str = Field("candidate", description="Alias set on the newly registered version.")

    @property
    def batch_per_iteration(self) -> int:
        """Env steps collected per iteration (num_envs × num_steps_per_env)."""
        return self.num_envs * self.num_steps_per_env

    @property
    def effective_update_threads(self) -> int:
        """The torch threads of the PPO update (``update_threads`` resolved; 0: as torch_threads left them)."""
        if self.update_threads is None:
            return self.torch_threads
        if self.update_threads == "workers":
            return max(1, min(self.workers, usable_cpus()))
        return self.update_threads

    @property
    def iterations(self) -> int:
        """PPO iterations that cover ``total_env_steps`` (rounded up, at least 1)."""
        return max(1, math.ceil(self.total_env_steps / self.batch_per_iteration))
