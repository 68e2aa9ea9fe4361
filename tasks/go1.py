"""The go1 stage: simulate the Go1 under convex MPC, write the log, log it and its figures to MLflow."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from prefect import task

from tasks.caching import stage_cache_key_fn
from tasks.tracking import tracked_run
from tiangou.go1 import simulate_go1
from tiangou.go1.config import GaitsConfig
from tiangou.go1.log_file import run_summary, write_go1_log
from tiangou.paths import state_dir


@task(name="go1-simulate", cache_key_fn=stage_cache_key_fn, persist_result=True)
def go1_simulate(gaits_cfg: dict[str, Any], gaits: list[str] | None, seconds: float | None, _experiment: str,
                 _parent_run_id: str | None = None) -> str:
    """Path of the simulated Go1 log (parquet) for the resolved ``gaits`` section."""
    cfg = GaitsConfig.model_validate(gaits_cfg)
    with tracked_run(_experiment, "go1-simulate", config={"gaits": gaits_cfg}, parent_run_id=_parent_run_id,
                     tags={"stage": "go1"}) as run:
        df = simulate_go1(gaits, seconds, cfg)
        from tasks.caching import stage_key

        path = state_dir() / "go1_logs" / f"{stage_key('go1-simulate', {'c': gaits_cfg, 'g': gaits, 's': seconds})}.parquet"
        write_go1_log(df, path)
        summary = run_summary(df)
        run.log_metrics({k: v for k, v in summary.items() if isinstance(v, int | float) and v is not None})
        run.log_dict(summary, "go1_summary.json")
        run.log_artifact(path, "go1_log")
        return str(Path(path))
