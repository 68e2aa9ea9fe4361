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
future joint angles   12H  reference joint angles at frames k+h, h in ``ref_horizon``
future root            3H  reference root at k+h relative to the base, in the base frame [m]
====================  ====  =====================================================================

Phase, command and future joint angles do not depend on the robot's state; they are gathered per
reference row once (:func:`reference_rows`) and copied with a single indexing per step.

Critic group = the policy group followed by base linear velocity in the base frame [m/s] (3), foot
contact flags (4) and base height [m] (1), so rsl-rl's default ``critic`` set alone suffices.
"""

from __future__ import annotations

import numpy as np

DQ_SCALE = 0.1
_JOINT_SCALE = np.array([1.0] * 12 + [DQ_SCALE] * 12)
POLICY_BASE = 12 + 12 + 3 + 3 + 12 + 2 + 3
PER_FRAME = 15
PRIVILEGED = 3 + 4 + 1


def policy_layout(horizon: list[int] | tuple[int, ...]) -> list[tuple[str, int]]:
    """The policy group's blocks in order, (name, size): what a deployment checks against the robot."""
    h = len(horizon)
    return [("joint_angles", 12), ("joint_velocities_x0.1", 12), ("projected_gravity", 3), ("base_angular_velocity", 3),
            ("previous_action", 12), ("phase", 2), ("command", 3), (f"future_joint_angles@{list(horizon)}", 12 * h),
            (f"future_root@{list(horizon)}", 3 * h)]


def policy_size(horizon: int) -> int:
    """Length of the policy group for ``horizon`` future reference frames."""
    return POLICY_BASE + PER_FRAME * horizon


def critic_size(horizon: int) -> int:
    return policy_size(horizon) + PRIVILEGED


def reference_rows(phase_command: np.ndarray, q: np.ndarray, root_pos: np.ndarray, last_row: np.ndarray,
                   horizon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per reference row g: (phase, command, q of rows g+h) (G, 5 + 12H) and root positions (G, H, 3).

    ``last_row`` (G,) is the last row of each row's clip; future rows are clamped to it.
    """
    g = np.arange(len(q))
    future = np.minimum(g[:, None] + horizon[None, :], last_row[:, None])  # (G, H)
    fixed = np.concatenate([phase_command, q[future].reshape(len(q), -1)], axis=1)
    return fixed, root_pos[future]


def fill_observations(out: np.ndarray, state: np.ndarray, rot: np.ndarray, foot_contact: np.ndarray,
                      prev_action: np.ndarray, fixed: np.ndarray, future_root: np.ndarray) -> None:
    """Write both groups into ``out`` (B, critic_size); the policy group is ``out[:, :policy_size]``.

    ``state`` (B, 37) and ``rot`` (B, 3, 3) as in :class:`tiangou.sim.worlds.BulletWorlds`;
    ``fixed`` (B, 5 + 12H) and ``future_root`` (B, H, 3) the rows of :func:`reference_rows`.
    """
    b, h = future_root.shape[:2]
    np.multiply(state[:, :24], _JOINT_SCALE, out=out[:, :24])
    np.negative(rot[:, 2, :], out=out[:, 24:27])  # Rᵀ (0, 0, -1)
    vel_base = np.matmul(state[:, 31:37].reshape(b, 2, 3), rot)  # rows: (Rᵀ v)ᵀ, (Rᵀ ω)ᵀ
    out[:, 27:30] = vel_base[:, 1]
    out[:, 30:42] = prev_action
    p0 = 42 + fixed.shape[1]
    out[:, 42:p0] = fixed
    rel = out[:, p0:p0 + 3 * h].reshape(b, h, 3)  # a view into out
    np.matmul(future_root - state[:, None, 24:27], rot, out=rel)  # world offsets into the base frame
    p0 += 3 * h
    out[:, p0:p0 + 3] = vel_base[:, 0]
    out[:, p0 + 3:p0 + 7] = foot_contact
    out[:, p0 + 7] = state[:, 26]
