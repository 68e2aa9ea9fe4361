"""PPO imitation training on rsl-rl: config mapping, training driver, evaluation, export.

Flat API::

    from tiangou.learn import PPOConfig, TrainConfig, train_policy, evaluate_checkpoint, export_checkpoint
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from tiangou.learn.config import PPOConfig, TrainConfig

if TYPE_CHECKING:  # also what tasks.caching's static import scan follows into the lazy names' modules
    from tiangou.learn.checkpoint import build_actor, load_actor
    from tiangou.learn.evaluate import EvalResult, evaluate_policy
    from tiangou.learn.export import ExportMismatch, ExportResult, export_policy
    from tiangou.learn.rsl_config import MiniBatchPlan, minibatch_plan, train_cfg
    from tiangou.learn.run import TrainOutcome, train_policy
    from tiangou.learn.setup import make_env, reference_clips
    from tiangou.learn.trainer import IterationStats, PolicyTrainer
    from tiangou.motion.clip import MotionClip
    from tiangou.sim.config import EnvConfig

#: name -> module: imported on first use, so reading a config or a cached result imports no torch
_LAZY = {
    "build_actor": "tiangou.learn.checkpoint", "load_actor": "tiangou.learn.checkpoint",
    "EvalResult": "tiangou.learn.evaluate", "evaluate_policy": "tiangou.learn.evaluate",
    "ExportMismatch": "tiangou.learn.export", "ExportResult": "tiangou.learn.export",
    "export_policy": "tiangou.learn.export", "MiniBatchPlan": "tiangou.learn.rsl_config",
    "minibatch_plan": "tiangou.learn.rsl_config", "train_cfg": "tiangou.learn.rsl_config",
    "TrainOutcome": "tiangou.learn.run", "train_policy": "tiangou.learn.run", "make_env": "tiangou.learn.setup",
    "reference_clips": "tiangou.learn.setup", "IterationStats": "tiangou.learn.trainer",
    "PolicyTrainer": "tiangou.learn.trainer", "EnvConfig": "tiangou.sim.config",
}


def __getattr__(name: str) -> Any:
    from tiangou.lazy import lazy_attribute

    return lazy_attribute("tiangou.learn", _LAZY, globals(), name)


def evaluate_checkpoint(checkpoint: str | Path, ppo: PPOConfig, train: TrainConfig, env_cfg: EnvConfig,
                        clips: list[MotionClip]) -> EvalResult:
    """``train.eval_episodes`` deterministic episodes of the checkpoint's actor (seed ``train.seed``)."""
    if train.torch_threads:
        import torch

        torch.set_num_threads(train.torch_threads)
    from tiangou.learn.checkpoint import load_actor
    from tiangou.learn.evaluate import evaluate_policy

    return evaluate_policy(load_actor(checkpoint, ppo), clips, env_cfg, train.eval_episodes, seed=train.seed,
                           max_steps=train.eval_max_steps)


def export_checkpoint(checkpoint: str | Path, ppo: PPOConfig, out_dir: str | Path, **kwargs: Any) -> ExportResult:
    """TorchScript + ONNX of the checkpoint's actor (normaliser inside), checked equal (see export)."""
    from tiangou.learn.checkpoint import load_actor
    from tiangou.learn.export import export_policy

    return export_policy(load_actor(checkpoint, ppo), out_dir, **kwargs)


__all__ = [
    "EnvConfig", "EvalResult", "ExportMismatch", "ExportResult", "IterationStats", "MiniBatchPlan", "PPOConfig",
    "PolicyTrainer", "TrainConfig", "TrainOutcome", "build_actor", "evaluate_checkpoint", "evaluate_policy",
    "export_checkpoint", "export_policy", "load_actor", "make_env", "minibatch_plan", "reference_clips",
    "train_cfg", "train_policy",
]
