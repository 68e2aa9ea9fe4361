"""The ingest stage: read a motion source into a MotionClip, summarise its contact schedule, log both."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from tasks.caching import file_hash
from tasks.stage_store import stage_task
from tasks.tracking import tracked_run
from tiangou.config import stable_hash
from tiangou.motion import read_any
from tiangou.motion.ingest_summary import clip_summary
from tiangou.motion.source_check import source_stance_check
from tiangou.paths import state_dir
from tiangou.robots import load_robot


@stage_task("ingest")
def ingest(path: Path, format: str | None, robot: str, fps: float | None, _experiment: str,
           _parent_run_id: str | None = None) -> dict[str, Any]:
    """{"clip": path of the MotionClip parquet, "summary": ...}; cached on the file's content hash."""
    with tracked_run(_experiment, "ingest", config={"path": str(path), "format": format, "robot": robot, "fps": fps},
                     parent_run_id=_parent_run_id, tags={"stage": "ingest"}) as run:
        clip = read_any(path, format, robot=robot, fps=fps)
        summary = clip_summary(clip)
        summary["source_check"] = source_stance_check(clip, load_robot(robot))
        out = state_dir() / "clips" / f"{stable_hash([file_hash(path), format, robot, fps], 32)}.parquet"
        clip.save(out)
        run.log_metrics({"duration_s": summary["duration_s"], "fps": summary["fps"], "frames": summary["frames"],
                         "source_stance_foot_height_worst_m": summary["source_check"]["worst_m"]})
        run.log_dict(summary, "ingest_summary.json")
        run.log_artifact(out, "clip")
        return {"clip": str(out), "summary": summary}
