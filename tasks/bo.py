"""The BO trial task: evaluate one configuration with a named objective, as a nested MLflow run.

Objectives (``bo.objective``):

- ``train``: PPO training for the trial's short budget, then the deterministic evaluation
  (``tasks.train.train_and_evaluate``, imported lazily); the value is the average return. The
  trial config's keys map onto the PPO config fields by :data:`PPO_FIELDS`.
- ``synthetic``: a known function of the grid (:mod:`tiangou.bo.synthetic`) — for the flow's tests
  and the benchmarks only; it says nothing about PPO.

A trial never raises: a diverged run (NaN) or any crash comes back ``status: "failed"`` with the
error, so the study records it and goes on.
"""

from __future__ import annotations

import time
import traceback
from typing import Any

import numpy as np
from prefect import task

from tasks.tracking import TrackedRun, tracked_run

#: search-space key -> PPO config (``tiangou.learn.PPOConfig``) field
PPO_FIELDS = {"activation": "activation", "actor_hidden": "actor_hidden_dims", "critic_hidden": "critic_hidden_dims",
              "learning_rate": "learning_rate", "clip": "clip_param", "epochs": "num_learning_epochs",
              "batch_size": "batch_size", "gamma": "gamma", "lam": "lam"}


def ppo_overrides(config: dict[str, Any]) -> dict[str, Any]:
    """A trial config as PPO config fields (unknown keys are an error, not silently dropped)."""
    unknown = set(config) - set(PPO_FIELDS)
    if unknown:
        raise KeyError(f"trial config keys without a PPO field: {sorted(unknown)}")
    return {PPO_FIELDS[k]: v for k, v in config.items()}


def _synthetic(trial: int, config: dict[str, Any], settings: dict[str, Any], run: TrackedRun) -> dict[str, Any]:
    from tiangou.bo import SearchSpace, SyntheticObjective

    s = settings["synthetic"]
    space = SearchSpace.from_dict(settings["space"])
    obj = SyntheticObjective(space, s["name"], s["seed"], s["noise_sd"], s["work_s"], s["divergence"])
    value = obj(config, np.random.default_rng([s["seed"], trial]))
    return {"value": value, "true_value": obj.true_value(space.index_of(config)), "mlflow_run_id": run.run_id}


def _train(trial: int, config: dict[str, Any], settings: dict[str, Any], experiment: str,
           parent_run_id: str | None) -> dict[str, Any]:
    from tasks.train import train_and_evaluate  # lazily: the synthetic objective needs no torch

    ppo = {**settings["ppo"], **ppo_overrides(config)}
    out = train_and_evaluate(ppo, settings["train"], settings["env"], list(settings["clips"]), experiment,
                             parent_run_id)
    if out.get("mlflow_run_id"):
        run = TrackedRun(out["mlflow_run_id"])
        run.set_tags({"mlflow.runName": f"trial-{trial:03d}", "bo.trial": trial, "stage": "bo-trial"})
        run.log_params({f"trial.{k}": v for k, v in config.items()})
    if out["status"] != "ok":
        return {"value": float("nan"), "error": out.get("reason") or "failed", "mlflow_run_id": out.get("mlflow_run_id")}
    return {"value": float(out["average_return"]), "mlflow_run_id": out["mlflow_run_id"],
            "env_steps": out.get("env_steps"), "checkpoint": out.get("checkpoint")}


@task(name="bo-trial")
def bo_trial(trial: int, config: dict[str, Any], objective: str, settings: dict[str, Any],
             _experiment: str, _parent_run_id: str | None = None) -> dict[str, Any]:
    """Evaluate ``config``; returns ``{"trial", "status": "ok"|"failed", "value", "error", "seconds", ...}``."""
    t0 = time.perf_counter()
    try:
        if objective == "train":
            out = _train(trial, config, settings, _experiment, _parent_run_id)
        elif objective == "synthetic":
            with tracked_run(_experiment, f"trial-{trial:03d}", config=config, parent_run_id=_parent_run_id,
                             tags={"stage": "bo-trial", "bo.trial": trial, "objective": "synthetic"}) as run:
                out = _synthetic(trial, config, settings, run)
                if np.isfinite(out["value"]):
                    run.log_metrics({"average_return": out["value"], "true_value": out["true_value"]})
                else:
                    run.set_tags({"error": "synthetic divergence (NaN)"})
        else:
            raise ValueError(f"unknown bo objective {objective!r} (known: train, synthetic)")
    except Exception as exc:  # a crash is a failed trial, not a failed study
        out = {"value": float("nan"), "error": f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}"}
    value = out.get("value")
    ok = value is not None and np.isfinite(value)
    return {**out, "trial": trial, "status": "ok" if ok else "failed", "value": float(value) if ok else None,
            "error": out.get("error", "" if ok else "non-finite return"), "seconds": time.perf_counter() - t0}
