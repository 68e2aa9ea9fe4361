"""Drive rsl-rl's PPO on a vectorised env: per-iteration hooks, divergence checks, resumable state.

:class:`PolicyTrainer` builds rsl-rl's :class:`~rsl_rl.runners.OnPolicyRunner` from the typed
config (its algorithm, models, storage and logging stack) and runs the rollout/update loop itself,
so that it can (a) check actions, observations, rewards and losses for NaN/inf every step and
stop with :class:`~tiangou.errors.TrainingDiverged`, (b) call a hook after every iteration (a
progress bar, early stopping by the caller), and (c) keep the step counter across a resume.

Checkpoints are rsl-rl's own format (actor, critic, optimizer state, ``iter``) with ``infos``
holding the env-step counter. ``iter`` here is the number of *completed* iterations, so a resumed
run continues at the next one; the optimizer state carries the learning rate (under the adaptive
schedule it has moved away from the configured one and is kept as it was). The observation
normalisers are buffers of the actor and critic, so their state dicts carry them.

Saving and loading do what ``OnPolicyRunner.save``/``load`` do, with two differences: the file is
written atomically (:func:`~tiangou.paths.atomic_write`: a reader such as the evaluation or the
MLflow upload never sees half a checkpoint), and it is read with ``weights_only=True``
(:func:`~tiangou.learn.checkpoint.read_checkpoint`: a resumed checkpoint may come from a user or
an MLflow store, and rsl-rl's own ``load`` unpickles freely).

Speed (``bench/bench_train_profile.py``): Adam runs its fused kernel (``train.fused_adam``; at h*'s
sizes the per-tensor loop was 40 % of an iteration), and the update may take other torch threads
than the rollout (``train.update_threads``; the rollout keeps ``train.torch_threads``), and the critic's half of
the rollout's inference and of the update may run on a second thread (``train.split_update``,
:mod:`tiangou.learn.split_update`: bitwise rsl-rl's training).
"""

from __future__ import annotations

import contextlib
import io
import os
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from tiangou.errors import ConfigError, DataError
from tiangou.learn.checkpoint import RESUME_KEYS, read_checkpoint
from tiangou.learn.config import PPOConfig, TrainConfig, usable_cpus
from tiangou.learn.divergence import check_losses, check_observations, check_tensor
from tiangou.learn.rsl_config import minibatch_plan, train_cfg
from tiangou.learn.split_update import SplitUpdate, unsupported


@dataclass
class IterationStats:
    """What one PPO iteration did (returned per iteration and passed to the hook)."""

    iteration: int  #: 0-based index of the iteration just completed
    env_steps: int  #: env steps collected so far, over all envs (survives resume)
    mean_return: float | None  #: mean undiscounted return of the last ≤100 finished episodes
    mean_episode_length: float | None  #: their mean length [control steps]
    mean_step_reward: float  #: mean reward per env step in this iteration's rollout
    episodes_finished: int  #: episodes that ended during this iteration
    losses: dict[str, float]
    learning_rate: float
    action_std: float
    collect_s: float  #: wall time of the rollout [s]
    learn_s: float  #: wall time of the PPO update [s]

    @property
    def steps_per_s(self) -> float:
        return self.batch / max(self.collect_s + self.learn_s, 1e-9)

    batch: int = field(default=0)  #: env steps in this iteration


@contextlib.contextmanager
def torch_threads(n: int):
    """torch's intra-op threads set to ``n`` inside the block (0: left as they are), then restored."""
    before = torch.get_num_threads()
    if n and n != before:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        if torch.get_num_threads() != before:
            torch.set_num_threads(before)


def use_fused_adam(optimizer: torch.optim.Optimizer, fused: bool) -> None:
    """Switch an Adam between its fused kernel and torch's default (per-tensor loop on the CPU).

    Set on the parameter groups, so it holds for an optimizer built by rsl-rl (which passes only the
    learning rate) and again after ``load_state_dict`` (which takes the groups' flags from the file).
    The state (step, moments) is the same for both.
    """
    if not isinstance(optimizer, torch.optim.Adam):
        return
    for group in optimizer.param_groups:
        group["fused"] = True if fused else None
        if fused:
            group["foreach"] = None


def split_update(alg: Any, setting: bool | str) -> SplitUpdate | None:
    """The split update of ``train.split_update`` for rsl-rl's ``alg``, or None for rsl-rl's own update."""
    if setting is False:
        return None
    reason = unsupported(alg)
    if reason is not None:
        if setting == "auto":
            return None
        raise ConfigError(f"train.split_update: true, but the split update does not cover {reason}; "
                          f"set train.split_update to false or auto")
    if setting == "auto" and usable_cpus() < 2:
        return None
    return SplitUpdate(alg)


