"""The train stage's tasks: train, evaluate, export (+ register), and the BO trial objective.

Each task opens its own MLflow run (a child of ``_parent_run_id``) and calls one library function
of :mod:`tiangou.learn`. A diverged run (NaN/inf) ends its run FAILED with the reason in the
``error`` tag; :func:`train_and_evaluate` turns that into ``status: "failed"`` instead of raising,
so a hyperparameter search records a failed trial and goes on.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from prefect import task

from tasks.stage_store import stage_task
from tasks.tracking import TrackedRun, tracked_run
from tiangou.config import section_of
from tiangou.errors import TrainingDiverged
from tiangou.learn import PPOConfig, TrainConfig
from tiangou.paths import state_dir
from tiangou.sim.config import EnvConfig

#: rsl-rl's logger class (:class:`tasks.mlflow_writer.MlflowLogWriter`), by name: rsl-rl imports it when it
#: trains, so reading a cached training (or deploying) imports neither rsl-rl nor torch
WRITER = "tasks.mlflow_writer:MlflowLogWriter"


def _configs(ppo: PPOConfig | dict, train: TrainConfig | dict, env: EnvConfig | dict
             ) -> tuple[PPOConfig, TrainConfig, EnvConfig]:
    """The three sections as models (a model passes through; plain data, a BO trial's, is validated)."""
    return section_of(PPOConfig, ppo), section_of(TrainConfig, train), section_of(EnvConfig, env)


def _run_training(run: TrackedRun, ppo: PPOConfig | dict, train: TrainConfig | dict, env: EnvConfig | dict, clip_paths: Sequence[str | Path],
                  resume_from: str | Path | None, progress: Callable | None, wall_budget_s: float | None = None
                  ) -> dict[str, Any]:
    import tasks.mlflow_writer  # noqa: F401 - the writer rsl-rl loads by WRITER (and in this stage's cache key)
    from tiangou.learn import reference_clips, train_policy

    p, t, e = _configs(ppo, train, env)
    log_dir = str(state_dir() / "train" / run.run_id)
    clips = reference_clips(clip_paths, e.robot)
    run.set_tags({"stage": "train", "minibatch.requested": p.batch_size, "minibatch.reading": p.batch_reading})
    outcome = train_policy(p, t, e, clips, log_dir, logger={"class_name": WRITER, "run_id": run.run_id},
                           resume_from=resume_from, on_iteration=progress, wall_budget_s=wall_budget_s)
    curve = outcome.curve()
    run.log_dict(curve, "learning_curve.json")
    summary = outcome.summary()
    run.log_dict(summary, "train_summary.json")
    run.log_metrics({"env_steps": outcome.env_steps, "train_seconds": outcome.seconds,
                     "learn_seconds": outcome.learn_seconds,
                     "minibatch.size": outcome.plan.mini_batch_size, "minibatch.unused": outcome.plan.unused,
                     "minibatch.count": outcome.plan.num_mini_batches}, step=outcome.iterations)
    return {**summary, "curve": curve, "mlflow_run_id": run.run_id, "log_dir": log_dir}


@stage_task("train-policy")
def train_task(ppo: PPOConfig, train: TrainConfig, env: EnvConfig, clip_paths: list[Path], resume_from: Path | None = None,
               _experiment: str = "tiangou-train", _parent_run_id: str | None = None,
               _progress: Callable | None = None) -> dict[str, Any]:
    """Train a policy; returns checkpoints, the learning curve and the MLflow run id. Raises on NaN."""
    config = {"ppo": ppo, "train": train, "env": env, "clips": clip_paths, "resume_from": resume_from}
    with tracked_run(_experiment, "train", config=config, parent_run_id=_parent_run_id) as run:
        return _run_training(run, ppo, train, env, clip_paths, resume_from, _progress)


def _run_evaluation(run: TrackedRun, checkpoint: str | Path, ppo: PPOConfig | dict, train: TrainConfig | dict,
                    env: EnvConfig | dict,
                    clip_paths: Sequence[str | Path],
                    prefix: str = "eval") -> dict[str, Any]:
    from tiangou.learn import evaluate_checkpoint, reference_clips

    p, t, e = _configs(ppo, train, env)
    result = evaluate_checkpoint(checkpoint, p, t, e, reference_clips(clip_paths, e.robot))
    metrics = result.metrics()
    run.log_metrics({f"{prefix}.{k}": v for k, v in metrics.items()})
    run.log_dict(result.to_dict(), f"{prefix}.json")
    return metrics


@stage_task("evaluate-policy")
def evaluate_task(checkpoint: Path, ppo: PPOConfig, train: TrainConfig, env: EnvConfig, clip_paths: list[Path], label: str = "trained",
                  _experiment: str = "tiangou-train", _parent_run_id: str | None = None) -> dict[str, Any]:
    """Average return over M deterministic episodes and the tracking errors of a checkpoint."""
    with tracked_run(_experiment, f"evaluate:{label}", parent_run_id=_parent_run_id,
                     tags={"stage": "evaluate", "checkpoint": checkpoint}) as run:
        metrics = _run_evaluation(run, checkpoint, ppo, train, env, clip_paths)
        return {**metrics, "mlflow_run_id": run.run_id}


@stage_task("export-policy", store_bound=True)
def export_task(checkpoint: Path, ppo: PPOConfig, train: TrainConfig, env: EnvConfig, clip_paths: list[Path],
                _experiment: str = "tiangou-train", _parent_run_id: str | None = None) -> dict[str, Any]:
    """TorchScript + ONNX (normaliser inside), checked in onnxruntime; MLflow model, registered with an alias."""
    from tasks.policy_registry import log_and_register
    from tiangou.deploy.bundle import bundle_checkpoint

    p, t, e = _configs(ppo, train, env)
    with tracked_run(_experiment, "export", parent_run_id=_parent_run_id,
                     tags={"stage": "export", "checkpoint": checkpoint}) as run:
        out_dir = state_dir() / "exports" / run.run_id
        # what a robot needs beside the weights: the reference clips and the observation/action layout
        result, bundle = bundle_checkpoint(checkpoint, p, e, clip_paths, out_dir)
        run.log_artifact(out_dir, "policy_files")
        run.log_metrics({"export.max_abs_diff_onnx": result.max_abs_diff_onnx,
                         "export.max_abs_diff_torchscript": result.max_abs_diff_torchscript,
                         "export.bundle_bytes": bundle["size"]})
        registered = log_and_register(run.run_id, result, t.register_name, t.register_alias,
                                      extra_files=[bundle["path"]], tags={"bundle_sha256": bundle["sha256"]})
        return {**result.to_dict(), **registered, "bundle": bundle["path"], "bundle_sha256": bundle["sha256"],
                "mlflow_run_id": run.run_id}


def train_and_evaluate(ppo: PPOConfig | dict, train: TrainConfig | dict, env: EnvConfig | dict, clip_paths: list[str], _experiment: str,
                       _parent_run_id: str | None = None, wall_budget_s: float | None = None,
                       untrained: bool = False) -> dict[str, Any]:
    """The BO trial objective: train, then evaluate, in one MLflow run; never raises on divergence.

    Returns ``{"average_return": float | None, "status": "ok" | "failed", "reason": str | None,
    "mlflow_run_id": str, "checkpoint": str | None, "env_steps": int, "learn_seconds": float, "metrics": dict}``,
    and ``"untrained_return"`` (the untrained policy, ``model_0.pt``, evaluated the same way) when
    ``untrained``. ``wall_budget_s``: train for that many wall-clock seconds instead of ``train.total_env_steps``.
    A NaN/inf run (:class:`TrainingDiverged`) gives ``status: "failed"`` and its MLflow run ends FAILED with
    the reason in the ``error`` tag; any other exception propagates (a bug, not a bad trial).
    """
    config = {"ppo": ppo, "train": train, "env": env, "clips": clip_paths}
    holder: dict[str, str] = {}
    extra: dict[str, Any] = {}
    try:
        with tracked_run(_experiment, "trial", config=config, parent_run_id=_parent_run_id,
                         tags={"stage": "trial", **({"wall_budget_s": wall_budget_s} if wall_budget_s else {})}) as run:
            holder["run_id"] = run.run_id
            trained = _run_training(run, ppo, train, env, clip_paths, None, None, wall_budget_s)
            metrics = _run_evaluation(run, trained["checkpoint"], ppo, train, env, clip_paths)
            run.log_metrics({"average_return": metrics["average_return"]})
            if untrained:
                before = _run_evaluation(run, trained["initial_checkpoint"], ppo, train, env, clip_paths,
                                         prefix="untrained")
                extra["untrained_return"] = before["average_return"]
                run.log_metrics({"untrained_return": before["average_return"]})
    except TrainingDiverged as exc:
        return {"average_return": None, "status": "failed", "reason": str(exc), "mlflow_run_id": holder.get("run_id"),
                "checkpoint": None, "env_steps": 0, "learn_seconds": 0.0, "metrics": {}}
    return {"average_return": metrics["average_return"], "status": "ok", "reason": None, "mlflow_run_id": run.run_id,
            "checkpoint": trained["checkpoint"], "env_steps": trained["env_steps"],
            "learn_seconds": trained["learn_seconds"], "metrics": metrics, **extra}


train_and_evaluate_task = task(name="train-and-evaluate")(train_and_evaluate)
