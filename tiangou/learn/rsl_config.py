"""Map the typed ``ppo``/``train`` sections onto rsl-rl 5.x's ``train_cfg`` dictionary.

Batch size → mini-batches. rsl-rl takes ``num_mini_batches``, the paper a mini-batch *size*. One
rollout holds ``N = num_envs × num_steps_per_env`` samples, so ``num_mini_batches = N / batch_size``.
When ``batch_size`` does not divide ``N`` the count is rounded to the nearest integer (at least 1),
which keeps each mini-batch as close to the requested size as possible: rsl-rl then uses
``N // num_mini_batches`` samples per mini-batch and leaves the last ``N mod num_mini_batches``
samples of the rollout out of the update (fewer than one per mini-batch). A ``batch_size`` larger
than ``N`` means one mini-batch of the whole rollout. :func:`minibatch_plan` reports all three.

That is the ``samples`` reading of the paper's "batch size" (Table II: 32–256), the default of
``ppo.batch_reading``. The paper does not say which it means; under ``minibatches`` the batch size
*is* the mini-batch count per update (``num_mini_batches = batch_size``, each of ``N // batch_size``
samples, the last ``N mod batch_size`` left out); a count above ``N`` is capped at ``N`` (mini-batches
of one sample). At 64 envs × 24 steps (N = 1536), batch size 32 gives 48 mini-batches of 32 samples
under ``samples`` and 32 mini-batches of 48 samples under ``minibatches``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from tiangou.learn.config import PPOConfig, TrainConfig

if TYPE_CHECKING:  # rsl-rl imports the model classes by name (MODEL_CLASSES); this line puts their code in the
    import tiangou.learn.models  # noqa: F401  training stage's cache key (tasks.caching's import scan)


@dataclass(frozen=True)
class MiniBatchPlan:
    """How one rollout of ``rollout`` samples is cut into mini-batches."""

    rollout: int  #: samples per rollout (num_envs × num_steps_per_env)
    requested: int  #: the configured batch size
    num_mini_batches: int  #: what rsl-rl is given
    mini_batch_size: int  #: samples per mini-batch actually used
    unused: int  #: samples of each rollout left out of the update
    reading: str = "samples"  #: what ``requested`` counts: samples per mini-batch, or mini-batches (ppo.batch_reading)

    @property
    def exact(self) -> bool:
        got = self.mini_batch_size if self.reading == "samples" else self.num_mini_batches
        return self.unused == 0 and got == self.requested


#: what ``ppo.batch_size`` may mean (``ppo.batch_reading``)
BATCH_READINGS = ("samples", "minibatches")


def minibatch_plan(num_envs: int, num_steps_per_env: int, batch_size: int, reading: str = "samples") -> MiniBatchPlan:
    """The mini-batch count for a requested batch size, read as ``reading`` (see the module docstring)."""
    if min(num_envs, num_steps_per_env, batch_size) < 1:
        raise ValueError("num_envs, num_steps_per_env and batch_size must be positive")
    if reading not in BATCH_READINGS:
        raise ValueError(f"batch reading {reading!r}: expected one of {', '.join(BATCH_READINGS)}")
    rollout = num_envs * num_steps_per_env
    if reading == "samples":
        count = max(1, math.floor(rollout / batch_size + 0.5))  # round half up, not to even
    else:
        count = min(batch_size, rollout)
    size = rollout // count
    return MiniBatchPlan(rollout, batch_size, count, size, rollout - count * size, reading)


#: ``ppo.arch`` → the rsl-rl model class of the actor and of the critic
MODEL_CLASSES: dict[str, tuple[str, str]] = {
    "mlp": ("rsl_rl.models:MLPModel", "rsl_rl.models:MLPModel"),
    "ddpm": ("tiangou.learn.models:DDPMModel", "rsl_rl.models:MLPModel"),
    "transformer": ("tiangou.learn.models:TransformerModel", "tiangou.learn.models:TransformerModel"),
}


def default_obs_groups(ppo: PPOConfig) -> dict[str, list[str]]:
    """What each model reads: the Transformer the ``policy_history`` group (its critic also ``critic``)."""
    if ppo.arch == "transformer":
        return {"actor": ["policy_history"], "critic": ["policy_history", "critic"]}
    return {"actor": ["policy"], "critic": ["critic"]}


def model_cfgs(ppo: PPOConfig) -> tuple[dict[str, Any], dict[str, Any]]:
    """rsl-rl's ``actor`` and ``critic`` model configs (without the distribution) for ``ppo.arch``."""
    actor_cls, critic_cls = MODEL_CLASSES[ppo.arch]
    base = {"activation": ppo.activation, "obs_normalization": ppo.obs_normalization}
    actor = {"class_name": actor_cls, **base, "hidden_dims": list(ppo.actor_hidden_dims)}
    critic = {"class_name": critic_cls, **base, "hidden_dims": list(ppo.critic_hidden_dims)}
    if ppo.arch == "ddpm":
        actor.update(ppo.ddpm.model_dump())
    elif ppo.arch == "transformer":
        t = ppo.transformer.model_dump()
        actor.update(t)
        critic.update(t)
    return actor, critic


def train_cfg(ppo: PPOConfig, train: TrainConfig, logger: dict[str, Any] | None = None,
              obs_groups: dict[str, list[str]] | None = None) -> dict[str, Any]:
    """rsl-rl's ``train_cfg`` for :class:`rsl_rl.runners.OnPolicyRunner`.

    ``obs_groups`` defaults to the env's groups: the actor sees ``policy``, the critic ``critic``
    (the policy group plus privileged state: asymmetric actor-critic); the Transformer reads
    ``policy_history`` instead (:func:`default_obs_groups`). The models are ``ppo.arch``'s
    (:data:`MODEL_CLASSES`, :mod:`tiangou.learn.models`). ``logger`` is rsl-rl's writer
    config (``{"class_name": "module:Class", **kwargs}``); None means tensorboard if a log dir is
    given to the runner.
    """
    plan = minibatch_plan(train.num_envs, train.num_steps_per_env, ppo.batch_size, ppo.batch_reading)
    actor, critic = model_cfgs(ppo)
    cfg: dict[str, Any] = {
        "num_steps_per_env": train.num_steps_per_env,
        "save_interval": train.save_interval,
        "obs_groups": obs_groups or default_obs_groups(ppo),
        "check_for_nan": True,
        "actor": {**actor, "distribution_cfg": {"class_name": "rsl_rl.modules.distribution:GaussianDistribution",
                                                "init_std": ppo.init_noise_std, "std_type": "scalar"}},
        "critic": critic,
        "algorithm": {
            "class_name": "rsl_rl.algorithms:PPO",
            "learning_rate": ppo.learning_rate,
            # rsl-rl changes the rate only under "adaptive"; any other name keeps it fixed
            "schedule": ppo.schedule,
            "desired_kl": ppo.desired_kl,
            "clip_param": ppo.clip_param,
            "num_learning_epochs": ppo.num_learning_epochs,
            "num_mini_batches": plan.num_mini_batches,
            "gamma": ppo.gamma,
            "lam": ppo.lam,
            "entropy_coef": ppo.entropy_coef,
            "value_loss_coef": ppo.value_loss_coef,
            "max_grad_norm": ppo.max_grad_norm,
            "use_clipped_value_loss": True,
            "optimizer": "adam",
        },
    }
    if logger is not None:
        cfg["logger"] = logger
    return cfg
