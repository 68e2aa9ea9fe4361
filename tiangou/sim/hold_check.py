"""Closed-loop feasibility of a reference: hold it under PD with zero action and measure what the body does.

With ``action_mode: offset`` a zero action aims the PD at the reference pose (plus the gravity offset), so
the robot follows the reference exactly as far as the physics lets it: with the reference's joint motion
and nothing learned. A clip whose zero-action speed is a fraction of its own (forward trot stalling at
−0.05 of 0.89 m/s) gives a policy nothing to start from; one that moves at ≥ 0.5 of it is within reach.

From ``starts`` RSI starts (episodes of ``seconds``, no domain randomisation), per control step while an
episode lives, the base's heading-frame velocity (vx, vy, yaw rate) is compared with the reference row's
command (:class:`tiangou.sim.motion_table.MotionTable`, the same heading frame). Reported: the mean
commands, achieved ÷ reference forward speed and yaw rate (where the reference moves: |vx| ≥ 0.2 m/s,
|yaw rate| ≥ 0.2 rad/s), the drift speed (for a clip that stands), the survival time and fraction, and
how episodes ended.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.sim.batch import ImitationBatch
from tiangou.sim.config import EnvConfig
from tiangou.sim.termination import REASONS
from tiangou.transforms import to_heading, yaw_of

#: below these the reference is taken as not moving forward [m/s] / not turning [rad/s]; the ratio of an axis is
#: reported only where the reference moves on it
MOVING_SPEED, MOVING_YAW = 0.2, 0.2


def _heading_velocity(lin_vel: np.ndarray, yaw_rate: np.ndarray, quat: np.ndarray) -> np.ndarray:
    return np.concatenate([to_heading(lin_vel[:, :2], yaw_of(quat)), yaw_rate[:, None]], axis=1)


def zero_action_hold(clip: MotionClip, cfg: EnvConfig, starts: int = 8, seconds: float = 3.0,
                     seed: int = 0) -> dict[str, Any]:
    """Hold ``clip`` with zero actions from ``starts`` RSI starts for ``seconds`` each (see module docstring).

    ``cfg``: the env section (its PD, torque limit, gravity offset, safety clamp, loop settings); RSI is on
    and domain randomisation off here whatever it says, episodes are nominal
    (:meth:`~tiangou.sim.config.EnvConfig.nominal_episodes`: one clip, no switches) and the endings are the
    paper's (root distance, tilt, contact: no heading termination, no leash), so the figures do not depend
    on the training options of beyond-the-paper presets."""
    cfg = cfg.nominal_episodes().model_copy(update={
        "episode_seconds": float(seconds), "rsi": True,
        "randomization": cfg.randomization.model_copy(update={"enabled": False}),
        "termination": cfg.termination.model_copy(update={"max_heading_error": None}),
        "leash": cfg.leash.model_copy(update={"enabled": False})})
    batch = ImitationBatch([clip], starts, cfg, seed=seed)
    try:
        steps = cfg.max_episode_length
        alive = np.ones(starts, dtype=bool)
        lived = np.zeros(starts, dtype=int)
        endings = dict.fromkeys([*REASONS, "truncated"], 0)
        achieved, reference = [], []
        zero = np.zeros((starts, 12))
        w, table = batch.worlds, batch.table
        for _ in range(steps):
            terminated, truncated = batch.step(zero)
            rows = np.minimum(batch.row, batch.last_row)
            cur = _heading_velocity(w.lin_vel, w.ang_vel[:, 2], w.quat)
            achieved.append(np.where(alive[:, None], cur, np.nan))
            reference.append(np.where(alive[:, None], table.command[rows], np.nan))
            lived += alive
            for i in np.flatnonzero(alive & (terminated | truncated)):
                if terminated[i]:
                    for k, name in enumerate(REASONS):
                        endings[name] += int(batch.reasons[i, k])
                else:
                    endings["truncated"] += 1
            alive &= ~(terminated | truncated)
            if not alive.any():
                break
        endings["survived"] = int(alive.sum())
    finally:
        batch.close()
    ach = np.nanmean(np.concatenate(achieved), axis=0)
    ref = np.nanmean(np.concatenate(reference), axis=0)
    survival = lived * cfg.control_dt
    out: dict[str, Any] = {
        "reference_vx": float(ref[0]), "reference_vy": float(ref[1]), "reference_yaw_rate": float(ref[2]),
        "achieved_vx": float(ach[0]), "achieved_vy": float(ach[1]), "achieved_yaw_rate": float(ach[2]),
        "speed_ratio": float(ach[0] / ref[0]) if abs(ref[0]) >= MOVING_SPEED else float("nan"),
        "yaw_ratio": float(ach[2] / ref[2]) if abs(ref[2]) >= MOVING_YAW else float("nan"),
        "drift_speed": float(np.hypot(ach[0], ach[1])),
        "survival_s": float(survival.mean()),
        "survival_fraction": float(np.mean(lived >= steps)),
        "episode_s": float(steps * cfg.control_dt),
        "starts": int(starts),
        "endings": endings,
    }
    return out


def hold_verdict(hold: dict[str, Any], min_ratio: float = 0.5, max_drift: float = 0.15,
                 min_survival_s: float = 1.0) -> bool:
    """Whether a zero-action hold tracks: its episodes live ``min_survival_s`` [s] on average (or to their end,
    if shorter), and the ratio of every moving axis is ≥ ``min_ratio`` (forward speed, yaw rate), or, for a clip
    that moves on neither axis, it drifts below ``max_drift`` [m/s]."""
    if hold["survival_s"] < min(min_survival_s, hold["episode_s"]) - 1e-9:
        return False
    ratios = [hold[k] for k in ("speed_ratio", "yaw_ratio") if hold[k] == hold[k]]
    if ratios:
        return bool(min(ratios) >= min_ratio)
    return bool(hold["drift_speed"] <= max_drift)
