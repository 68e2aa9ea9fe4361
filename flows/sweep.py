"""Flow ``sweep``: CAR parameters over grids (conf/sweep.yaml), one comparison table.

source (the same cached Go1 MPC clip as the ablation) → a cached ``retarget-cell`` per (grid
point, gait) → the table (parquet, CSV) logged on the parent run. Served on a schedule with
``tiangou serve sweep --cron "0 3 * * *"`` (needs a real Prefect server).

Runs: the flow's parent run → the source stage's run and the ``retarget`` stage's run → one run
per cell under the latter; the table of changes against the baseline is the parent's description.
"""

from __future__ import annotations

from typing import Any

from prefect import flow

from flows.ablation import source_stage
from flows.sections import run_of
from tasks.retarget import retarget_cell, robot_files
from tasks.tracking import flow_experiment, markdown_table, stage_run, tracked_run
from tiangou.config import load_config
from tiangou.paths import atomic_write, state_dir
from tiangou.retarget.config import RetargetConfig
from tiangou.sweep import grid_points, sweep_table


@flow(name="sweep", log_prints=False, validate_parameters=False)
def sweep_flow(preset: str | None = "quick", overrides: list[str] | None = None) -> dict[str, Any]:
    """Retarget every gait at every grid point; returns the table's path and the parent run id."""
    cfg = load_config(preset, list(overrides or []))
    sw = cfg.sweep
    experiment = flow_experiment("sweep", run_of(cfg).experiment_prefix)
    base = cfg.retarget.model_dump(mode="json")
    robots = robot_files(cfg.retarget) or None  # source and target are not swept: their files, once
    cfg.retarget.components_of(sw.variant)  # unknown variant -> ConfigError before anything runs
    with tracked_run(experiment, "sweep", config=cfg.to_dict(["run", "retarget", "sweep"])) as parent:
        source = source_stage(cfg, list(sw.gaits), experiment, parent.run_id)
        rows = []
        with stage_run(experiment, "retarget", parent.run_id) as stage:
            for param, value in grid_points(sw):
                rc = cfg.retarget if value is None else RetargetConfig.model_validate({**base, param: value})
                for gait in sw.gaits:
                    cell = retarget_cell(source, gait, sw.variant, rc, experiment, stage.run_id, robots=robots)
                    rows.append({"parameter": param, "value": value, **{
                        k: v for k, v in cell.items() if k not in ("checks", "clip", "mlflow_run_id", "variant")}})
            stage.set_tags({"cells": len(rows)})
        table = sweep_table(rows)
        out = state_dir() / "sweep" / parent.run_id
        out.mkdir(parents=True, exist_ok=True)
        with atomic_write(out / "sweep.parquet") as tmp:  # whole or not at all: read by the UI and reports
            table.to_parquet(tmp, index=False)
        with atomic_write(out / "sweep.csv") as tmp:
            table.to_csv(tmp, index=False, float_format="%.6g")
        parent.log_artifact(out / "sweep.csv", "sweep")
        parent.log_artifact(out / "sweep.parquet", "sweep")
        parent.log_metrics({"cells": float(len(rows))})
        pct = [c for c in table.columns if c.endswith("_vs_baseline_pct")]
        parent.set_description(f"### Sweep ({sw.variant}, {len(rows)} cells)\n\nChange of each metric in % against "
                               "the baseline. Table: `sweep/sweep.csv`.\n\n"
                               + markdown_table(table.to_dict("records"), ["parameter", "value", "gait", *pct]))
    return {"table": str(out / "sweep.csv"), "rows": len(rows), "parent_run_id": parent.run_id,
            "stage_run_id": stage.run_id, "experiment": experiment}
