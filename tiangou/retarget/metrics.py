"""Retargeting quality metrics (paper Eq. 4–6) and how each is aggregated.

- ``ee_pos_l2`` (Eq. 4): mean over all T frames and 4 feet of ‖p_fk − p_tar‖₂ [m] — the feet the
  IK produced (FK of the final joints, after filtering and clipping) against the targets the IK
  was asked to reach. ``ee_pos_l2_raw``: the same against the raw Eq. 3 targets (before hybrid
  Z-mapping and contact consistency), i.e. how far the clip is from plain geometric transfer.
- ``joint_vel_l2`` (Eq. 5): per frame t ≥ 1 the L2 norm over the 12 joints of (q_t − q_t−1)/Δt
  [rad/s]; reported as its mean over the T−1 frames and its peak (``joint_vel_l2_peak``).
- ``foot_slip`` (Eq. 6): sum over frames t ≥ 1 and feet j in contact at both t−1 and t (the
  source's contact flags) of the horizontal FK displacement ‖(p_j,t − p_j,t−1)_xy‖₂ [m];
  ``foot_slip_per_stance`` divides it by the number of such (frame, foot) pairs [m].
- ``ms_per_frame``: wall time of the retargeting loop (root pose to assembled frame) per frame [ms].
"""

from __future__ import annotations

import numpy as np


def ee_pos_l2(fk: np.ndarray, targets: np.ndarray) -> float:
    """Eq. 4: mean foot position error [m]; fk, targets: (T, 4, 3)."""
    return float(np.linalg.norm(np.asarray(fk) - np.asarray(targets), axis=-1).mean())


def joint_velocity_norms(q: np.ndarray, dt: float) -> np.ndarray:
    """Eq. 5 per frame: ‖(q_t − q_t−1)/Δt‖₂ [rad/s], shape (T−1,), for q (T, 12) [rad], dt [s]."""
    q = np.asarray(q, dtype=float)
    return np.linalg.norm(np.diff(q, axis=0) / dt, axis=-1)


def foot_slip(fk: np.ndarray, contacts: np.ndarray) -> tuple[float, int]:
    """Eq. 6: (sum [m], number of stance pairs) of horizontal foot motion while in contact.

    fk: foot positions (T, 4, 3) [m]; contacts: (T, 4) bool; a foot counts at frame t when it is in
    contact at t−1 and t.
    """
    fk = np.asarray(fk, dtype=float)
    c = np.asarray(contacts, dtype=bool)
    both = c[1:] & c[:-1]
    step = np.linalg.norm(np.diff(fk[:, :, :2], axis=0), axis=-1)
    return float(step[both].sum()), int(both.sum())


def retarget_metrics(fk: np.ndarray, targets: np.ndarray, raw_targets: np.ndarray, q: np.ndarray,
                     contacts: np.ndarray, dt: float, seconds: float) -> dict[str, float]:
    """Every metric of one retargeted clip (see module docstring); ``seconds``: loop wall time [s]."""
    vel = joint_velocity_norms(q, dt)
    slip, pairs = foot_slip(fk, contacts)
    n = len(q)
    return {
        "ee_pos_l2": ee_pos_l2(fk, targets),
        "ee_pos_l2_raw": ee_pos_l2(fk, raw_targets),
        "joint_vel_l2": float(vel.mean()) if vel.size else 0.0,
        "joint_vel_l2_peak": float(vel.max()) if vel.size else 0.0,
        "foot_slip": slip,
        "foot_slip_per_stance": slip / pairs if pairs else 0.0,
        "ms_per_frame": 1000.0 * seconds / max(n, 1),
        "frames": float(n),
    }
