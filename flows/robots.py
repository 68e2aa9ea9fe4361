"""Flow ``robots``: model cards and URDFs of the configured robots, logged to MLflow."""

from __future__ import annotations

from typing import Any

from prefect import flow

from flows.sections import run_of
from tasks.dask_setup import make_task_runner
from tasks.robots import robot_card
from tasks.tracking import flow_experiment, tracked_run
from tiangou.config import load_config
from tiangou.robots.spec import robot_yaml


@flow(name="robots", log_prints=False)
def _robots_flow(preset: str | None = None, overrides: list[str] | None = None, refresh: bool = False) -> list[dict[str, Any]]:
    cfg = load_config(preset, overrides or [])
    experiment = flow_experiment("robots", run_of(cfg).experiment_prefix)
    task = robot_card.with_options(refresh_cache=True) if refresh else robot_card
    with tracked_run(experiment, "robots", config=cfg.to_dict(["run", "robots"])) as parent:
        futures = [task.submit(str(robot_yaml(name)), experiment, parent.run_id, cfg.robots.load_margin,
                               cfg.robots.payload_kg) for name in cfg.robots.cards]
        cards = [f.result() for f in futures]
        parent.log_dict(cards, "model_cards.json")
        for card in cards:
            parent.log_metrics({f"{card['name']}.mass_kg": card["mass_kg"],
                                f"{card['name']}.body_leg_ratio": card["body_leg_ratio"]})
    return cards


def robots_flow(preset: str | None = None, overrides: list[str] | None = None, refresh: bool = False, workers: int = 1,
                dask_address: str | None = None) -> list[dict[str, Any]]:
    """Build every configured robot, compute its model card and log cards and URDFs.

    ``workers > 1`` or ``dask_address`` runs the cards on Dask (see :mod:`tasks.dask_setup`).
    """
    runner = make_task_runner(workers, dask_address)
    f = _robots_flow.with_options(task_runner=runner) if runner is not None else _robots_flow
    return f(preset, list(overrides or []), refresh)
