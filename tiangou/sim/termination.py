"""Early termination: root too far from the reference, base tilted over, a non-foot link on the ground, and
(when ``max_heading_error`` is set) a heading too far from the reference's."""

from __future__ import annotations

import math

import numpy as np

from tiangou.sim.config import TerminationConfig

REASONS: tuple[str, ...] = ("root_distance", "tilt", "contact", "heading")


def termination_reasons(cfg: TerminationConfig, root_distance_sq: np.ndarray, rot: np.ndarray,
                        other_contact: np.ndarray, heading_error: np.ndarray | None = None) -> np.ndarray:
    """Flags (B, 4) in :data:`REASONS` order.

    root_distance_sq: squared distance [m²] (B,) between base and reference root; rot: world-from-
    base rotations (B, 3, 3) (rot[:, 2, 2] is the cosine of the tilt from upright); other_contact:
    (B,) bool, a link other than a foot touches the ground; heading_error: (B,) reference yaw minus
    base yaw, wrapped [rad] (needed when ``cfg.max_heading_error`` is set).
    """
    out = np.empty((rot.shape[0], len(REASONS)), dtype=bool)
    np.greater(root_distance_sq, cfg.max_root_distance * cfg.max_root_distance, out=out[:, 0])
    np.less(rot[:, 2, 2], math.cos(cfg.max_tilt), out=out[:, 1])
    out[:, 2] = other_contact if cfg.non_foot_contact else False
    if cfg.max_heading_error is None:
        out[:, 3] = False
    else:
        if heading_error is None:
            raise ValueError("termination.max_heading_error is set: the heading error is needed")
        np.greater(np.abs(heading_error), cfg.max_heading_error, out=out[:, 3])
    return out
