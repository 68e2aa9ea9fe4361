"""Leg kinematics for control: foot positions and Jacobians of all four legs in one batched FK call."""

from __future__ import annotations

import numpy as np

from tiangou.robots import Kinematics, RobotSpec


class LegKinematics:
    """Foot positions (4, 3) [m] and Jacobians (4, 3, 3) in the base frame, by central differences.

    The 6 perturbed joint vectors and the nominal one go through :class:`Kinematics` as one batch
    of 7, which is what makes this cheap enough to run at the physics rate.
    """

    def __init__(self, spec: RobotSpec, eps: float = 1e-5):
        self.kin = Kinematics(spec)
        self.eps = eps
        self._delta = np.zeros((7, 12))
        for k in range(3):
            self._delta[1 + 2 * k, k::3] = eps
            self._delta[2 + 2 * k, k::3] = -eps

    def feet_and_jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q: joint angles (12,) [rad] -> (foot positions (4, 3), d foot / d leg joints (4, 3, 3))."""
        feet = self.kin.foot_positions(q[None, :] + self._delta)  # (7, 4, 3)
        jac = np.empty((4, 3, 3))
        for k in range(3):
            jac[:, :, k] = (feet[1 + 2 * k] - feet[2 + 2 * k]) / (2 * self.eps)
        return feet[0], jac


def damped_solve(jac: np.ndarray, v: np.ndarray, damping: float = 1e-4) -> np.ndarray:
    """Joint-space vector (3,) whose image under jac (3, 3) is closest to v (3,) (damped least squares)."""
    return np.linalg.solve(jac.T @ jac + damping * np.eye(3), jac.T @ v)
