"""The pipeline: Eq. 2 on a known pose, Algorithm 1's order, the components' effects end to end,
physical checks, and an A1 motion in motion_imitation format."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tiangou.errors import ConfigError, DataError
from tiangou.motion.clip import MotionClip
from tiangou.retarget import STEPS, RetargetConfig, retarget
from tiangou.retarget.markers import clip_markers
from tiangou.retarget.root_pose import root_pose
from tiangou.retarget.sources import read_motion_imitation
from tiangou.robots import Kinematics, load_robot


def _standing(spec, n=5, yaw=0.3, pitch=0.0):
    kin = Kinematics(spec)
    half = np.array([np.sin(pitch / 2) * -np.sin(yaw / 2), np.sin(pitch / 2) * np.cos(yaw / 2),
                     np.cos(pitch / 2) * np.sin(yaw / 2), np.cos(pitch / 2) * np.cos(yaw / 2)])
    pos = np.tile([0.3, -0.2, kin.standing_height()], (n, 1))
    quat = np.tile(half / np.linalg.norm(half), (n, 1))
    q = np.tile(spec.default_q, (n, 1))
    feet = kin.foot_positions(q, pos, quat)
    return MotionClip(np.arange(n) * 0.02, pos, quat, q, feet, np.ones((n, 4), bool), np.full(n, "Stand"), spec.name)


def test_root_pose_eq2_recovers_a_known_base_pose(go1):
    clip = _standing(go1, yaw=0.7, pitch=0.1)
    pos, quat = root_pose(clip_markers(clip, Kinematics(go1)))
    np.testing.assert_allclose(np.abs(np.sum(quat * clip.root_quat, axis=1)), 1.0, atol=1e-9)
    from tiangou.transforms import quat_to_matrix

    head_half = 0.5 * (go1.body_markers[0] + go1.body_markers[1])
    np.testing.assert_allclose(pos, clip.root_pos + quat_to_matrix(clip.root_quat) @ head_half, atol=1e-12)


def test_standing_source_maps_onto_standing_target(go1, tiangou_spec):
    res = retarget(_standing(go1), go1, tiangou_spec, variant="ik")
    np.testing.assert_allclose(res.clip.q, np.tile(tiangou_spec.default_q, (5, 1)), atol=1e-4)
    np.testing.assert_allclose(res.clip.root_pos[:, 2], 0.50, atol=1e-3)
    np.testing.assert_allclose(res.clip.foot_pos[..., 2], tiangou_spec.foot_radius, atol=1e-4)
    assert res.checks["passed"]


def test_algorithm1_order_and_baseline_steps(trot, go1, tiangou_spec):
    car = retarget(trot.slice(0, 3), go1, tiangou_spec, variant="car")
    assert car.trace == list(STEPS)
    ik = retarget(trot.slice(0, 3), go1, tiangou_spec, variant="ik")
    assert ik.trace == ["root_pose", "foot_targets", "ik", "clip", "assemble"]


def test_result_clip_is_a_tiangou_clip_that_passes_checks(trot, go1, tiangou_spec):
    res = retarget(trot, go1, tiangou_spec)
    c = res.clip
    assert c.robot == "tiangou" and c.q.shape == (len(trot), 12) and c.foot_pos.shape == (len(trot), 4, 3)
    assert c.meta["variant"] == "car" and c.meta["source_robot"] == "go1"
    np.testing.assert_array_equal(c.contacts, trot.contacts)
    np.testing.assert_allclose(c.foot_pos, Kinematics(tiangou_spec).foot_positions(c.q, c.root_pos, c.root_quat))
    assert res.checks["passed"], res.checks
    assert set(res.metrics) >= {"ee_pos_l2", "ee_pos_l2_raw", "joint_vel_l2", "joint_vel_l2_peak", "foot_slip"}


def test_ik_baseline_reaches_reachable_targets(trot, go1, tiangou_spec):
    res = retarget(trot, go1, tiangou_spec, variant="ik")
    assert res.metrics["ee_pos_l2"] < 1e-4  # enough iterations: not PyBullet's default ~1 cm


def test_contact_consistency_keeps_a_drifting_stance_foot_put(drifting_trot, go1, tiangou_spec):
    cfg = RetargetConfig(components={"joint_lowpass": False, "root_smoothing": False})
    with_cc = retarget(drifting_trot, go1, tiangou_spec, cfg, variant="car")
    without = retarget(drifting_trot, go1, tiangou_spec, cfg, variant="car-cc")
    # the source's stance feet slide 0.1 m/s; under CC the target's stay put
    assert with_cc.metrics["foot_slip"] < 0.05 * without.metrics["foot_slip"]
    assert without.metrics["foot_slip"] > 0.05


def test_joint_lowpass_smooths_and_lags(trot, go1, tiangou_spec):
    on = retarget(trot, go1, tiangou_spec, variant="car")
    off = retarget(trot, go1, tiangou_spec, variant="car-jl")
    assert on.metrics["joint_vel_l2_peak"] < 0.7 * off.metrics["joint_vel_l2_peak"]
    assert on.metrics["ee_pos_l2"] > off.metrics["ee_pos_l2"]  # the price: the filtered feet lag


def test_unknown_variant_is_a_config_error(trot, go1, tiangou_spec):
    with pytest.raises(ConfigError, match="unknown variant"):
        retarget(trot, go1, tiangou_spec, variant="car-xx")


def test_a1_motion_imitation_file_retargets(tmp_path, tiangou_spec):
    a1 = load_robot("a1")
    kin = Kinematics(a1)
    frames = []
    for i in range(30):  # the A1 rocks its legs while walking forward
        q = a1.default_q + 0.15 * np.sin(2 * np.pi * i / 15 + np.repeat([0, np.pi, np.pi, 0], 3)) * np.tile([0, 1, -0.5], 4)
        frames.append([0.01 * i, 0.0, kin.standing_height(), 0.0, 0.0, 0.0, 1.0, *q])
    path = tmp_path / "a1_walk.json"
    path.write_text(json.dumps({"LoopMode": "Wrap", "FrameDuration": 0.02, "EnableCycleOffsetPosition": True,
                                "EnableCycleOffsetRotation": False, "Frames": frames}))
    clip = read_motion_imitation(path, a1)
    assert clip.robot == "a1" and len(clip) == 30 and clip.dt == pytest.approx(0.02)
    res = retarget(clip, a1, tiangou_spec)
    assert res.clip.robot == "tiangou" and res.checks["passed"], res.checks
    assert res.metrics["ee_pos_l2_raw"] < 0.05


def test_motion_imitation_errors_name_the_row(tmp_path):
    a1 = load_robot("a1")
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"FrameDuration": 0.02, "Frames": [[0.0] * 19, [0.0] * 18]}))
    with pytest.raises(DataError, match="row 1"):
        read_motion_imitation(path, a1)


def test_retarget_section_loads_with_overrides():
    from tiangou.config import load_config

    cfg = load_config(None, ["retarget.eta=0.2", "retarget.components.contact_consistency=false"])
    assert cfg.retarget.eta == 0.2 and cfg.retarget.alpha == 0.18 and cfg.retarget.contact_eps == 0.03
    assert not cfg.retarget.components_of("car").contact_consistency
    assert not any(cfg.retarget.components_of("ik").model_dump().values())
    assert cfg.retarget.ablation.gaits == ["Pace", "Trot", "Bound", "Canter", "Turn Left", "Turn Right"]
    with pytest.raises(ConfigError, match="retarget.alpha"):
        load_config(None, ["retarget.alpha=2"]).section("retarget")
