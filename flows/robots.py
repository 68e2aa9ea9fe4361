"""Flow ``robots``: model cards and URDFs of the configured robots, logged to MLflow."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from prefect import flow

from tasks.robots import robot_card
from tasks.tracking import flow_experiment, tracked_run
from tiangou.config import load_config
from tiangou.robots.spec import robot_yaml


def robots_stage(cfg, experiment: str, parent_run_id: str | None) -> list[dict[str, Any]]:
    """Run the robot-card task for every robot in ``robots.cards`` (used by other flows too)."""
    return [robot_card(str(robot_yaml(name)), experiment, parent_run_id) for name in cfg.robots.cards]


@flow(name="robots", log_prints=False)
def robots_flow(preset: str | None = None, overrides: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Build every configured robot, compute its model card and log cards and URDFs."""
    cfg = load_config(preset, overrides)
    experiment = flow_experiment("robots", cfg.run.experiment_prefix)
    with tracked_run(experiment, "robots", config=cfg.to_dict(["run", "robots"])) as parent:
        cards = robots_stage(cfg, experiment, parent.run_id)
        parent.log_dict(cards, "model_cards.json")
        for card in cards:
            parent.log_metrics({f"{card['name']}.mass_kg": card["mass_kg"],
                                f"{card['name']}.body_leg_ratio": card["body_leg_ratio"]})
    return cards
