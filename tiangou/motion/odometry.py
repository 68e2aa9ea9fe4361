"""Leg odometry: the base position of a log that has none (a real robot does not measure it).

With the IMU orientation R_t and the feet in the base frame b_i(t) from forward kinematics, a
stance foot is assumed fixed in the world: p_t = f_i − R_t b_i(t). Each frame's position is the
previous one moved by the mean displacement implied by the feet in stance in both frames.
"""

from __future__ import annotations

import numpy as np

from tiangou.transforms import quat_to_matrix


def leg_odometry(quat: np.ndarray, feet_base: np.ndarray, contacts: np.ndarray, height: float) -> np.ndarray:
    """Base positions (T, 3) [m].

    quat: base orientation (T, 4) (x, y, z, w); feet_base: feet in the base frame (T, 4, 3) [m];
    contacts: stance flags (T, 4); height: the start height above the ground [m] (the lowest foot
    is put on the ground at frame 0, z = 0).
    """
    n = quat.shape[0]
    rot = quat_to_matrix(quat)  # (T, 3, 3)
    feet_rel = np.einsum("tij,tfj->tfi", rot, feet_base)  # feet − base, world axes
    pos = np.zeros((n, 3))
    pos[0] = [0.0, 0.0, height]
    for t in range(1, n):
        both = contacts[t] & contacts[t - 1]
        if both.any():
            # foot fixed: p_t + rel_t = p_{t-1} + rel_{t-1}
            pos[t] = pos[t - 1] + (feet_rel[t - 1, both] - feet_rel[t, both]).mean(axis=0)
        else:
            pos[t] = pos[t - 1] + (pos[t - 1] - pos[t - 2] if t >= 2 else 0.0)  # flight: keep the velocity
    return pos
