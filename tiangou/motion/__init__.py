"""Motion data: the MotionClip, its schema and validation, readers and writers."""

from tiangou.motion.clip import MotionClip

__all__ = ["MotionClip"]
