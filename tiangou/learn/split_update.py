"""PPO's update with the actor and the critic on two threads (``train.split_update``; beyond rsl-rl).

rsl-rl's :meth:`~rsl_rl.algorithms.PPO.update` runs, per mini-batch, the actor's and the critic's forward
passes, one backward pass through their summed loss, a gradient clip per network and one Adam step over
both. The two networks share no parameters and are clipped apart, so the two halves are independent but for
the learning rate, which the adaptive schedule sets from the actor's KL divergence before the step. Here the
critic's half (forward, value loss, backward, clip, Adam step) runs on a second thread while this thread
does the actor's: torch releases the GIL inside its operations, so at one intra-op thread each the two halves
take two cores. On this project's 2-core machine that is the core the env workers' simulators leave idle
during the update (``README.md``, "Training speed").

The arithmetic is rsl-rl's: the same mini-batches in the same order, the actor's sampling on this thread
(the global RNG advances as in rsl-rl), the same losses and clips, Adam's per-parameter step on the same
state (the two step over the optimizer's own state and hyper-parameters), so the trained weights are
bitwise rsl-rl's (``tests/learn/test_training_speed.py``). What it does not cover (recurrent networks, RND,
symmetry, several GPUs, mixed precision, shared parameters, another optimizer than Adam) is named by
:func:`unsupported` and runs rsl-rl's update.
"""

from __future__ import annotations

from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import torch
from torch import nn


def unsupported(alg: Any) -> str | None:
    """Why ``alg`` (an rsl-rl PPO) cannot take the split update, or None when it can."""
    if alg.actor.is_recurrent or alg.critic.is_recurrent:
        return "a recurrent actor or critic"
    if alg.rnd is not None:
        return "RND"
    if alg.symmetry is not None:
        return "symmetry augmentation"
    if alg.is_multi_gpu:
        return "several GPUs"
    if alg.use_mixed_precision:
        return "mixed precision"
    if not isinstance(alg.optimizer, torch.optim.Adam):
        return f"the optimizer {type(alg.optimizer).__name__} (Adam only)"
    if {id(p) for p in alg.actor.parameters()} & {id(p) for p in alg.critic.parameters()}:
        return "parameters shared by the actor and the critic"
    return None


class _Half:
    """One network's Adam: its parameters of the optimizer's groups, stepping on the optimizer's own state."""

    def __init__(self, optimizer: torch.optim.Adam, params: Iterable[nn.Parameter]):
        mine = {id(p) for p in params}
        self.optimizer = optimizer
        self.groups = [[p for p in g["params"] if id(p) in mine] for g in optimizer.param_groups]
        self.params = [p for g in self.groups for p in g]
        self.adam: torch.optim.Adam | None = None

    def has_state(self) -> bool:
        """Adam's moments exist for every parameter here (stepped before, or loaded from a checkpoint)."""
        state = self.optimizer.state
        return all(len(state.get(p, ())) > 0 for p in self.params)

    def zero_grad(self) -> None:
        for p in self.params:
            p.grad = None

    def step(self) -> None:
        """Adam's step for these parameters under the optimizer's present hyper-parameters (lr included)."""
        main = self.optimizer
        if self.adam is None:
            groups = [{**{k: v for k, v in g.items() if k != "params"}, "params": ps}
                      for g, ps in zip(main.param_groups, self.groups, strict=True) if ps]
            self.adam = torch.optim.Adam(groups)
        self.adam.state = main.state  # shared, so checkpoints and a resume see one state
        mine = iter(self.adam.param_groups)
        for g, ps in zip(main.param_groups, self.groups, strict=True):
            if ps:
                group = next(mine)
                group.update({k: v for k, v in g.items() if k != "params"})
        self.adam.step()


