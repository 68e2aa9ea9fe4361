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

The same equations as the paper reports them, in its units; these columns start with ``paper_``:

- ``paper_ee_pos_l2_mm`` (Eq. 4) against the targets each method aims at (IK: the raw Eq. 3 targets; CAR:
  after HZ and CC) and ``paper_ee_pos_l2_raw_mm`` against the raw Eq. 3 targets, in mm;
- Eq. 5 is already in the paper's unit: ``joint_vel_l2`` (mean), ``joint_vel_l2_peak`` and
  ``joint_vel_l2_rms`` over frames of the per-frame norm [rad/s];
- ``paper_foot_slip_mm`` (Eq. 6): per frame t ≥ 1 the sum over the contact set C_t (feet in contact at t−1
  and t by ``retarget.metrics.slip_contact``, default the source foot below ε, CAR's own stance) of the
  horizontal FK displacement, averaged over the sequence [mm per frame]; ``paper_foot_slip_cum_mm`` its sum
  over the sequence [mm]. The per-frame figure depends on the rate, the cumulative one much less.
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


def slip_contact_set(mode: str, source_stance: np.ndarray, fk: np.ndarray, foot_radius: float, eps: float,
                     source_flags: np.ndarray) -> np.ndarray:
    """The contact flags (T, 4) of the paper's Eq. 6 under ``retarget.metrics.slip_contact`` ``mode``.

    source_stance: the source foot below ε (T, 4); fk: retargeted feet (T, 4, 3) [m] (foot-link origins);
    foot_radius [m]; eps: contact_eps [m]; source_flags: the source clip's contact flags (T, 4).
    """
    if mode == "source_height":
        return np.asarray(source_stance, dtype=bool)
    if mode == "target_height":
        return (np.asarray(fk)[..., 2] - foot_radius) < eps
    if mode == "source_flags":
        return np.asarray(source_flags) > 0.5
    raise ValueError(f"metrics.slip_contact: expected source_height, target_height or source_flags, got {mode!r}")


def paper_foot_slip(fk: np.ndarray, contacts: np.ndarray) -> tuple[float, float]:
    """Eq. 6 per frame, summed over the contact set: (mean over frames t ≥ 1, sum over them), both [m]."""
    fk = np.asarray(fk, dtype=float)
    c = np.asarray(contacts, dtype=bool)
    if len(fk) < 2:
        return 0.0, 0.0
    step = np.linalg.norm(np.diff(fk[:, :, :2], axis=0), axis=-1)
    per_frame = np.where(c[1:] & c[:-1], step, 0.0).sum(axis=1)
    return float(per_frame.mean()), float(per_frame.sum())


def retarget_metrics(fk: np.ndarray, targets: np.ndarray, raw_targets: np.ndarray, q: np.ndarray,
                     contacts: np.ndarray, dt: float, seconds: float,
                     paper_contacts: np.ndarray | None = None) -> dict[str, float]:
    """Every metric of one retargeted clip (see module docstring); ``seconds``: loop wall time [s];
    ``paper_contacts``: the contact set of the paper's Eq. 6 (default: ``contacts``)."""
    vel = joint_velocity_norms(q, dt)
    slip, pairs = foot_slip(fk, contacts)
    slip_frame, slip_cum = paper_foot_slip(fk, contacts if paper_contacts is None else paper_contacts)
    n = len(q)
    ee, ee_raw = ee_pos_l2(fk, targets), ee_pos_l2(fk, raw_targets)
    return {
        "ee_pos_l2": ee,
        "ee_pos_l2_raw": ee_raw,
        "joint_vel_l2": float(vel.mean()) if vel.size else 0.0,
        "joint_vel_l2_peak": float(vel.max()) if vel.size else 0.0,
        "joint_vel_l2_rms": float(np.sqrt(np.mean(vel ** 2))) if vel.size else 0.0,
        "foot_slip": slip,
        "foot_slip_per_stance": slip / pairs if pairs else 0.0,
        "ms_per_frame": 1000.0 * seconds / max(n, 1),
        "frames": float(n),
        "paper_ee_pos_l2_mm": 1000.0 * ee,
        "paper_ee_pos_l2_raw_mm": 1000.0 * ee_raw,
        "paper_foot_slip_mm": 1000.0 * slip_frame,
        "paper_foot_slip_cum_mm": 1000.0 * slip_cum,
    }