@contextlib.contextmanager
def _quiet(enabled: bool):
    """rsl-rl prints a report block per iteration; swallow it unless verbose."""
    if not enabled:
        yield
        return
    with contextlib.redirect_stdout(io.StringIO()):
        yield


class PolicyTrainer:
    """PPO training of the actor-critic of ``ppo`` on ``env`` (an ``rsl_rl.env.VecEnv``).

    log_dir: where checkpoints go (None: no writer, no checkpoints). logger: rsl-rl writer config
    (``{"class_name": ..., **kwargs}``), e.g. the MLflow writer of ``tasks/``.
    """

    def __init__(self, env: Any, ppo: PPOConfig, train: TrainConfig, log_dir: str | None = None,
                 logger: dict[str, Any] | None = None, verbose: bool = False):
        from rsl_rl.runners import OnPolicyRunner

        self.env, self.ppo, self.train = env, ppo, train
        self.plan = minibatch_plan(env.num_envs, train.num_steps_per_env, ppo.batch_size, ppo.batch_reading)
        self.cfg = train_cfg(ppo, train.model_copy(update={"num_envs": env.num_envs}), logger)
        self.quiet = not verbose
        if train.torch_threads:
            torch.set_num_threads(train.torch_threads)
        torch.manual_seed(train.seed)
        if log_dir is not None:
            os.makedirs(log_dir, exist_ok=True)
        with _quiet(self.quiet):
            self.runner = OnPolicyRunner(env, self.cfg, log_dir=log_dir, device=train.device)
        use_fused_adam(self.runner.alg.optimizer, train.fused_adam)
        self.update_threads = train.effective_update_threads
        self.split = split_update(self.runner.alg, train.split_update)
        self.log_dir = log_dir
        self.iteration = 0  # completed iterations
        self.env_steps = 0
        self._writer_ready = False
        self._returns: deque[float] = deque(maxlen=100)
        self._lengths: deque[float] = deque(maxlen=100)
        n = env.num_envs
        self._ep_return = torch.zeros(n, device=train.device)
        self._ep_length = torch.zeros(n, device=train.device)

    @property
    def policy(self):
        """The actor (an rsl-rl ``MLPModel``; ``policy(obs)`` gives the deterministic action)."""
        return self.runner.alg.get_policy()

    @property
    def learning_rate(self) -> float:
        return float(self.runner.alg.learning_rate)

    def save(self, path: str) -> str:
        """Write a checkpoint atomically (and upload it through the writer, if any).

        The same dict as ``OnPolicyRunner.save`` (``PPO.save()``'s state dicts, ``iter``, ``infos``),
        all plain data, so :meth:`load` reads it back with ``weights_only=True``.
        """
        from tiangou.paths import atomic_write

        self._ensure_writer()
        runner = self.runner
        runner.current_learning_iteration = self.iteration
        saved = runner.alg.save()
        saved["iter"] = runner.current_learning_iteration
        # the actor's sizes, so evaluation and export rebuild any architecture without the env
        saved["infos"] = {"env_steps": int(self.env_steps), "iterations": int(self.iteration),
                          "obs_dim": int(self.env.num_obs), "num_actions": int(self.env.num_actions)}
        # through an open file, so the zip's folder is torch's fixed "archive" and not the temp file's
        # unique name: the same state gives the same bytes (and the same SHA-256 in the pick's cache key)
        with atomic_write(path) as tmp, open(tmp, "wb") as f:
            torch.save(saved, f)
        with _quiet(self.quiet):
            runner.logger.save_model(path, runner.current_learning_iteration)  # the upload, as runner.save does
        return path

    def load(self, path: str | Path) -> None:
        """Resume from a checkpoint: weights and normalisers, optimizer (and its learning rate), counters.

        Read with ``weights_only=True``; a checkpoint holding pickled objects is refused with
        :class:`~tiangou.errors.UnsafeCheckpoint`, one of another architecture with :class:`DataError`.
        """
        loaded = read_checkpoint(path, RESUME_KEYS, map_location=self.train.device)
        # what OnPolicyRunner.load does after its torch.load: every model and state, strictly
        try:
            if self.runner.alg.load(loaded, None, True):
                self.runner.current_learning_iteration = loaded["iter"]
        except (RuntimeError, KeyError, ValueError) as exc:  # state dicts of another network
            raise DataError(f"{path}: does not fit this run's networks or optimizer "
                            f"(other ppo sizes or activation?): {str(exc).splitlines()[0]}") from None
        use_fused_adam(self.runner.alg.optimizer, self.train.fused_adam)  # the file's groups carry its own flag
        infos = loaded.get("infos") or {}
        self.iteration = int(self.runner.current_learning_iteration)
        self.env_steps = int(infos.get("env_steps", self.iteration * self.plan.rollout))
        self.runner.logger.tot_timesteps = self.env_steps

    def _payload_curriculum(self) -> None:
        """Open the env's payload range as far as ``randomization.payload_from_env_steps``/``_ramp_`` say by now.

        From the env-step count, so a resumed run takes up the curriculum where its checkpoint left it.
        """
        dr = getattr(getattr(self.env, "cfg", None), "randomization", None)
        if dr is None or not dr.payload_curriculum:
            return
        fraction = dr.payload_fraction(self.env_steps)
        if fraction != self.env.payload_fraction:
            self.env.set_payload_fraction(fraction)

    def learn(self, iterations: int, on_iteration: Callable[[IterationStats], None] | None = None,
              deadline: float | None = None) -> list[IterationStats]:
        """Run ``iterations`` PPO iterations (rollout of ``num_steps_per_env`` steps, then an update).

        ``deadline``: a :func:`time.perf_counter` time; no iteration starts after it (the one under way
        finishes), so a wall-clock budget ends the loop before ``iterations`` (at least one runs).
        """
        runner, alg, env = self.runner, self.runner.alg, self.env
        device = self.train.device
        self._ensure_writer()
        obs = env.get_observations().to(device)
        alg.train_mode()
        history = []
        start = self.iteration
        for it in range(start, start + iterations):
            self._payload_curriculum()
            t0 = time.perf_counter()
            reward_sum, finished = 0.0, 0
            with torch.inference_mode():
                for _ in range(self.train.num_steps_per_env):
                    actions = alg.act(obs) if self.split is None else self.split.act(obs)
                    check_tensor("actions", actions, it)
                    obs, rewards, dones, extras = env.step(actions.to(env.device))
                    check_observations(obs, it)
                    check_tensor("rewards", rewards, it)
                    obs, rewards, dones = obs.to(device), rewards.to(device), dones.to(device)
                    alg.process_env_step(obs, rewards, dones, extras)
                    runner.logger.process_env_step(rewards, dones, extras, None)
                    reward_sum += float(rewards.sum())
                    finished += self._book_episodes(rewards, dones)
                collect_s = time.perf_counter() - t0
            t1 = time.perf_counter()
            # the workers' simulators (train.workers > 1) idle during the update: it may take their cores
            with torch_threads(self.update_threads):
                with torch.inference_mode():
                    alg.compute_returns(obs)
                losses = alg.update() if self.split is None else self.split.update()
            check_losses(losses, it)
            learn_s = time.perf_counter() - t1
            self.iteration = it + 1
            self.env_steps += self.plan.rollout
            runner.current_learning_iteration = it
            std = alg.get_policy().output_std
            with _quiet(self.quiet):
                runner.logger.log(it=it, start_it=start, total_it=start + iterations, collect_time=collect_s,
                                  learn_time=learn_s, loss_dict=losses, learning_rate=alg.learning_rate,
                                  action_std=std, rnd_weight=None)
            stats = IterationStats(
                iteration=it, env_steps=self.env_steps,
                mean_return=sum(self._returns) / len(self._returns) if self._returns else None,
                mean_episode_length=sum(self._lengths) / len(self._lengths) if self._lengths else None,
                mean_step_reward=reward_sum / self.plan.rollout, episodes_finished=finished,
                losses={k: float(v) for k, v in losses.items()}, learning_rate=float(alg.learning_rate),
                action_std=float(std.detach().mean()), collect_s=collect_s, learn_s=learn_s, batch=self.plan.rollout)
            history.append(stats)
            if self.log_dir is not None and self.iteration % self.train.save_interval == 0:
                self.save(os.path.join(self.log_dir, f"model_{self.iteration}.pt"))
            if on_iteration is not None:
                on_iteration(stats)
            if deadline is not None and time.perf_counter() >= deadline:
                break
        return history

    def _ensure_writer(self) -> None:
        """rsl-rl opens its writer lazily (in ``learn``); checkpoints before that need it too."""
        if not self._writer_ready:
            with _quiet(self.quiet):
                self.runner.logger.init_logging_writer()
            self._writer_ready = True

    def _book_episodes(self, rewards: torch.Tensor, dones: torch.Tensor) -> int:
        self._ep_return += rewards.reshape(-1)
        self._ep_length += 1
        ended = dones.reshape(-1) > 0
        count = int(ended.sum())
        if count:
            self._returns.extend(self._ep_return[ended].tolist())
            self._lengths.extend(self._ep_length[ended].tolist())
            self._ep_return[ended] = 0
            self._ep_length[ended] = 0
        return count

    def close(self) -> None:
        """Write the final checkpoint (if logging), stop the writer and the split update's thread."""
        if self.split is not None:
            self.split.close()
        if self.log_dir is not None and self._writer_ready:
            self.save(os.path.join(self.log_dir, f"model_{self.iteration}.pt"))
            self.runner.logger.stop_logging_writer()
