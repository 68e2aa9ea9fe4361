"""A printable summary of a clip: duration, rate, gaits and each gait's measured contact schedule."""

from __future__ import annotations

from typing import Any

from tiangou.motion.clip import MotionClip
from tiangou.motion.gait_stats import gait_schedules


def clip_summary(clip: MotionClip, skip: float = 0.5) -> dict[str, Any]:
    """{"robot", "frames", "duration_s", "fps", "gaits": {name: schedule}, "meta"} of ``clip``."""
    return {"robot": clip.robot, "frames": len(clip), "duration_s": round(clip.duration, 3), "fps": round(clip.fps, 3),
            "gaits": gait_schedules(clip, skip), "meta": {k: v for k, v in clip.meta.items() if isinstance(v, str | int | float)}}
