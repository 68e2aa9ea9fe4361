"""Flow ``train``: train → evaluate (untrained and trained) → export + register, each a task.

The untrained policy (the checkpoint written before the first update) is evaluated with the same
deterministic episodes as the trained one, so the parent run carries ``return_ratio``, the
"did it learn" figure of the quick preset.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from prefect import flow

from flows.sections import run_of
from tasks.tracking import flow_experiment, tracked_run
from tasks.train import evaluate_task, export_task, train_task
from tiangou.config import load_config


@flow(name="train", log_prints=False, validate_parameters=False)
def train_flow(preset: str | None = None, overrides: Sequence[str] = (), clips: Sequence[str] = (),
               resume_from: str | None = None, export: bool = True,
               progress: Callable | None = None) -> dict[str, Any]:
    """Train a policy on ``clips`` (default: ``train.clips``, else the synthetic trot), evaluate, export."""
    cfg = load_config(preset, overrides)
    experiment = flow_experiment("train", run_of(cfg).experiment_prefix)
    ppo, train, env = cfg.ppo, cfg.train, cfg.env
    clip_paths = [str(c) for c in (clips or cfg.train.clips)]
    with tracked_run(experiment, f"train:{preset or 'default'}", config=cfg.to_dict(["run", "ppo", "train", "env"]),
                     tags={"clips": ",".join(clip_paths) or "synthetic-trot"}) as parent:
        common = {"_experiment": experiment, "_parent_run_id": parent.run_id}
        trained = train_task(ppo, train, env, clip_paths, resume_from, _progress=progress, **common)
        after = evaluate_task(trained["checkpoint"], ppo, train, env, clip_paths, "trained", **common)
        summary: dict[str, Any] = {"parent_run_id": parent.run_id, "experiment": experiment, "train": trained,
                                   "evaluation": after}
        if trained.get("initial_checkpoint"):
            before = evaluate_task(trained["initial_checkpoint"], ppo, train, env, clip_paths, "untrained", **common)
            summary["evaluation_untrained"] = before
            if before["average_return"] > 0:
                summary["return_ratio"] = after["average_return"] / before["average_return"]
        if export:
            summary["export"] = export_task(trained["checkpoint"], ppo, train, env, clip_paths, **common)
        parent.log_metrics({k: v for k, v in {
            "average_return": after["average_return"],
            "average_return_untrained": summary.get("evaluation_untrained", {}).get("average_return"),
            "return_ratio": summary.get("return_ratio"), "env_steps": trained["env_steps"],
            "train_seconds": trained["seconds"]}.items() if v is not None})
        parent.log_dict({k: v for k, v in summary.items() if k != "train"} | {"train": {
            k: v for k, v in trained.items() if k != "curve"}}, "summary.json")
    return summary
