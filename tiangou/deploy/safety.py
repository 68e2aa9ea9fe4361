"""The agent's safety layer: every command it sends passes here.

A command is either **active** (PD gains kp, kd towards ``q_des``) or **damping** (kp 0, a small kd,
``q_des`` = the measured pose clamped to the limits). An active command satisfies, per joint, with
``q``/``qd`` the latest measured state and ``prev`` the previous active target:

1. joint limits: ``lower ≤ q_des ≤ upper``;
2. torque: ``kp |q_des − q| ≤ torque_limit`` — the torque the PD's position term could command, kept
   within the limit by limiting the target error to torque_limit / kp (0.19 rad for Tiangou's peak torque
   at kp 300). The damping term
   ``−kd qd`` only opposes motion, so it is not part of the bound (a bound on ``kp e − kd qd`` would
   shift the allowed targets by ``kd qd / kp``, 0.3 rad at 10 rad/s, and fight every fast stride);
3. rate: ``|q_des − prev| ≤ max_target_rate · dt``.

The limits are the robot's (:class:`tiangou.robots.safety.SafetyLimits`, ``safety`` in
``conf/robots/<robot>.yaml``), as the robot agent resolves them. The three are intervals per joint;
the target is clipped into their intersection. Where they do not intersect (a joint far outside its
limits, or a state that jumped), no active command is safe and the layer damps. It also damps on a NaN or inf anywhere in the state or the target, when the state is
stale (the watchdog) and when stopped; after damping, the rate limit restarts from the measured pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiangou.sim.actions import safe_target_window


@dataclass
class Command:
    """What goes to the bridge, platform order: ``q_des`` [rad], ``kp``, ``kd`` (12,); ``mode`` and why."""

    q_des: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    mode: str  # "active" or "damping"
    reason: str = ""


class SafetyLayer:
    """Limits of one robot (see module docstring); ``lower``/``upper`` (12,) [rad], gains scalars."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, kp: float, kd: float, torque_limit: float,
                 max_target_rate: float, dt: float, damping_kd: float):
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.kp, self.kd = float(kp), float(kd)
        self.torque_limit = float(torque_limit)
        self.max_step = float(max_target_rate) * float(dt)
        self.damping_kd = float(damping_kd)
        self.prev: np.ndarray | None = None

    def damping(self, q: np.ndarray | None, reason: str) -> Command:
        """kp 0, small kd; q_des the measured pose within the limits (the bridge ignores it at kp 0)."""
        self.prev = None
        base = np.asarray(q, float) if q is not None and np.all(np.isfinite(q)) else 0.5 * (self.lower + self.upper)
        q_des = np.clip(base, self.lower, self.upper)
        return Command(q_des, np.zeros(12), np.full(12, self.damping_kd), "damping", reason)

    def window(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The per-joint interval an active target must lie in (:func:`tiangou.sim.actions.safe_target_window`)."""
        return safe_target_window(q, self.prev, self.lower, self.upper, self.torque_limit / self.kp, self.max_step)

    def command(self, target: np.ndarray, q: np.ndarray, qd: np.ndarray) -> Command:
        """The safe command for a desired ``target`` (12,) given the measured ``q``, ``qd``."""
        target, q, qd = (np.asarray(a, float) for a in (target, q, qd))
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            return self.damping(None, "non-finite state")
        if not np.all(np.isfinite(target)):
            return self.damping(q, "non-finite target")
        lo, hi = self.window(q, qd)
        if np.any(lo > hi):
            j = int(np.argmax(lo - hi))
            return self.damping(q, f"no safe target for joint {j} (limits, torque and rate do not intersect)")
        q_des = np.minimum(np.maximum(target, lo), hi)
        self.prev = q_des
        return Command(q_des, np.full(12, self.kp), np.full(12, self.kd), "active")

    def check(self, cmd: Command, q: np.ndarray, qd: np.ndarray, prev: np.ndarray | None, tol: float = 1e-9) -> list[str]:
        """Violations of the module's rules by ``cmd`` (empty when it is safe); for tests and the bench."""
        bad = []
        if not np.all(np.isfinite(cmd.q_des)):
            bad.append("non-finite q_des")
        if np.any(cmd.q_des < self.lower - tol) or np.any(cmd.q_des > self.upper + tol):
            bad.append("outside joint limits")
        if cmd.mode == "active":
            tau = cmd.kp * (cmd.q_des - q)
            if np.any(np.abs(tau) > self.torque_limit + 1e-6):
                bad.append(f"torque {np.max(np.abs(tau)):.2f} N·m over the limit")
            if prev is not None and np.any(np.abs(cmd.q_des - prev) > self.max_step + tol):
                bad.append("rate limit exceeded")
        elif np.any(cmd.kp != 0):
            bad.append("damping with kp != 0")
        return bad
