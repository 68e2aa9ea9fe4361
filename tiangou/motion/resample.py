"""Resample a MotionClip to a uniform rate: linear for positions and angles, slerp for orientation,
nearest sample for contacts and gait labels."""

from __future__ import annotations

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.transforms import slerp


def resample(clip: MotionClip, fps: float) -> MotionClip:
    """The clip at ``fps`` [Hz] over its own time span (``meta["resampled_from_fps"]`` records the old rate)."""
    t = np.arange(clip.t[0], clip.t[-1] + 1e-9, 1.0 / fps)
    idx = np.clip(np.searchsorted(clip.t, t, side="right") - 1, 0, len(clip) - 2)
    w = (t - clip.t[idx]) / (clip.t[idx + 1] - clip.t[idx])

    def lerp(a: np.ndarray) -> np.ndarray:
        wb = w.reshape((-1,) + (1,) * (a.ndim - 1))
        return a[idx] * (1 - wb) + a[idx + 1] * wb

    quat = np.array([slerp(clip.root_quat[i], clip.root_quat[i + 1], float(wi)) for i, wi in zip(idx, w, strict=True)])
    nearest = np.where(w < 0.5, idx, idx + 1)
    meta = {**clip.meta, "resampled_from_fps": round(clip.fps, 6)}
    return MotionClip(t, lerp(clip.root_pos), quat, lerp(clip.q), lerp(clip.foot_pos), clip.contacts[nearest],
                      clip.gait[nearest], clip.robot, meta)
