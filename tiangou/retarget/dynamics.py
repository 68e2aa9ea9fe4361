"""Quasi-static torque check of a retargeted clip: can the target's actuators carry the motion?

Per frame t of a clip of the target robot:

1. the centre of mass c_t = p_base + R_t · c_body (the robot's centre of mass at its default pose,
   :func:`tiangou.robots.load.mass_model`; plus a payload at the base origin when asked) and its
   acceleration a_t by central differences, averaged over ``accel_window_s``;
2. the stance feet: the foot sphere within ``contact_eps`` of the ground (``stance: target_height``) or the
   clip's contact flags (``source_flags``);
3. the ground forces that carry F_t = m (a_t + g ẑ) with zero moment about c_t, shared by the stance QP
   (:func:`tiangou.robots.contact_forces.stance_forces`, friction pyramid μ);
4. the joint torques τ_t = −J(q_t)ᵀ R_tᵀ f_t per stance leg (massless legs) and their ratio |τ| / limit
   (the robot's joint limits: servo peak × transmission, :attr:`RobotSpec.torque_limits`).

Summaries: per joint kind (abduction, thigh, calf) the largest over the four legs of each joint's
50th/95th percentile and maximum ratio over the frames; the share of frames with any joint over its limit;
the share of frames on two feet or fewer, and without any (flight); the gear ratio per kind that would put
the p95 at the servo's limit. Angular momentum and the legs' own inertia are left out (quasi-static):
the figures are a floor under what the actuators need.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.retarget.config import DynamicsConfig
from tiangou.robots.contact_forces import leg_torques, stance_forces
from tiangou.robots.kinematics import Kinematics, body_quat
from tiangou.robots.load import G, mass_model
from tiangou.robots.spec import JOINT_KINDS, RobotSpec
from tiangou.transforms import quat_to_matrix


def moving_average(x: np.ndarray, frames: int) -> np.ndarray:
    """Centred moving average of ``x`` (T, k) over ``frames`` frames, the ends padded with the edge values."""
    if frames <= 1:
        return x
    kernel = np.ones(frames) / frames
    pad = frames // 2
    padded = np.pad(x, ((pad, frames - 1 - pad), (0, 0)), mode="edge")
    return np.stack([np.convolve(padded[:, k], kernel, mode="valid") for k in range(x.shape[1])], axis=1)


def stance_mask(spec: RobotSpec, clip: MotionClip, cfg: DynamicsConfig) -> np.ndarray:
    """Stance flags (T, 4) of the clip's feet under ``cfg.stance``."""
    if cfg.stance == "source_flags":
        return clip.contacts > 0.5
    return clip.foot_pos[..., 2] - spec.foot_radius <= cfg.contact_eps


def torque_demand(spec: RobotSpec, clip: MotionClip, cfg: DynamicsConfig | None = None,
                  payload_kg: float = 0.0) -> dict[str, np.ndarray]:
    """Per-frame joint torques (T, 12) [N·m], ratios to the limits (T, 12), stance (T, 4), the moment left
    unbalanced (T,) [N·m] and the force not carried (T,) [N] (see module docstring)."""
    cfg = cfg or DynamicsConfig()
    if cfg.transmission is not None:
        spec = spec.with_transmission(cfg.transmission)
    model = mass_model(spec)
    mass = model.mass + payload_kg
    com_body = model.mass * model.com / mass  # a payload at the base origin
    n = len(clip)
    rot = quat_to_matrix(body_quat(spec, clip.root_quat))  # (T, 3, 3) world from body
    com = clip.root_pos + np.einsum("tij,j->ti", rot, com_body)
    dt = clip.dt or 0.01
    acc = np.gradient(np.gradient(com, dt, axis=0), dt, axis=0) if n >= 3 else np.zeros_like(com)
    acc = moving_average(acc, max(1, int(round(cfg.accel_window_s / dt))))
    required = mass * (acc + np.array([0.0, 0.0, G]))
    stance = stance_mask(spec, clip, cfg)
    jac = Kinematics(spec).foot_jacobian(clip.q)  # (T, 4, 3, 3), body frame
    forces_body = np.zeros((n, 4, 3))
    tipping, missing = np.zeros(n), np.zeros(n)
    for t in range(n):
        legs = np.flatnonzero(stance[t])
        sol = stance_forces(clip.foot_pos[t, legs] - com[t], required[t], mu=cfg.mu)
        forces_body[t, legs] = sol.forces @ rot[t]  # Rᵀ f for each foot
        tipping[t] = np.linalg.norm(sol.moment_residual)
        missing[t] = np.linalg.norm(sol.force_residual)
    tau = leg_torques(jac, forces_body).reshape(n, 12)
    return {"torques": tau, "ratio": np.abs(tau) / spec.torque_limits, "stance": stance,
            "tipping_moment": tipping, "missing_force": missing, "weight": np.full(n, mass * G),
            "servo_limits": spec.servo_torque_limits, "reading": np.array(spec.actuator_reading)}


