"""Physical checks of a retargeted clip: feet above ground, joints within limits, root height plausible."""

from __future__ import annotations

from typing import Any

import numpy as np

from tiangou.retarget.config import ChecksConfig
from tiangou.robots.spec import RobotSpec


def physical_checks(spec: RobotSpec, foot_pos: np.ndarray, q: np.ndarray, root_pos: np.ndarray,
                    standing_height: float, cfg: ChecksConfig | None = None) -> dict[str, Any]:
    """Checks of one clip for robot ``spec``; every entry has its measured value and a verdict.

    foot_pos (T, 4, 3) [m] foot-link origins; q (T, 12) [rad]; root_pos (T, 3) [m];
    standing_height [m]: the robot's base height at its default pose. Penetration is measured on
    the foot sphere (origin height − radius). ``passed`` is True only when all checks pass.
    """
    cfg = cfg or ChecksConfig()
    lowest = float((foot_pos[..., 2] - spec.foot_radius).min())
    below = float(np.maximum(spec.q_lower - q, 0).max())
    above = float(np.maximum(q - spec.q_upper, 0).max())
    ratio = root_pos[:, 2] / standing_height
    lo, hi = cfg.root_height_range
    out: dict[str, Any] = {
        "lowest_foot_m": lowest,
        "feet_above_ground": lowest >= -cfg.max_penetration,
        "joint_limit_excess_rad": max(below, above),
        "joint_limits": max(below, above) <= cfg.joint_tolerance,
        "root_height_min_m": float(root_pos[:, 2].min()),
        "root_height_max_m": float(root_pos[:, 2].max()),
        "root_height_plausible": bool(ratio.min() >= lo and ratio.max() <= hi),
    }
    out["passed"] = bool(out["feet_above_ground"] and out["joint_limits"] and out["root_height_plausible"])
    return out
