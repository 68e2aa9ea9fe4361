"""The 19 retargeting markers of a clip (paper §III-B), from forward kinematics.

Order (:data:`tiangou.robots.MARKER_NAMES`): for each leg FR, FL, RR, RL its hip (abduction joint),
thigh (thigh joint), knee (calf joint) and toe (foot-link origin) — indices ``4*leg + part`` — then
the body centre (16), head (17) and tail (18). World frame [m].
"""

from __future__ import annotations

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.robots.kinematics import Kinematics

HIP, THIGH, KNEE, TOE = 0, 1, 2, 3
CENTRE, HEAD, TAIL = 16, 17, 18


def leg_marker(leg: int, part: int) -> int:
    """Index of marker ``part`` (HIP, THIGH, KNEE, TOE) of leg ``leg`` (0..3 = FR, FL, RR, RL)."""
    return 4 * leg + part


def clip_markers(clip: MotionClip, kin: Kinematics) -> np.ndarray:
    """Markers of every frame of ``clip`` [m], shape (T, 19, 3), by FK of its q and root pose."""
    return kin.markers(clip.q, clip.root_pos, clip.root_quat)


def hips(markers: np.ndarray) -> np.ndarray:
    """Hip markers [m], shape (T, 4, 3), from markers (T, 19, 3)."""
    return markers[:, [leg_marker(i, HIP) for i in range(4)]]


def toes(markers: np.ndarray) -> np.ndarray:
    """Toe markers [m], shape (T, 4, 3), from markers (T, 19, 3)."""
    return markers[:, [leg_marker(i, TOE) for i in range(4)]]
