"""Motion data: the MotionClip, the Go1 log schema and validation, readers and writers."""

from tiangou.motion.clip import MotionClip
from tiangou.motion.gait_stats import gait_schedules
from tiangou.motion.log_clip import log_to_clip
from tiangou.motion.read_any import read_any
from tiangou.motion.resample import resample

__all__ = ["MotionClip", "gait_schedules", "log_to_clip", "read_any", "resample"]
