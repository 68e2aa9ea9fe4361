"""The imitation reward of Eq. 13 with GenLoco-style exponential kernels, batched over envs.

    r = w_p exp(-k_p Σ(q̂ - q)²) + w_v exp(-k_v Σ(q̂' - q')²)
      + w_bp exp(-k_bp (s Σ(p̂ - p)² + c_rot θ²)) + w_bv exp(-k_bv (s Σ(v̂ - v)² + c_ω Σ(ω̂ - ω)²))

with hats for the reference, θ the angle between reference and actual base orientations and
s = (S₀ / body length)² the size normalisation (1 when disabled). The weights sum to 1 in the
paper (0.6, 0.1, 0.15, 0.15), so the reward is 1 when the state equals the reference.
"""

from __future__ import annotations

import numpy as np

from tiangou.sim.config import RewardConfig

TERM_NAMES: tuple[str, ...] = ("pose", "velocity", "root_pose", "root_velocity")


def orientation_error(q_ref: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] (B,) between unit quaternions (B, 4) (sign-invariant)."""
    dot = np.abs(np.einsum("bi,bi->b", q_ref, q))
    return 2.0 * np.arccos(np.minimum(dot, 1.0))


def size_scale(cfg: RewardConfig, body_length: float) -> float:
    """(S₀ / body length)² when normalising by size, else 1."""
    return (cfg.size_reference / body_length) ** 2 if cfg.normalize_size else 1.0


def imitation_reward(cfg: RewardConfig, scale: float, q, dq, pos, quat, lin_vel, ang_vel,
                     q_ref, dq_ref, pos_ref, quat_ref, lin_vel_ref, ang_vel_ref) -> tuple[np.ndarray, np.ndarray]:
    """Total reward (B,) and the four kernel values (B, 4) in :data:`TERM_NAMES` order.

    Shapes: q, dq (B, 12) [rad, rad/s]; pos (B, 3) [m]; quat (B, 4) (x, y, z, w); lin_vel (B, 3)
    [m/s]; ang_vel (B, 3) [rad/s], world frame; the ``_ref`` arguments alike.
    """
    terms = np.empty((q.shape[0], 4))
    terms[:, 0] = cfg.pose_scale * np.square(q_ref - q).sum(axis=1)
    terms[:, 1] = cfg.velocity_scale * np.square(dq_ref - dq).sum(axis=1)
    rot = orientation_error(quat_ref, quat)
    terms[:, 2] = cfg.root_pose_scale * (scale * np.square(pos_ref - pos).sum(axis=1) + cfg.root_rot_ratio * rot * rot)
    terms[:, 3] = cfg.root_velocity_scale * (scale * np.square(lin_vel_ref - lin_vel).sum(axis=1)
                                            + cfg.root_ang_vel_ratio * np.square(ang_vel_ref - ang_vel).sum(axis=1))
    np.exp(-terms, out=terms)
    weights = np.array([cfg.w_pose, cfg.w_velocity, cfg.w_root_pose, cfg.w_root_velocity])
    return terms @ weights, terms
