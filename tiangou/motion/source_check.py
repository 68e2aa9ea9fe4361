"""Is the source itself on the ground? The source robot's own stance-foot height from its forward kinematics.

A source whose feet float or sink in its own model (a log read with the wrong joint zero offsets or signs, a
wrong foot radius, a URDF base rotated without ``base_rotation``) gives a retargeted clip whose feet never
reach the ground, and the retarget check ``stance_feet_on_ground`` fails without saying why. Per foot, the
foot sphere's height (foot-link origin by FK from the clip's base pose and joints, minus ``foot_radius``) is
taken over its stance frames (the clip's contact flags; where it has none, frames whose foot moves slower
than ``slow`` horizontally), and its median compared with ``eps`` (the retargeting's contact ε).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.robots.kinematics import Kinematics
from tiangou.robots.spec import LEG_ORDER, RobotSpec

#: the robot YAML fields that can put a source's feet off its own ground, and what each changes
EXPLANATIONS = (
    ("joint_offsets", "zero offset per joint kind added to the recorded angles [rad]"),
    ("joint_directions", "sign per joint kind of the recorded angles"),
    ("foot_radius", "foot sphere radius [m], now {radius}"),
    ("base_rotation", "the URDF base link's orientation when the robot stands x-forward, z-up, now {rotation}"),
)


def source_stance_check(clip: MotionClip, spec: RobotSpec, eps: float = 0.03, slow: float = 0.15) -> dict[str, Any]:
    """Stance-foot heights (see module docstring): per foot the median [m], the worst, the verdict
    (``source_feet_on_ground``, ``state`` ok / floating / sinking) and, when off, the YAML fields to look at."""
    feet = Kinematics(spec).foot_positions(clip.q, clip.root_pos, clip.root_quat)  # (T, 4, 3)
    gap = feet[..., 2] - spec.foot_radius
    if clip.contacts.any():
        stance, basis = clip.contacts.astype(bool), "contact flags"
    else:
        speed = np.linalg.norm(np.gradient(feet[..., :2], clip.dt or 1.0, axis=0), axis=-1)
        stance, basis = speed < slow, f"horizontal foot speed below {slow} m/s"
    heights = {leg: (float(np.median(gap[stance[:, i], i])) if stance[:, i].any() else float(gap[:, i].min()))
               for i, leg in enumerate(LEG_ORDER)}
    worst = max(heights.values(), key=abs)
    state = "floating" if worst > eps else "sinking" if worst < -eps else "ok"
    out: dict[str, Any] = {"robot": spec.name, "stance_foot_height_m": heights, "worst_m": worst, "eps_m": eps,
                           "stance_from": basis, "source_feet_on_ground": state == "ok", "state": state}
    if state != "ok":
        rot = list(spec.model.base_rotation) if spec.model.base_rotation is not None else "not declared"
        out["explain"] = [f"{spec.source}: {field} ({text.format(radius=spec.foot_radius, rotation=rot)})"
                          for field, text in EXPLANATIONS]
    return out
