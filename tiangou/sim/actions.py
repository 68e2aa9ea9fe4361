"""Actions → PD targets, one function for the training env and the robot-side agent.

``a`` is clipped to ±``action_clip``; then ``offset`` mode: q* = q̂ + action_scale · a (q̂ the
reference pose of the frame being tracked), ``absolute`` mode: q* = a [rad]; q* is clipped to the
joint limits and the gravity offset τ_static/Kp is added (:mod:`tiangou.sim.batch`).
"""

from __future__ import annotations

import numpy as np


def action_targets(actions: np.ndarray, ref_q: np.ndarray, mode: str, scale: float, clip: float,
                   lower: np.ndarray, upper: np.ndarray, offset: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """(clipped actions, PD targets), both shaped like ``actions`` (..., 12) [rad]."""
    a = np.minimum(np.maximum(actions, -clip), clip)
    base = ref_q + scale * a if mode == "offset" else a
    return a, np.minimum(np.maximum(base, lower), upper) + offset
