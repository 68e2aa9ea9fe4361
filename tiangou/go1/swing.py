"""Swing legs: Raibert-style foot placement and a clearance trajectory from lift-off to touchdown."""

from __future__ import annotations

import numpy as np

from tiangou.go1.config import SwingConfig


def raibert_target(hip_world: np.ndarray, base_vel: np.ndarray, cmd_vel: np.ndarray, yaw_rate_cmd: float,
                   hip_offset_world: np.ndarray, t_remaining: float, t_stance: float, cfg: SwingConfig,
                   ground_z: float, height: float) -> np.ndarray:
    """Touchdown point (3,) [m] in the world for one leg.

    hip_world: the leg's nominal foot point under the hip, now (3,); base_vel, cmd_vel: world-frame
    horizontal velocities (3,) [m/s]; hip_offset_world: hip point minus base position (3,) [m].
    The hip moves with the body until touchdown (t_remaining [s]), then the foot is placed half a
    stance ahead (neutral point) plus a velocity-error correction and the capture term for turning.
    """
    ahead = t_remaining + 0.5 * t_stance
    turn = np.cross(np.array([0.0, 0.0, yaw_rate_cmd]), hip_offset_world) * ahead
    p = hip_world + base_vel * t_remaining + 0.5 * t_stance * base_vel + cfg.k_velocity * (base_vel - cmd_vel) + turn
    # centripetal correction: lean the foothold outwards in a turn (Raibert/Kim)
    p = p + 0.5 * np.sqrt(height / 9.81) * np.cross(base_vel, np.array([0.0, 0.0, yaw_rate_cmd]))
    p[2] = ground_z
    return p


def swing_point(p0: np.ndarray, p1: np.ndarray, s: float, clearance: float, t_swing: float) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) [m] and velocity (3,) [m/s] at swing fraction s ∈ [0, 1] from p0 to p1.

    Horizontal: smoothstep 3s² − 2s³ (zero velocity at both ends). Vertical: the same blend of the
    end heights plus a bump 16 s²(1 − s)² × clearance, whose peak is the clearance at mid-swing.
    """
    s = float(np.clip(s, 0.0, 1.0))
    blend, dblend = 3 * s**2 - 2 * s**3, 6 * s - 6 * s**2
    bump, dbump = 16 * s**2 * (1 - s) ** 2, 32 * s * (1 - s) ** 2 - 32 * s**2 * (1 - s)
    pos = p0 + (p1 - p0) * blend
    vel = (p1 - p0) * dblend / t_swing
    pos[2] += clearance * bump
    vel[2] += clearance * dbump / t_swing
    return pos, vel
