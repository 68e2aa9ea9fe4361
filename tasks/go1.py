"""The source stage: simulate the Go1 under convex MPC; log its raw log, its clip and its figures."""

from __future__ import annotations

from tasks.stage_store import stage_task
from tasks.tracking import tracked_run
from tiangou.config import section_of, stable_hash
from tiangou.go1.config import GaitsConfig
from tiangou.paths import state_dir


@stage_task("go1-source")
def go1_source(gaits: list[str], seconds: float, gaits_config: GaitsConfig, _experiment: str,
               _parent_run_id: str | None = None) -> str:
    """Simulate the Go1 under MPC through ``gaits`` (``seconds`` each); the clip's parquet path.

    The raw Go1 log (the documented schema) is kept beside the clip and logged with it.
    """
    # here, not at the top: a cache hit loads neither the simulator nor the MPC
    from tiangou.go1 import simulate_go1
    from tiangou.go1.log_file import run_summary, write_go1_log
    from tiangou.motion import log_to_clip

    gc = section_of(GaitsConfig, gaits_config)
    with tracked_run(_experiment, "source:go1-mpc", config={"gaits": gc}, parent_run_id=_parent_run_id,
                     tags={"stage": "source"}) as run:
        df = simulate_go1(list(gaits), seconds, gc)
        name = f"go1_mpc_{stable_hash([gaits, seconds, gc.model_dump(mode='json')])}"
        log_path = write_go1_log(df, state_dir() / "source" / f"{name}_log.parquet")
        clip = log_to_clip(df)
        path = clip.save(state_dir() / "source" / f"{name}.parquet")
        summary = run_summary(df)
        from tiangou.motion.source_check import source_stance_check
        from tiangou.robots import load_robot

        check = source_stance_check(clip, load_robot("go1"))
        summary["source_check"] = check
        summary["source_stance_foot_height_worst_m"] = check["worst_m"]
        run.log_metrics({"frames": len(clip), "seconds": clip.duration,
                         **{k: v for k, v in summary.items() if isinstance(v, int | float) and not isinstance(v, bool)}})
        run.log_dict(summary, "go1_summary.json")
        run.log_artifact(log_path, "go1_log")
        run.log_artifact(path, "clips")
        return str(path)
