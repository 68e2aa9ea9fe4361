"""Physical checks of a retargeted clip: feet above the ground, stance feet on it (and, where configured, not
sliding), joints within limits, root height plausible.

:data:`CHECKS` names the checks (booleans); the rest of :func:`physical_checks`'s dict is measurements,
and ``passed`` is their conjunction. :func:`failed_checks` lists the failed ones by name.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tiangou.retarget.config import ChecksConfig
from tiangou.retarget.metrics import foot_slip
from tiangou.robots.spec import RobotSpec

#: the checks, in order (each a bool in :func:`physical_checks`'s result; ``stance_feet_planted`` only where
#: ``checks.max_stance_slip_speed`` is set)
CHECKS = ("feet_above_ground", "stance_feet_on_ground", "stance_feet_planted", "joint_limits",
          "root_height_plausible")
#: the dynamic checks (:mod:`tiangou.retarget.dynamics`: quasi-static torques; :mod:`tiangou.sim.hold_check`: the
#: zero-action hold), present when they ran; ``passed`` stays the kinematic verdict, ``dynamic_passed`` theirs
DYNAMIC_CHECKS = ("torque_within_limits", "zero_action_tracks")


def failed_checks(checks: dict[str, Any]) -> list[str]:
    """The names of the checks that failed, kinematic then dynamic (never an aggregate nor a measurement)."""
    return [name for name in (*CHECKS, *DYNAMIC_CHECKS) if checks.get(name) is False]


def dynamic_passed(checks: dict[str, Any]) -> bool | None:
    """Whether every dynamic check that ran passed (None when none ran)."""
    ran = [checks[name] for name in DYNAMIC_CHECKS if name in checks]
    return all(bool(v) for v in ran) if ran else None


def stance_gap(spec: RobotSpec, foot_pos: np.ndarray, contacts: np.ndarray | None) -> float:
    """How far stance feet stay off the ground [m]: per foot, the median foot-sphere gap over its stance
    frames (``contacts`` (T, 4), the source's; a foot never in stance, or no flags: its lowest gap), and
    the largest of the four. A clip whose feet never come down to the ground shows here, not below it."""
    gap = foot_pos[..., 2] - spec.foot_radius  # (T, 4)
    per_foot = []
    for f in range(gap.shape[1]):
        stance = contacts[:, f] > 0.5 if contacts is not None else np.zeros(len(gap), dtype=bool)
        per_foot.append(float(np.median(gap[stance, f])) if stance.any() else float(gap[:, f].min()))
    return max(per_foot)


def stance_slip_speed(foot_pos: np.ndarray, contacts: np.ndarray | None, dt: float) -> float:
    """The mean horizontal speed [m/s] of the feet in stance: Eq. 6's slip per stance pair
    (:func:`~tiangou.retarget.metrics.foot_slip`, a foot counted between two frames in stance by ``contacts``
    (T, 4)) over ``dt``; 0 where no foot is ever in stance for two frames (or there are no flags)."""
    if contacts is None or dt <= 0 or len(foot_pos) < 2:
        return 0.0
    slip, pairs = foot_slip(foot_pos, np.asarray(contacts) > 0.5)
    return slip / pairs / dt if pairs else 0.0


def physical_checks(spec: RobotSpec, foot_pos: np.ndarray, q: np.ndarray, root_pos: np.ndarray,
                    standing_height: float, cfg: ChecksConfig | None = None,
                    contacts: np.ndarray | None = None, dt: float = 0.0) -> dict[str, Any]:
    """Checks of one clip for robot ``spec``; every entry has its measured value and a verdict.

    foot_pos (T, 4, 3) [m] foot-link origins; q (T, 12) [rad]; root_pos (T, 3) [m];
    standing_height [m]: the robot's base height at its default pose; contacts (T, 4): the source's
    stance flags; dt [s]: the frame interval (for the stance feet's sliding speed). Penetration and the
    stance gap are measured on the foot sphere (origin height − radius). ``passed`` is True only when all
    :data:`CHECKS` that ran pass.
    """
    cfg = cfg or ChecksConfig()
    lowest = float((foot_pos[..., 2] - spec.foot_radius).min())
    gap = stance_gap(spec, foot_pos, contacts)
    below = float(np.maximum(spec.q_lower - q, 0).max())
    above = float(np.maximum(q - spec.q_upper, 0).max())
    ratio = root_pos[:, 2] / standing_height
    lo, hi = cfg.root_height_range
    out: dict[str, Any] = {
        "lowest_foot_m": lowest,
        "feet_above_ground": lowest >= -cfg.max_penetration,
        "stance_foot_gap_m": gap,
        "stance_feet_on_ground": gap <= cfg.max_stance_gap,
        "stance_slip_speed_mps": stance_slip_speed(foot_pos, contacts, dt),
        "joint_limit_excess_rad": max(below, above),
        "joint_limits": max(below, above) <= cfg.joint_tolerance,
        "root_height_min_m": float(root_pos[:, 2].min()),
        "root_height_max_m": float(root_pos[:, 2].max()),
        "root_height_plausible": bool(ratio.min() >= lo and ratio.max() <= hi),
    }
    if cfg.max_stance_slip_speed is not None:
        out["stance_feet_planted"] = out["stance_slip_speed_mps"] <= cfg.max_stance_slip_speed
    out["passed"] = all(bool(out[name]) for name in CHECKS if name in out)
    return out
