"""The ``run`` section: settings shared by every flow run (seed, output naming)."""

from __future__ import annotations

from pydantic import Field

from tiangou.config import Section


class RunConfig(Section):
    """Settings shared by every stage of a flow run."""

    seed: int | None = Field(
        None, description="When set, the seed of every stage that has one (train.seed, bo.seed), unless that "
                          "section's own seed is given with --set; null: each section's seed as configured.")
    experiment_prefix: str = Field("tiangou", description="MLflow experiments are named '<prefix>-<flow>'.")
    log_artifacts: bool = Field(True, description="Log every artifact (clips, tables, plots, URDFs) to MLflow.")
