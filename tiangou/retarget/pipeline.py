"""The retargeting pipeline in Algorithm 1's order, for any source and target RobotSpec.

Per frame t (each component applied only when its switch is on):

1. original root pose from the source markers (Eq. 2)
2. root smoothing (Eq. 9)                                    — RS
3. per foot: the Eq. 3 target from the target's hips
4. hybrid Z-mapping (Eq. 8)                                  — HZ
5. contact consistency (Eq. 7)                               — CC
6. IK from the rest pose: default pose, or q_t−1 (warm start) — WS
7. joint low-pass filter (Eq. 10) + soft clip                — JL
8. hard clip to the joint limits (always: a clip must respect them)
9. assemble the frame, update the states

The baseline ``ik`` variant is steps 1, 3, 6 (from the default rest pose every frame) and 8.
How each component reads its equation (``retarget.rs/jl/cc/hz``) and which IK solves step 6
(``retarget.ik.backend``) are options: see docs/retarget_readings.md.
Stance for HZ and CC is the source foot's height below ``contact_eps``; the metrics' foot slip
uses the source clip's own contact flags (see :mod:`tiangou.retarget.metrics`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from tiangou.motion.clip import MotionClip
from tiangou.retarget.checks import physical_checks
from tiangou.retarget.config import Components, RetargetConfig
from tiangou.retarget.contact_consistency import ContactConsistency
from tiangou.retarget.feasibility import (
    pivot_correction,
    posture_raise,
    speed_factor,
    stance_warp,
    time_stretch,
)
from tiangou.retarget.foot_targets import LegMapping, foot_targets
from tiangou.retarget.hybrid_z import HybridZ
from tiangou.retarget.ik import BulletIK
from tiangou.retarget.joint_filter import JointLowPass, soft_clip
from tiangou.retarget.markers import CENTRE, clip_markers, hips, toes
from tiangou.retarget.metrics import retarget_metrics, slip_contact_set
from tiangou.retarget.root_pose import root_point, root_pose, target_base
from tiangou.retarget.root_smoothing import RootSmoothing
from tiangou.robots.kinematics import Kinematics, urdf_base_quat
from tiangou.robots.spec import RobotSpec
from tiangou.transforms import quat_to_matrix

#: the steps in the order they run within a frame (Algorithm 1); tests check the order is kept
STEPS: tuple[str, ...] = ("root_pose", "root_smoothing", "foot_targets", "hybrid_z", "contact_consistency",
                          "ik", "joint_lowpass", "clip", "assemble")


@dataclass
class RetargetResult:
    """A retargeted clip with what it took to make it.

    clip: the target MotionClip (root pose, q (T, 12), foot_pos from target FK, source contacts);
    targets: the foot targets given to the IK (T, 4, 3) [m]; raw_targets: Eq. 3 targets (T, 4, 3);
    q_ik: IK solutions before filtering (T, 12) [rad]; metrics: see :mod:`tiangou.retarget.metrics`;
    checks: see :func:`tiangou.retarget.checks.physical_checks` (with the torque check of
    :mod:`tiangou.retarget.dynamics` when ``retarget.dynamics.enabled``); trace: step names of frame 0 in order;
    feasibility: what ``retarget.feasibility`` and ``root_anchor`` changed (speed factor, body raise and stance
    height [m], stance duty, root anchor).
    """

    clip: MotionClip
    variant: str
    components: Components
    targets: np.ndarray
    raw_targets: np.ndarray
    q_ik: np.ndarray
    metrics: dict[str, float]
    checks: dict[str, Any]
    trace: list[str] = field(default_factory=list)
    feasibility: dict[str, Any] = field(default_factory=dict)


def retarget(clip: MotionClip, source: RobotSpec, target: RobotSpec, cfg: RetargetConfig | None = None,
             variant: str = "car") -> RetargetResult:
    """Map ``clip`` (motion of ``source``) onto ``target`` with the components of ``variant``."""
    cfg = cfg or RetargetConfig()
    comp = cfg.components_of(variant)
    if cfg.frame_stride > 1:
        clip = MotionClip(*_strided(clip, cfg.frame_stride))
    fe = cfg.feasibility
    factor = speed_factor(clip, target, fe.speed)
    clip = time_stretch(clip, factor)
    src_kin, tar_kin = Kinematics(source), Kinematics(target)
    mapping = LegMapping.between(src_kin, tar_kin, cfg.leg_scale)
    lift = posture_raise(target, fe.posture)
    if lift:  # the body higher, the feet where they were: Eq. 3's offset drops by as much
        mapping = replace(mapping, height_offset=mapping.height_offset + lift,
                          offset=mapping.offset - np.array([0.0, 0.0, lift]))
    inset = fe.posture.inset_m if fe.posture.enabled else 0.0
    if inset:  # the feet towards the midline: each leg's lateral offset shrinks by as much
        shift = np.zeros_like(mapping.offset)
        shift[:, 1] = -np.sign(mapping.target_hips[:, 1]) * inset
        mapping = replace(mapping, offset=mapping.offset + shift)
    centred = cfg.root_anchor == "centre"
    tar_point = target.body_markers[0] if centred else root_point(target)
    feasibility = {"speed_factor": factor, "raise_m": lift, "stance_height_m": tar_kin.standing_height() + lift,
                   "inset_m": fe.posture.inset_m if fe.posture.enabled else 0.0,
                   "duty": fe.timing.duty if fe.timing.enabled else None, "root_anchor": cfg.root_anchor}
    n = len(clip)
    trace: list[str] = []  # the steps of frame 0, in the order they ran

    def mark(step: str) -> None:
        if t == 0:
            trace.append(step)

    start = time.perf_counter()
    markers = clip_markers(clip, src_kin)
    raw_pos, raw_quat = root_pose(markers)
    if fe.pivot.enabled:  # the whole source shifted so that a turn's centre stays put on average
        shift = pivot_correction(markers[:, CENTRE], raw_quat, clip.t, fe.pivot.min_yaw_rate, fe.pivot.window_s)
        markers = markers + shift[:, None, :]
        raw_pos = raw_pos + shift
        feasibility["pivot_shift_m"] = float(np.linalg.norm(shift[-1]))
    if centred:  # the source's centre marker is the point the target's centre sits on
        raw_pos = markers[:, CENTRE].copy()
    src_toes, src_hips = toes(markers), hips(markers)
    stance_all = src_toes[..., 2] < cfg.contact_eps
    contacts = clip.contacts.copy()
    if fe.timing.enabled:
        src_toes, stance_all = stance_warp(src_toes, stance_all, fe.timing.duty)
        contacts = stance_all.copy()
    rs = RootSmoothing(cfg.alpha, cfg.beta, cfg.rs.weight)
    hz = HybridZ(mapping.source_ground, mapping.target_ground, cfg.hz.mode)
    cc = ContactConsistency(cfg.cc.reference)
    jl = JointLowPass(cfg.eta, cfg.jl.weight)
    prev_fk: np.ndarray | None = None  # last frame's FK feet, for cc.reference = previous_fk
    base_pos, base_quat = np.empty((n, 3)), np.empty((n, 4))
    targets, raw_targets = np.empty((n, 4, 3)), np.empty((n, 4, 3))
    q_ik, q_out = np.empty((n, 12)), np.empty((n, 12))
    prev_q: np.ndarray | None = None
    t = 0
    with BulletIK(target, cfg.ik) as ik:
        for t in range(n):
            mark("root_pose")
            pos, quat = raw_pos[t], raw_quat[t]
            if comp.root_smoothing:
                mark("root_smoothing")
                pos, quat = rs.step(pos, quat)
            rot = quat_to_matrix(quat)
            bpos = target_base(pos, rot, tar_point, mapping.height_offset)
            mark("foot_targets")
            raw = foot_targets(mapping, bpos, rot, src_toes[t], src_hips[t])
            tgt = raw
            if comp.hybrid_z:
                mark("hybrid_z")
                tgt = hz.step(tgt, src_toes[t, :, 2], stance_all[t], src_hips[t, :, 2])
            if comp.contact_consistency:
                mark("contact_consistency")
                tgt = cc.step(tgt, stance_all[t], prev_fk)
            mark("ik")
            rest = prev_q if (comp.warm_start and prev_q is not None) else target.default_q
            uquat = urdf_base_quat(target, quat) if target.has_base_rotation else quat  # the URDF base's
            q_ik[t] = ik.solve(bpos, uquat, tgt, rest)
            q = q_ik[t]
            if comp.joint_lowpass:
                mark("joint_lowpass")
                q = soft_clip(jl.step(q), target.q_lower, target.q_upper, cfg.soft_clip_margin)
            mark("clip")
            q = np.clip(q, target.q_lower, target.q_upper)
            mark("assemble")
            jl.q = q.copy()  # the filter's state is the frame as assembled (Algorithm 1, step 12)
            base_pos[t], base_quat[t], targets[t], raw_targets[t], q_out[t] = bpos, uquat, tgt, raw, q
            prev_q = q
            if comp.contact_consistency and cfg.cc.reference == "previous_fk":
                prev_fk = ik.foot_positions(bpos, uquat, q)
    seconds = time.perf_counter() - start
    feet = tar_kin.foot_positions(q_out, base_pos, base_quat)
    meta = {**clip.meta, "source_robot": source.name, "variant": variant, "components": comp.model_dump()}
    if any(v not in (None, 0.0, 1.0, "root_point") for v in (factor, lift, feasibility["duty"], cfg.root_anchor)):
        meta["feasibility"] = feasibility
    out = MotionClip(clip.t.copy(), base_pos, base_quat, q_out, feet, contacts, clip.gait.copy(), target.name, meta)
    paper_contacts = slip_contact_set(cfg.metrics.slip_contact, stance_all, feet, target.foot_radius,
                                      cfg.contact_eps, contacts)
    metrics = retarget_metrics(feet, targets, raw_targets, q_out, contacts, clip.dt or 1.0, seconds,
                               paper_contacts)
    checks = physical_checks(target, feet, q_out, base_pos, tar_kin.standing_height() + lift, cfg.checks, contacts,
                             clip.dt)
    if cfg.dynamics.enabled:
        from tiangou.retarget.dynamics import torque_check

        checks.update(torque_check(target, out, cfg.dynamics))
    return RetargetResult(out, variant, comp, targets, raw_targets, q_ik, metrics, checks, trace, feasibility)


def _strided(clip: MotionClip, k: int) -> tuple:
    s = slice(None, None, k)
    return (clip.t[s], clip.root_pos[s], clip.root_quat[s], clip.q[s], clip.foot_pos[s], clip.contacts[s],
            clip.gait[s], clip.robot, dict(clip.meta))
