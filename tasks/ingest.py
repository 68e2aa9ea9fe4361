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
from tiangou.paths import state_dir


@stage_task("ingest")
def ingest(path: Path, format: str | None, robot: str, fps: float | None, _experiment: str,
           _parent_run_id: str | None = None) -> dict[str, Any]:
    """{"clip": path of the MotionClip parquet, "summary": ...}; cached on the file's content hash."""
    with tracked_run(_experiment, "ingest", config={"path": str(path), "format": format, "robot": robot, "fps": fps},
                     parent_run_id=_parent_run_id, tags={"stage": "ingest"}) as run:
        clip = read_any(path, format, robot=robot, fps=fps)
        summary = clip_summary(clip)
        out = state_dir() / "clips" / f"{stable_hash([file_hash(path), format, robot, fps], 32)}.parquet"
        clip.save(out)
        run.log_metrics({"duration_s": summary["duration_s"], "fps": summary["fps"], "frames": summary["frames"]})
        run.log_dict(summary, "ingest_summary.json")
        run.log_artifact(out, "clip")
        return {"clip": str(out), "summary": summary}
