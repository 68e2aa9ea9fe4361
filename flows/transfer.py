"""Flow ``transfer``: the end-to-end pipeline, on the stages that have landed.

robots → (source → retarget → ablation → BO → retrain → evaluate → register → deploy, as they land).
Each stage is a cached task with its own child run under this flow's parent run. ``refresh``
names stages to rerun regardless of the cache; ``only`` runs one stage, reading every upstream
stage from the cache (it fails, naming the stage, where an upstream result is not stored).
"""

from __future__ import annotations

from typing import Any

from prefect import flow

from flows.stage_runner import StageOutcome, record_cached, run_stage
from tasks.robots import robot_card
from tasks.tracking import flow_experiment, tracked_run
from tiangou.config import Config, load_config
from tiangou.errors import ConfigError
from tiangou.robots.spec import robot_yaml

#: stage names in pipeline order (the deploy stage joins at the end)
STAGES: tuple[str, ...] = ("robots",)


def _robots(cfg: Config, ctx: dict[str, Any], mode: dict[str, bool]) -> StageOutcome:
    outcomes = [run_stage("robots", robot_card, robot_yaml=str(robot_yaml(n)), _experiment=ctx["experiment"],
                          _parent_run_id=ctx["parent_run_id"], **mode) for n in cfg.robots.cards]
    cards = [o.result for o in outcomes]
    out = StageOutcome("robots", cards, all(o.cached for o in outcomes), sum(o.seconds for o in outcomes))
    out.metrics = {c["name"]: f"{c['mass_kg']:.1f} kg, ratio {c['body_leg_ratio']:.2f}" for c in cards}
    return out


def _run_ids(result: Any) -> list[str]:
    """MLflow run ids a stage's result names (``mlflow_run_id`` keys, in dicts or lists of dicts)."""
    items = result if isinstance(result, list) else [result]
    return [str(r["mlflow_run_id"]) for r in items if isinstance(r, dict) and r.get("mlflow_run_id")]


STAGE_FUNCS = {"robots": _robots}


@flow(name="transfer", log_prints=False)
def transfer_flow(preset: str | None = "quick", overrides: list[str] | None = None, refresh: list[str] | None = None,
                  only: str | None = None) -> dict[str, Any]:
    """Run the landed stages in order; returns a summary (stage rows and the parent run id)."""
    refresh = list(refresh or [])
    for name in [*refresh, *([only] if only else [])]:
        if name not in STAGES:
            raise ConfigError(f"unknown stage {name!r} (stages: {', '.join(STAGES)})")
    cfg = load_config(preset, overrides or [])
    experiment = flow_experiment("transfer", cfg.run.experiment_prefix)
    rows: list[dict[str, Any]] = []
    run_name = f"stage:{only}" if only else f"transfer:{preset or 'default'}"
    with tracked_run(experiment, run_name, config=cfg.to_dict()) as parent:
        ctx: dict[str, Any] = {"experiment": experiment, "parent_run_id": parent.run_id}
        stop = STAGES.index(only) if only else len(STAGES) - 1
        for i, name in enumerate(STAGES[: stop + 1]):
            upstream_of_only = only is not None and i < stop
            mode = {"refresh": name in refresh, "require_cached": upstream_of_only}
            outcome = STAGE_FUNCS[name](cfg, ctx, mode)
            if outcome.cached:
                record_cached(outcome, experiment, parent.run_id, _run_ids(outcome.result))
            ctx[name] = outcome.result
            rows.append({"stage": name, "cached": outcome.cached, "seconds": round(outcome.seconds, 3),
                         "metrics": outcome.metrics})
        parent.log_dict(rows, "summary.json")
        parent.set_tags({"stages.cached": ",".join(r["stage"] for r in rows if r["cached"]) or "-"})
    return {"parent_run_id": parent.run_id, "experiment": experiment, "stages": rows}
