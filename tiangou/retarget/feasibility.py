"""Feasibility-aware retargeting: timing, posture and speed changes that bring a clip within the actuators.

Beyond the paper (CAR as printed has none of them; ``retarget.feasibility``, all off by default, and the
preset ``feasible`` turns on what works; docs/feasibility.md):

- **timing** (:func:`stance_warp`): per foot, each gait cycle (touchdown to next touchdown) is re-timed so
  the stance covers ``duty`` of it: the stance is played slower and the swing faster, touchdowns stay where
  they are (so the feet's touchdown order and the cycle's duration are kept) and the root trajectory is
  untouched. More feet carry the load at any time.
- **posture** (:func:`posture_raise`): the target base rises by ``raise_m`` (the feet stay on the ground:
  Eq. 3's offset drops by as much), straightening the legs and shortening the knee's lever; ``auto`` takes
  the smallest raise whose 2-leg static torques are within ``max_ratio``.
- **speed** (:func:`speed_factor`, :func:`time_stretch`): the source plays slower (its positions unchanged,
  its velocities × factor) when its mean speed is above a cap or a Froude number.
"""

from __future__ import annotations

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.retarget.config import PostureConfig, SpeedConfig
from tiangou.robots.kinematics import Kinematics, leg_length
from tiangou.robots.load import G, mass_model, stance_torques
from tiangou.robots.spec import RobotSpec

#: the 2-leg stances the posture is sized for (the trot's diagonals)
DIAGONALS = ((0, 3), (1, 2))


def touchdowns(stance: np.ndarray) -> np.ndarray:
    """Frames where a foot's stance starts (a rising edge of ``stance`` (T,) bool)."""
    s = np.asarray(stance, dtype=bool)
    return np.flatnonzero(s[1:] & ~s[:-1]) + 1


def stance_warp(toes: np.ndarray, stance: np.ndarray, duty: float) -> tuple[np.ndarray, np.ndarray]:
    """Re-time each foot's cycles so stance covers ``duty`` of each (see module docstring).

    toes (T, 4, 3) [m]: the source feet; stance (T, 4) bool. Returns the warped feet and stance. Only whole
    cycles between two touchdowns are warped; a stance already longer than ``duty`` is kept as it is.
    """
    toes = np.asarray(toes, dtype=float)
    out, flags = toes.copy(), np.asarray(stance, dtype=bool).copy()
    for f in range(toes.shape[1]):
        td = touchdowns(stance[:, f])
        for a, b in zip(td[:-1], td[1:], strict=True):
            cycle = b - a
            lift = a + int(np.argmin(stance[a:b, f])) if not stance[a:b, f].all() else b
            old_stance, new_stance = lift - a, max(lift - a, int(round(duty * cycle)))
            if new_stance == old_stance or new_stance >= cycle:
                continue
            k = np.arange(cycle)
            src = np.where(k < new_stance, k * old_stance / new_stance,
                           old_stance + (k - new_stance) * (cycle - old_stance) / (cycle - new_stance))
            i0 = np.floor(src).astype(int)
            w = (src - i0)[:, None]
            seg = toes[a:b + 1, f]
            out[a:b, f] = seg[i0] * (1 - w) + seg[np.minimum(i0 + 1, cycle)] * w
            flags[a:b, f] = k < new_stance
    return out, flags


def raised_pose(spec: RobotSpec, raise_m: float, inset_m: float = 0.0) -> np.ndarray:
    """Joint angles (12,) with every foot ``raise_m`` further below the body than at the default pose (the body
    that much higher over the same footholds) and ``inset_m`` closer to the midline (Newton per leg, on the thigh
    and calf only when there is no inset)."""
    kin = Kinematics(spec)
    q = spec.default_q.copy()
    feet = kin.foot_positions(q)[0]
    goal = feet - np.array([0.0, 0.0, raise_m])
    goal[:, 1] -= np.sign(feet[:, 1]) * inset_m
    rows, cols = ([0, 1, 2], [0, 1, 2]) if inset_m else ([0, 2], [1, 2])
    for _ in range(50):
        err = goal - kin.foot_positions(q)[0]
        if np.abs(err).max() < 1e-7:
            break
        jac = kin.foot_jacobian(q)[0]
        for leg in range(4):
            j = jac[leg][rows][:, cols]
            q[3 * leg + np.array(cols)] += np.linalg.lstsq(j, err[leg, rows], rcond=None)[0]
        q = np.clip(q, spec.q_lower, spec.q_upper)
    return q


def stand_pose(spec: RobotSpec, clips: list[MotionClip]) -> np.ndarray | None:
    """The pose (12,) to stand in before a policy trained on ``clips`` takes over: the raised and inset posture
    their retargeting used (``meta["feasibility"]``, the largest of the clips), None for clips made without a
    posture change (the default pose)."""
    raises = [c.meta.get("feasibility", {}) for c in clips]
    lift = max((float(f.get("raise_m") or 0.0) for f in raises), default=0.0)
    inset = max((float(f.get("inset_m") or 0.0) for f in raises), default=0.0)
    if not lift and not inset:
        return None
    return raised_pose(spec, lift, inset)


