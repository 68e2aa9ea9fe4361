"""Policy and privileged-critic observations, batched over envs, written into preallocated buffers.

Policy group (float32), in this order:

====================  ====  =====================================================================
joint angles           12   q [rad]
joint velocities       12   q̇ · 0.1 [rad/s] (scaled so its range is like the others')
projected gravity       3   world -z in the base frame (roll/pitch without a singularity)
base angular velocity   3   ω in the base frame [rad/s]
previous action        12   last (clipped) action
phase                   2   sin, cos of 2π · clip progress
command                 3   forward, lateral velocity [m/s] in the heading frame, yaw rate [rad/s];
                            the reference root's velocity during training, a joystick's later
per future frame h     15   reference joint angles at k+h (12) and the reference root at k+h
                            relative to the base, in the base's heading frame [m] (3)
====================  ====  =====================================================================

Critic group = the policy group followed by base linear velocity in the base frame [m/s] (3), foot
contact flags (4) and base height [m] (1), so rsl-rl's default ``critic`` set alone suffices.
"""

from __future__ import annotations

import numpy as np

from tiangou.transforms import quat_to_matrix

DQ_SCALE = 0.1
POLICY_BASE = 12 + 12 + 3 + 3 + 12 + 2 + 3
PER_FRAME = 15
PRIVILEGED = 3 + 4 + 1


def policy_size(horizon: int) -> int:
    """Length of the policy group for ``horizon`` future reference frames."""
    return POLICY_BASE + PER_FRAME * horizon


def critic_size(horizon: int) -> int:
    return policy_size(horizon) + PRIVILEGED


def fill_observations(out: np.ndarray, q, dq, quat, lin_vel, ang_vel, pos, foot_contact, prev_action,
                      phase, command, future_q, future_root, privileged: bool) -> None:
    """Write the observations into ``out`` (B, critic_size) (the policy group is ``out[:, :policy_size]``).

    ``future_q`` (B, H, 12) and ``future_root`` (B, H, 3) are reference joint angles and root
    positions [m] (world) of the H future frames; other shapes as in the module table.
    """
    b, h = future_q.shape[:2]
    rot = quat_to_matrix(quat)  # (B, 3, 3) world from base
    out[:, 0:12] = q
    out[:, 12:24] = dq
    out[:, 12:24] *= DQ_SCALE
    out[:, 24:27] = -rot[:, 2, :]  # Rᵀ (0, 0, -1)
    out[:, 27:30] = np.einsum("bji,bj->bi", rot, ang_vel)
    out[:, 30:42] = prev_action
    out[:, 42:44] = phase
    out[:, 44:47] = command
    # heading frame of the base: yaw only, so the relative target does not tilt with the body
    yaw_c, yaw_s = rot[:, 0, 0], rot[:, 1, 0]
    norm = np.sqrt(yaw_c * yaw_c + yaw_s * yaw_s) + 1e-9
    yaw_c, yaw_s = yaw_c / norm, yaw_s / norm
    rel = future_root - pos[:, None, :]
    block = out[:, POLICY_BASE:POLICY_BASE + PER_FRAME * h].reshape(b, h, PER_FRAME)
    block[:, :, :12] = future_q
    block[:, :, 12] = yaw_c[:, None] * rel[:, :, 0] + yaw_s[:, None] * rel[:, :, 1]
    block[:, :, 13] = -yaw_s[:, None] * rel[:, :, 0] + yaw_c[:, None] * rel[:, :, 1]
    block[:, :, 14] = rel[:, :, 2]
    out[:, POLICY_BASE:POLICY_BASE + PER_FRAME * h] = block.reshape(b, -1)
    if privileged:
        p0 = POLICY_BASE + PER_FRAME * h
        out[:, p0:p0 + 3] = np.einsum("bji,bj->bi", rot, lin_vel)
        out[:, p0 + 3:p0 + 7] = foot_contact
        out[:, p0 + 7] = pos[:, 2]
