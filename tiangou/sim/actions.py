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


def safe_target_window(q: np.ndarray, prev: np.ndarray | None, lower: np.ndarray, upper: np.ndarray,
                       error_limit: float, max_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint interval (lo, hi) a PD target may take: within the joint limits, within ``error_limit``
    [rad] of the measured ``q`` (so kp · |q* − q| stays within the torque limit) and within ``max_step``
    [rad] of the previous target ``prev``. The robot-side agent's safety layer and, with
    ``env.safety_clamp.enabled``, the training env use this one function, so a policy can be trained
    under the limits it will be deployed with. ``lo > hi`` where the three do not intersect.
    """
    lo, hi = np.maximum(lower, q - error_limit), np.minimum(upper, q + error_limit)
    if prev is not None:
        lo, hi = np.maximum(lo, prev - max_step), np.minimum(hi, prev + max_step)
    return lo, hi