def diagonal_ratio(spec: RobotSpec, q: np.ndarray, payload_kg: float = 0.0) -> float:
    """The largest |torque| / limit of the thigh and calf joints holding the robot statically on either
    diagonal pair of feet at joint angles ``q`` (12,)."""
    model = mass_model(spec)
    mass = model.mass + payload_kg
    com = model.mass * model.com / mass
    worst = 0.0
    for legs in DIAGONALS:
        tau = stance_torques(spec, legs, mass, com, q)["torques"].reshape(4, 3)[:, 1:]
        worst = max(worst, float(np.max(np.abs(tau) / spec.torque_limits.reshape(4, 3)[:, 1:])))
    return worst


def posture_raise(spec: RobotSpec, cfg: PostureConfig, payload_kg: float = 0.0) -> float:
    """The raise [m] of the body: ``cfg.raise_m``, or under ``auto`` the smallest multiple of 1 cm up to
    ``cfg.max_raise_m`` whose 2-leg static thigh/calf ratio (:func:`diagonal_ratio`) is ≤ ``cfg.max_ratio``
    (the cap when none is)."""
    if not cfg.enabled:
        return 0.0
    if cfg.raise_m != "auto":
        return float(cfg.raise_m)
    steps = int(round(cfg.max_raise_m / 0.01))
    for k in range(steps + 1):
        r = 0.01 * k
        if diagonal_ratio(spec, raised_pose(spec, r), payload_kg) <= cfg.max_ratio:
            return r
    return 0.01 * steps


def pivot_correction(centre: np.ndarray, quat: np.ndarray, t: np.ndarray, min_yaw_rate: float = 0.3,
                     window_s: float = 1.0) -> np.ndarray:
    """The translation (T, 3) [m] that makes a turn pivot about the body centre: minus the integral of the
    centre's drift, its heading-frame velocity (vx, vy) averaged over ``window_s`` [s] around each frame and
    turned back with the body's heading. What is left is the within-cycle sway. Zero for a clip whose mean yaw
    rate is below ``min_yaw_rate`` [rad/s] (it is not a turn) or that has fewer than 3 frames.

    centre (T, 3): the source's centre marker; quat (T, 4): its root orientation; t (T,) [s]."""
    from tiangou.retarget.dynamics import moving_average
    from tiangou.transforms import to_heading, yaw_of

    n = len(t)
    if n < 3:
        return np.zeros((n, 3))
    yaw = np.unwrap(yaw_of(quat))
    duration = t[-1] - t[0]
    if duration <= 0 or abs(yaw[-1] - yaw[0]) / duration < min_yaw_rate:
        return np.zeros((n, 3))
    heading = to_heading(np.gradient(centre[:, :2], t, axis=0), yaw)
    heading = moving_average(heading, max(1, int(round(window_s / (duration / (n - 1))))))
    drift = to_heading(heading, -yaw)  # back in the world (T, 2)
    steps = 0.5 * (drift[1:] + drift[:-1]) * np.diff(t)[:, None]
    out = np.zeros((n, 3))
    out[1:, :2] = -np.cumsum(steps, axis=0)
    return out


def mean_speed(clip: MotionClip) -> float:
    """The clip's mean horizontal speed [m/s]: its net root displacement over its duration."""
    if len(clip) < 2 or clip.duration <= 0:
        return 0.0
    return float(np.linalg.norm(clip.root_pos[-1, :2] - clip.root_pos[0, :2]) / clip.duration)


def speed_factor(clip: MotionClip, target: RobotSpec, cfg: SpeedConfig) -> float:
    """The playback speed factor (≤ 1) that ``cfg`` asks of ``clip`` on robot ``target``."""
    if cfg.mode == "none":
        return 1.0
    if cfg.mode == "scale":
        return float(cfg.factor)
    v = mean_speed(clip)
    cap = cfg.max_speed if cfg.mode == "cap" else float(np.sqrt(cfg.max_froude * G * leg_length(target)))
    return 1.0 if v <= cap else cap / v


def time_stretch(clip: MotionClip, factor: float) -> MotionClip:
    """``clip`` played at ``factor`` of its speed (its time axis × 1/factor), resampled at its own rate."""
    if factor >= 1.0 - 1e-12:
        return clip
    from tiangou.motion.resample import resample

    fps = clip.fps
    slow = MotionClip(clip.t[0] + (clip.t - clip.t[0]) / factor, clip.root_pos, clip.root_quat, clip.q, clip.foot_pos,
                      clip.contacts, clip.gait, clip.robot, {**clip.meta, "speed_factor": float(factor)})
    return resample(slow, fps)
