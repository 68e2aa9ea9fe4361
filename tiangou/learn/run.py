"""One training run end to end in the library: env, trainer, optional resume, budget, checkpoints.

Kept free of MLflow and Prefect: the caller passes rsl-rl's writer config (``logger``) and a hook.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tiangou.errors import DataError
from tiangou.learn.config import PPOConfig, TrainConfig
from tiangou.learn.rsl_config import MiniBatchPlan
from tiangou.learn.setup import make_env
from tiangou.learn.trainer import IterationStats, PolicyTrainer
from tiangou.motion.clip import MotionClip

if TYPE_CHECKING:
    from tiangou.sim.config import EnvConfig


@dataclass
class TrainOutcome:
    """Where a run left its checkpoints and what it did."""

    checkpoint: str  #: final checkpoint
    initial_checkpoint: str | None  #: the untrained policy (None when resumed)
    iterations: int  #: completed iterations, resumed ones included
    env_steps: int
    seconds: float  #: wall time of this call [s]
    plan: MiniBatchPlan
    learning_rate: float  #: at the end (moves only under the adaptive schedule)
    history: list[IterationStats] = field(default_factory=list)
    actor_parameters: int = 0  #: trainable parameters of the actor (its std included)
    critic_parameters: int = 0
    learn_seconds: float = 0.0  #: wall time of the PPO loop alone (rollouts, updates, its checkpoints) [s]
    wall_budget_s: float | None = None  #: the wall-clock budget that ended the loop (None: the env-step budget)

    def curve(self) -> list[dict[str, Any]]:
        """The learning curve: one row per iteration of this call (wall times of its rollout and update [s])."""
        return [{"iteration": s.iteration, "env_steps": s.env_steps, "mean_return": s.mean_return,
                 "mean_episode_length": s.mean_episode_length, "mean_step_reward": s.mean_step_reward,
                 "learning_rate": s.learning_rate, "collect_s": s.collect_s, "learn_s": s.learn_s,
                 **{f"loss_{k}": v for k, v in s.losses.items()}}
                for s in self.history]

    def summary(self) -> dict[str, Any]:
        return {"checkpoint": self.checkpoint, "initial_checkpoint": self.initial_checkpoint,
                "iterations": self.iterations, "env_steps": self.env_steps, "seconds": self.seconds,
                "learning_rate": self.learning_rate, "minibatch_plan": asdict(self.plan),
                "actor_parameters": self.actor_parameters, "critic_parameters": self.critic_parameters,
                "learn_seconds": self.learn_seconds, "wall_budget_s": self.wall_budget_s}


#: the iteration count of a wall-clock budget: the deadline ends the loop, never this
UNBOUNDED_ITERATIONS = 10**12


def train_policy(ppo: PPOConfig, train: TrainConfig, env_cfg: EnvConfig, clips: list[MotionClip], log_dir: str,
                 logger: dict[str, Any] | None = None, resume_from: str | Path | None = None,
                 on_iteration: Callable[[IterationStats], None] | None = None,
                 verbose: bool = False, wall_budget_s: float | None = None) -> TrainOutcome:
    """Train until ``train.total_env_steps`` (counting steps done before a resume), checkpoint, return.

    ``wall_budget_s``: train for this many wall-clock seconds instead (the PPO loop's time; the iteration
    under way when it runs out finishes, at least one runs), whatever ``train.total_env_steps`` says.

    Writes ``model_0.pt`` (the untrained policy, for the before/after evaluation) unless resuming,
    a checkpoint every ``train.save_interval`` iterations and ``model_<iterations>.pt`` at the end.
    Raises :class:`~tiangou.errors.TrainingDiverged` on NaN/inf.
    """
    if resume_from and not Path(resume_from).is_file():
        raise DataError(f"--resume {resume_from}: no such checkpoint file (a model_<iteration>.pt that training wrote)")
    start = time.perf_counter()
    env = make_env(env_cfg, clips, train.num_envs, train.seed, train.workers, train.device, ppo.history)
    try:
        trainer = PolicyTrainer(env, ppo, train, log_dir=log_dir, logger=logger, verbose=verbose)
        initial = None
        if resume_from:
            trainer.load(resume_from)
        else:
            initial = trainer.save(os.path.join(log_dir, "model_0.pt"))
        loop_start = time.perf_counter()
        if wall_budget_s is None:
            history = trainer.learn(max(0, train.iterations - trainer.iteration), on_iteration)
        else:
            history = trainer.learn(UNBOUNDED_ITERATIONS, on_iteration, deadline=loop_start + wall_budget_s)
        learn_seconds = time.perf_counter() - loop_start
        trainer.close()
        final = os.path.join(log_dir, f"model_{trainer.iteration}.pt")
        alg = trainer.runner.alg
        return TrainOutcome(final, initial, trainer.iteration, trainer.env_steps, time.perf_counter() - start,
                            trainer.plan, trainer.learning_rate, history,
                            sum(p.numel() for p in alg.actor.parameters()), sum(p.numel() for p in alg.critic.parameters()),
                            learn_seconds, wall_budget_s)
    finally:
        close = getattr(env, "close", None)
        if close is not None:
            close()

