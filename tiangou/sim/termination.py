"""Early termination: root too far from the reference, base tilted over, a non-foot link on the ground."""

from __future__ import annotations

import numpy as np

from tiangou.sim.config import TerminationConfig

REASONS: tuple[str, ...] = ("root_distance", "tilt", "contact")


def tilt_cosine(quat: np.ndarray) -> np.ndarray:
    """cos of the angle between the base z axis and world z, (B,), for quaternions (B, 4) (x, y, z, w)."""
    x, y = quat[:, 0], quat[:, 1]
    return 1.0 - 2.0 * (x * x + y * y)


def termination_reasons(cfg: TerminationConfig, pos: np.ndarray, quat: np.ndarray, other_contact: np.ndarray,
                        root_ref: np.ndarray) -> np.ndarray:
    """Flags (B, 3) in :data:`REASONS` order.

    pos, root_ref: base and reference root positions [m] (B, 3); quat: base orientation (B, 4);
    other_contact: (B,) bool, a link other than a foot touches the ground.
    """
    out = np.empty((pos.shape[0], len(REASONS)), dtype=bool)
    out[:, 0] = np.square(pos - root_ref).sum(axis=1) > cfg.max_root_distance ** 2
    out[:, 1] = tilt_cosine(quat) < np.cos(cfg.max_tilt)
    out[:, 2] = other_contact if cfg.non_foot_contact else False
    return out