def torque_summary(demand: dict[str, np.ndarray], cfg: DynamicsConfig | None = None) -> dict[str, Any]:
    """The check's figures (see module docstring) and its verdict ``torque_within_limits``: every joint
    kind's p95 ratio ≤ ``cfg.max_torque_ratio_p95``."""
    cfg = cfg or DynamicsConfig()
    ratio = demand["ratio"]
    out: dict[str, Any] = {"actuator_reading": str(demand["reading"])}
    per_joint = {p: np.percentile(ratio, q, axis=0) for p, q in (("p50", 50), ("p95", 95))}
    per_joint["max"] = ratio.max(axis=0)
    for name, values in per_joint.items():
        by_kind = values.reshape(4, 3).max(axis=0)
        for kind, v in zip(JOINT_KINDS, by_kind, strict=True):
            out[f"torque_ratio_{name}_{kind}"] = float(v)
    servo = np.percentile(np.abs(demand["torques"]) / demand["servo_limits"], 95, axis=0).reshape(4, 3).max(axis=0)
    for kind, v in zip(JOINT_KINDS, servo, strict=True):
        out[f"transmission_needed_{kind}"] = float(v)
    feet = demand["stance"].sum(axis=1)
    out["frames_over_limit"] = float(np.mean((ratio > 1.0).any(axis=1)))
    out["two_feet_or_fewer"] = float(np.mean(feet <= 2))
    out["flight"] = float(np.mean(feet == 0))
    out["unsupported"] = float(np.mean(demand["missing_force"] > 0.1 * demand["weight"]))
    out["tipping_moment_median_nm"] = float(np.median(demand["tipping_moment"]))
    worst = max(out[f"torque_ratio_p95_{k}"] for k in JOINT_KINDS)
    out["torque_ratio_p95"] = float(worst)
    out["torque_within_limits"] = bool(worst <= cfg.max_torque_ratio_p95)
    return out


def torque_check(spec: RobotSpec, clip: MotionClip, cfg: DynamicsConfig | None = None,
                 payload_kg: float = 0.0) -> dict[str, Any]:
    """:func:`torque_summary` of :func:`torque_demand`."""
    return torque_summary(torque_demand(spec, clip, cfg, payload_kg), cfg)


#: the closed-loop figures a table row carries (prefixed ``zero_action_``)
HOLD_FIGURES = ("speed_ratio", "yaw_ratio", "drift_speed", "survival_s", "survival_fraction", "achieved_vx",
                "achieved_yaw_rate", "reference_vx", "reference_yaw_rate")


def closed_loop_check(clip: MotionClip, env_cfg: Any, cfg: DynamicsConfig | None = None, seed: int = 0) -> dict[str, Any]:
    """The zero-action hold of ``clip`` in the env section ``env_cfg`` (:func:`tiangou.sim.hold_check.zero_action_hold`)
    as ``zero_action_*`` figures and the check ``zero_action_tracks`` (:func:`tiangou.sim.hold_check.hold_verdict`);
    nothing (``{}``) when ``cfg.enabled`` or ``cfg.closed_loop.enabled`` is off."""
    cfg = cfg or DynamicsConfig()
    if not (cfg.enabled and cfg.closed_loop.enabled):
        return {}
    from tiangou.sim.config import EnvConfig
    from tiangou.sim.hold_check import hold_verdict, zero_action_hold

    env = env_cfg if isinstance(env_cfg, EnvConfig) else EnvConfig.model_validate(env_cfg)
    cl = cfg.closed_loop
    hold = zero_action_hold(clip, env, cl.starts, cl.seconds, seed)
    out: dict[str, Any] = {f"zero_action_{k}": hold[k] for k in HOLD_FIGURES}
    out["zero_action_endings"] = hold["endings"]
    out["zero_action_tracks"] = hold_verdict(hold, cl.min_ratio, cl.max_drift, cl.min_survival_s)
    return out
