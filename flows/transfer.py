"""Flow ``transfer``: the end-to-end pipeline, on the stages that have landed.

robots → (source → retarget → ablation → BO → retrain → evaluate → register → deploy, as they land).
Each stage is a cached task with its own child run under this flow's parent run.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from prefect import flow

from flows.robots import robots_stage
from tasks.tracking import flow_experiment, tracked_run
from tiangou.config import load_config


@flow(name="transfer", log_prints=False)
def transfer_flow(preset: str | None = "quick", overrides: Sequence[str] = ()) -> dict[str, Any]:
    """Run every landed stage in order; returns a summary (stage rows and the parent run id)."""
    cfg = load_config(preset, overrides)
    experiment = flow_experiment("transfer", cfg.run.experiment_prefix)
    rows: list[dict[str, Any]] = []
    with tracked_run(experiment, f"transfer:{preset or 'default'}", config=cfg.to_dict(["run", "robots"])) as parent:
        start = time.perf_counter()
        cards = robots_stage(cfg, experiment, parent.run_id)
        rows.append({"stage": "robots", "seconds": time.perf_counter() - start,
                     "metrics": {c["name"]: f"{c['mass_kg']:.1f} kg, ratio {c['body_leg_ratio']:.2f}" for c in cards}})
        parent.log_dict(rows, "summary.json")
    return {"parent_run_id": parent.run_id, "experiment": experiment, "stages": rows}