class SplitUpdate:
    """``update()`` does what ``alg.update()`` does, the critic's half on a second thread (module docstring)."""

    def __init__(self, alg: Any):
        reason = unsupported(alg)
        if reason is not None:
            raise ValueError(f"the split update does not cover {reason}")
        self.alg = alg
        self.actor = _Half(alg.optimizer, alg.actor.parameters())
        self.critic = _Half(alg.optimizer, alg.critic.parameters())
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="tiangou-critic")

    def close(self) -> None:
        self.pool.shutdown(wait=True)

    def _values(self, obs: Any) -> torch.Tensor:
        with torch.inference_mode():  # thread-local: the rollout's mode, on this thread too
            return self.alg.critic(obs).detach()

    def act(self, obs: Any) -> torch.Tensor:
        """``alg.act(obs)`` (sample the actions, store the transition) with the critic's values on the thread."""
        alg, transition = self.alg, self.alg.transition
        transition.hidden_states = (alg.actor.get_hidden_state(), alg.critic.get_hidden_state())
        values = self.pool.submit(self._values, obs)
        try:
            transition.actions = alg.actor(obs, stochastic_output=True).detach()
            transition.actions_log_prob = alg.actor.get_output_log_prob(transition.actions).detach()
            transition.distribution_params = tuple(p.detach() for p in alg.actor.output_distribution_params)
        finally:
            transition.values = values.result()
        transition.observations = obs
        return transition.actions

    def _critic_grads(self, batch: Any) -> torch.Tensor:
        """The critic's forward, value loss (rsl-rl's, clipped or not), backward and gradient clip."""
        alg = self.alg
        values = alg.critic(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[1])
        if alg.use_clipped_value_loss:
            value_clipped = batch.values + (values - batch.values).clamp(-alg.clip_param, alg.clip_param)
            value_losses = (values - batch.returns).pow(2)
            value_losses_clipped = (value_clipped - batch.returns).pow(2)
            value_loss = torch.max(value_losses, value_losses_clipped).mean()
        else:
            value_loss = (batch.returns - values).pow(2).mean()
        self.critic.zero_grad()
        (alg.value_loss_coef * value_loss).backward()
        nn.utils.clip_grad_norm_(alg.critic.parameters(), alg.max_grad_norm)
        return value_loss.detach()

    def _adapt_learning_rate(self, batch: Any, distribution_params: tuple[torch.Tensor, ...]) -> None:
        """rsl-rl's adaptive schedule: the learning rate from the actor's KL divergence, before the step."""
        alg = self.alg
        if alg.desired_kl is None or alg.schedule != "adaptive":
            return
        with torch.inference_mode():
            kl_mean = torch.mean(alg.actor.get_kl_divergence(batch.old_distribution_params, distribution_params))
            if kl_mean > alg.desired_kl * 2.0:
                alg.learning_rate = max(1e-5, alg.learning_rate / 1.5)
            elif kl_mean < alg.desired_kl / 2.0 and kl_mean > 0.0:
                alg.learning_rate = min(1e-2, alg.learning_rate * 1.5)
            for group in alg.optimizer.param_groups:
                group["lr"] = alg.learning_rate

    def update(self) -> dict[str, float]:
        alg = self.alg
        value_sum = surrogate_sum = entropy_sum = 0.0
        for batch in alg.storage.mini_batch_generator(alg.num_mini_batches, alg.num_learning_epochs):
            if alg.normalize_advantage_per_mini_batch and batch.advantages.numel() > 1:
                with torch.no_grad():
                    batch.advantages = (batch.advantages - batch.advantages.mean()) / (batch.advantages.std() + 1e-8)
            critic = self.pool.submit(self._critic_grads, batch)
            try:
                alg.actor(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[0],
                          stochastic_output=True)
                actions_log_prob = alg.actor.get_output_log_prob(batch.actions)
                distribution_params = tuple(alg.actor.output_distribution_params)
                entropy = alg.actor.output_entropy
                self._adapt_learning_rate(batch, distribution_params)
                ratio = torch.exp(actions_log_prob - batch.old_actions_log_prob.squeeze(-1))
                surrogate = -batch.advantages.squeeze(-1) * ratio
                surrogate_clipped = -batch.advantages.squeeze(-1) * torch.clamp(
                    ratio, 1.0 - alg.clip_param, 1.0 + alg.clip_param)
                surrogate_loss = torch.max(surrogate, surrogate_clipped).mean()
                self.actor.zero_grad()
                (surrogate_loss - alg.entropy_coef * entropy.mean()).backward()
                nn.utils.clip_grad_norm_(alg.actor.parameters(), alg.max_grad_norm)
            finally:
                value_loss = critic.result()  # never leave the critic's thread running into the next batch
            # the learning rate is this mini-batch's now. The first step creates Adam's state: actor, then
            # critic, in one thread, so the state's order (and a checkpoint's bytes) is rsl-rl's
            if self.actor.has_state() and self.critic.has_state():
                stepped = self.pool.submit(self.critic.step)
                try:
                    self.actor.step()
                finally:
                    stepped.result()
            else:
                self.actor.step()
                self.critic.step()
            value_sum += value_loss.item()
            surrogate_sum += surrogate_loss.item()
            entropy_sum += entropy.mean().item()
        obs = alg.storage.observations.flatten(0, 1)
        alg.actor.update_normalization(obs)
        alg.critic.update_normalization(obs)
        n = alg.num_learning_epochs * alg.num_mini_batches
        alg.storage.clear()
        return {"value": value_sum / n, "surrogate": surrogate_sum / n, "entropy": entropy_sum / n}
