"""The BO trial task: evaluate one configuration with a named objective, as a nested MLflow run.

Objectives (``bo.objective``):

- ``train``: PPO training for the trial's short budget, then the deterministic evaluation
  (``tasks.train.train_and_evaluate``, imported lazily); the value is the average return. The
  trial config's keys map onto the PPO config fields by :data:`PPO_FIELDS`. ``bo.cost`` (in the
  settings as ``cost`` when it is not ``none``) changes the budget or the value: ``wall_budget``
  trains for ``wall_budget_s`` wall-clock seconds instead of an env-step count; ``per_second``
  makes the value (average return − the untrained policy's) / the training's wall seconds.
  ``bo.clip_reduce: min`` (in the settings as ``clip_reduce``) makes the value the lowest of the clips'
  average returns instead of the average over all episodes.
- ``synthetic``: a known function of the grid (:mod:`tiangou.bo.synthetic`) — for the flow's tests
  and the benchmarks only; it says nothing about PPO.

Only a verdict on the configuration is a failed trial (``status: "failed"``, the study records it
and goes on): a non-finite value (a diverged run, the synthetic objective's NaN corner) or a
:class:`~tiangou.errors.TrialFailed` (e.g. :class:`~tiangou.errors.TrainingDiverged`) raised by
the objective. Any other exception is a bug or a bad setup, the same for every trial: the task
re-raises it (with the trial's traceback attached as :data:`TRACEBACK_ATTR`, since a traceback
does not always survive the trip back from a Dask worker), and the flow records it and stops the
study (``flows.bo.run_trials``) instead of filling it with failed trials.
"""

from __future__ import annotations

import time
import traceback
from typing import Any

import numpy as np
from prefect import task

from tasks.tracking import TrackedRun, tracked_run
from tiangou.bo.space import PPO_FIELDS  # search-space key -> ppo field
from tiangou.errors import ConfigError, TrialFailed

#: objectives ``bo.objective`` may name
OBJECTIVES = ("train", "synthetic")
#: attribute of an exception raised by a trial: the traceback formatted where it was raised (a str)
TRACEBACK_ATTR = "tiangou_trial_traceback"


def ppo_overrides(config: dict[str, Any], source: str = "the search space") -> dict[str, Any]:
    """A trial config as PPO config fields (unknown keys are a :class:`ConfigError`, not silently dropped).

    source: where the keys come from (the search-space file), for the message.
    """
    unknown = set(config) - set(PPO_FIELDS)
    if unknown:
        raise ConfigError(f"{source}: factor field(s) {', '.join(sorted(unknown))} set no PPO config field "
                          f"(known: {', '.join(PPO_FIELDS)}); rename them or set the factor's `fields:`")
    return {PPO_FIELDS[k]: v for k, v in config.items()}


def check_objective(objective: str) -> None:
    """:class:`ConfigError` unless ``objective`` is one of :data:`OBJECTIVES`."""
    if objective not in OBJECTIVES:
        raise ConfigError(f"bo.objective: unknown objective {objective!r} (known: {', '.join(OBJECTIVES)})")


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
    cost = settings.get("cost") or {"mode": "none"}  # absent: the default, as in studies made before bo.cost
    out = train_and_evaluate(ppo, settings["train"], settings["env"], list(settings["clips"]), experiment,
                             parent_run_id, wall_budget_s=cost.get("wall_budget_s") if cost["mode"] == "wall_budget"
                             else None, untrained=cost["mode"] == "per_second")
    run = TrackedRun(out["mlflow_run_id"]) if out.get("mlflow_run_id") else None
    if run is not None:
        run.set_tags({"mlflow.runName": f"trial-{trial:03d}", "bo.trial": trial, "stage": "bo-trial",
                      "bo.cost": cost["mode"]})
        run.log_params({f"trial.{k}": v for k, v in config.items()})
    if out["status"] != "ok":
        return {"value": float("nan"), "error": out.get("reason") or "failed", "mlflow_run_id": out.get("mlflow_run_id")}
    value = float(out["average_return"])
    reduce = settings.get("clip_reduce", "mean")  # absent: the default, as in studies made before bo.clip_reduce
    if reduce == "min":
        value = worst_clip_return(out["metrics"])
    if cost["mode"] == "per_second":
        value = (value - float(out["untrained_return"])) / max(float(out["learn_seconds"]), 1e-9)
    if run is not None and (cost["mode"] != "none" or reduce != "mean"):
        run.log_metrics({"objective_value": value})
        run.set_tags({"bo.clip_reduce": reduce})
    return {"value": value, "average_return": float(out["average_return"]), "mlflow_run_id": out["mlflow_run_id"],
            "env_steps": out.get("env_steps"), "learn_seconds": out.get("learn_seconds"),
            "checkpoint": out.get("checkpoint"),
            **({"untrained_return": out["untrained_return"]} if "untrained_return" in out else {})}


def worst_clip_return(metrics: dict[str, Any]) -> float:
    """The lowest per-clip average return of an evaluation's metrics (``clip.<name>.return``): ``bo.clip_reduce: min``.

    With one clip it is that clip's return; an evaluation without per-clip figures is a :class:`ConfigError`.
    """
    from tiangou.learn.clip_metrics import per_clip_from_metrics

    returns = [f["return"] for f in per_clip_from_metrics(metrics).values() if "return" in f]
    if not returns:
        raise ConfigError("bo.clip_reduce=min: the trial's evaluation has no per-clip returns (clip.<name>.return)")
    return float(min(returns))


@task(name="bo-trial")
def bo_trial(trial: int, config: dict[str, Any], objective: str, settings: dict[str, Any],
             _experiment: str, _parent_run_id: str | None = None) -> dict[str, Any]:
    """Evaluate ``config``; returns ``{"trial", "status": "ok"|"failed", "value", "error", "seconds", ...}``.

    ``status: "failed"`` for a non-finite value or a :class:`TrialFailed`; anything else raised by
    the objective propagates (module docstring), as does a :class:`ConfigError` for an unknown
    ``objective``. ``seconds``: wall time of the trial [s].
    """
    t0 = time.perf_counter()
    check_objective(objective)
    try:
        if objective == "train":
            out = _train(trial, config, settings, _experiment, _parent_run_id)
        else:
            with tracked_run(_experiment, f"trial-{trial:03d}", config=config, parent_run_id=_parent_run_id,
                             tags={"stage": "bo-trial", "bo.trial": trial, "objective": "synthetic"}) as run:
                out = _synthetic(trial, config, settings, run)
                if np.isfinite(out["value"]):
                    run.log_metrics({"average_return": out["value"], "true_value": out["true_value"]})
                else:
                    run.set_tags({"error": "synthetic divergence (NaN)"})
    except TrialFailed as exc:  # the objective's verdict on this configuration: a failed trial
        out = {"value": float("nan"), "error": f"{type(exc).__name__}: {exc}"}
    except Exception as exc:  # a bug or a bad setup: stop the study (flows.bo.run_trials records it)
        try:
            setattr(exc, TRACEBACK_ATTR, f"bo trial {trial} {config}:\n{traceback.format_exc()}")
        except AttributeError:  # an exception type without a __dict__: its own traceback has to do
            pass
        raise
    value = out.get("value")
    finite = float(value) if value is not None and np.isfinite(value) else None
    ok = finite is not None
    return {**out, "trial": trial, "status": "ok" if ok else "failed", "value": finite,
            "error": out.get("error", "" if ok else "non-finite return"), "seconds": time.perf_counter() - t0}
