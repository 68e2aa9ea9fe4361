"""The imitation reward of Eq. 13 with GenLoco-style exponential kernels, batched over envs.

    r = w_p exp(-k_p Σ(q̂ - q)²) + w_v exp(-k_v Σ(q̂' - q')²)
      + w_bp exp(-k_bp (s Σ(p̂ - p)² + c_rot θ²)) + w_bv exp(-k_bv (s Σ(v̂ - v)² + c_ω Σ(ω̂ - ω)²))

with hats for the reference, θ the angle between reference and actual base orientations and
s = (S₀ / body length)² the size normalisation (1 when disabled). The weights sum to 1 in the
paper (0.6, 0.1, 0.15, 0.15), so the reward is 1 when the state equals the reference.

Beyond the paper, ``reward.command.weight`` λ blends in a command-tracking term
(:func:`command_kernel`): r = (1 − λ) r_Eq.13 + λ r_command; λ = 0 is Eq. 13 alone.

States are rows of 37 numbers (q, dq, pos, quat, lin_vel, ang_vel; :data:`STATE_SLICES`), so one
subtraction, one square and one segmented sum give every error; the kernel scales are a (6, 4)
matrix. This keeps the per-step cost to a dozen numpy calls whatever the batch size.
"""

from __future__ import annotations

import numpy as np

from tiangou.sim.config import CommandRewardConfig, RewardConfig
from tiangou.sim.worlds import STATE_SLICES

TERM_NAMES: tuple[str, ...] = ("pose", "velocity", "root_pose", "root_velocity", "command")
#: the four kernels of Eq. 13 (``command`` is the task term of :func:`command_kernel`, beyond the paper)
IMITATION_TERMS = TERM_NAMES[:4]
_SEGMENTS = np.array([s.start for s in STATE_SLICES.values()])  # q, dq, pos, quat, lin_vel, ang_vel


def orientation_error(q_ref: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] (B,) between unit quaternions (B, 4) (sign-invariant)."""
    dot = np.abs(np.einsum("bi,bi->b", q_ref, q))
    return 2.0 * np.arccos(np.minimum(dot, 1.0))


def size_scale(cfg: RewardConfig, body_length: float) -> float:
    """(S₀ / body length)² when normalising by size, else 1."""
    return (cfg.size_reference / body_length) ** 2 if cfg.normalize_size else 1.0


class ImitationReward:
    """Eq. 13 for ``cfg`` with size normalisation ``scale`` (see module docstring)."""

    def __init__(self, cfg: RewardConfig, scale: float):
        self.cfg = cfg
        m = np.zeros((6, 4))  # error (q, dq, pos, rot², lin, ang) -> kernel exponent per term
        m[0, 0] = cfg.pose_scale
        m[1, 1] = cfg.velocity_scale
        m[2, 2] = cfg.root_pose_scale * scale
        m[3, 2] = cfg.root_pose_scale * cfg.root_rot_ratio * 4.0  # θ² = 4 acos²|q·q̂| (errors() keeps acos²)
        m[4, 3] = cfg.root_velocity_scale * scale
        m[5, 3] = cfg.root_velocity_scale * cfg.root_ang_vel_ratio
        self.exponents = -m
        self.weights = np.array([cfg.w_pose, cfg.w_velocity, cfg.w_root_pose, cfg.w_root_velocity])
        # kernels (B, 4) @ this (4, 5) = [total, kernels]: the sum and the copy in one product
        self._total_and_terms = np.concatenate([self.weights[:, None], np.eye(4)], axis=1)

    def errors(self, state: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """Squared errors (B, 6): joints [rad²], joint velocities, root position [m²], (root angle / 2)²
        [rad²], root linear and angular velocity; ``state`` and ``ref`` are (B, 37) rows."""
        err = np.add.reduceat(np.square(state - ref), _SEGMENTS, axis=1)
        # for unit quaternions |q - q̂|² = 2 - 2 q·q̂, and the angle is 2 acos|q·q̂|; the factor 4
        # of θ² lives in the kernel matrix (every numpy call costs here, the loop is that tight)
        half = np.abs(1.0 - 0.5 * err[:, 3])
        np.minimum(half, 1.0, out=half)
        np.arccos(half, out=half)
        np.multiply(half, half, out=err[:, 3])
        return err

    def __call__(self, state: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(B, 5): the Eq. 13 reward then its four kernels (:data:`IMITATION_TERMS`); and the errors (B, 6)."""
        err = self.errors(state, ref)
        return np.exp(err @ self.exponents) @ self._total_and_terms, err


def command_kernel(cfg: CommandRewardConfig, command: np.ndarray, planar: np.ndarray, yaw_rate: np.ndarray) -> np.ndarray:
    """The command-tracking term (B,) of :class:`tiangou.sim.config.CommandRewardConfig`: 1 at the command.

    ``command`` (B, 3): forward, lateral [m/s], yaw rate [rad/s]; ``planar`` (B, 2) the base's heading-
    frame velocity [m/s]; ``yaw_rate`` (B,) [rad/s].
    """
    lin = np.exp(-np.sum(np.square(planar - command[:, :2]), axis=1) / cfg.sigma_lin)
    yaw = np.exp(-np.square(yaw_rate - command[:, 2]) / cfg.sigma_yaw)
    return (1.0 - cfg.yaw_share) * lin + cfg.yaw_share * yaw
