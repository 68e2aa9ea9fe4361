"""Root pose from markers (paper Eq. 2) and the target base placed on it.

Eq. 2: ``p_root = ½(p_centre + p_head)`` and ``R_root = Quat(f(p_centre, p_head, p_hips))`` where
``f`` builds an orthogonal frame: x along centre→head, y the left-minus-right hip vector made
orthogonal to x (Gram–Schmidt), z = x × y.

The target's base is placed so that *its own* point ½(centre + head) sits on the source's root
point, raised by the difference of standing heights (Tiangou stands 0.50 m tall, Go1 ≈0.30 m), so
a standing source gives a standing target.
"""

from __future__ import annotations

import numpy as np

from tiangou.retarget.markers import CENTRE, HEAD, HIP, leg_marker
from tiangou.robots.spec import RobotSpec
from tiangou.transforms import matrix_to_quat

_LEFT = [leg_marker(1, HIP), leg_marker(3, HIP)]  # FL, RL
_RIGHT = [leg_marker(0, HIP), leg_marker(2, HIP)]  # FR, RR


def root_frame(markers: np.ndarray) -> np.ndarray:
    """Rotation matrices (T, 3, 3) of the orthogonal frame f(centre, head, hips) of Eq. 2."""
    x = markers[:, HEAD] - markers[:, CENTRE]
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    lateral = markers[:, _LEFT].mean(axis=1) - markers[:, _RIGHT].mean(axis=1)
    y = lateral - np.sum(lateral * x, axis=-1, keepdims=True) * x
    y = y / np.linalg.norm(y, axis=-1, keepdims=True)
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)


def root_pose(markers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 2 for every frame: root position [m] (T, 3) and orientation (x, y, z, w) (T, 4)."""
    pos = 0.5 * (markers[:, CENTRE] + markers[:, HEAD])
    return pos, matrix_to_quat(root_frame(markers))


def root_point(spec: RobotSpec) -> np.ndarray:
    """The point ½(centre + head) in ``spec``'s base frame [m], shape (3,)."""
    m = spec.body_markers
    return 0.5 * (m[0] + m[1])


def target_base(root_pos: np.ndarray, root_rot: np.ndarray, target_root_point: np.ndarray,
                height_offset: float) -> np.ndarray:
    """Target base position [m] (3,) whose root point lies on ``root_pos`` (3,) raised by ``height_offset``.

    root_rot: root orientation matrix (3, 3); target_root_point: (3,) in the target base frame.
    """
    return root_pos - root_rot @ target_root_point + np.array([0.0, 0.0, height_offset])
