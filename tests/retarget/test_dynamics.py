"""Dynamic checks of retargeted clips: the quasi-static torque check and the zero-action hold."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.motion.clip import MotionClip
from tiangou.retarget import RetargetConfig, retarget
from tiangou.retarget.checks import failed_checks, physical_checks
from tiangou.retarget.config import DynamicsConfig
from tiangou.retarget.dynamics import closed_loop_check, torque_check, torque_demand
from tiangou.robots.kinematics import Kinematics
from tiangou.robots.load import load_capacity
from tiangou.sim.config import EnvConfig


def standing_clip(spec, seconds: float = 1.0, fps: float = 50.0) -> MotionClip:
    kin = Kinematics(spec)
    n = int(seconds * fps) + 1
    q = np.tile(spec.default_q, (n, 1))
    pos = np.tile([0.0, 0.0, kin.standing_height()], (n, 1))
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    return MotionClip(np.arange(n) / fps, pos, quat, q, kin.foot_positions(q, pos, quat), np.ones((n, 4), bool),
                      np.full(n, "Stand", object), spec.name)


def diagonal_clip(spec, seconds: float = 1.0, fps: float = 50.0) -> MotionClip:
    """Standing still on the FR and RL feet, the other two lifted 5 cm by bending their knees, put down for the
    last 5 frames (kinematically fine: feet above the ground, stance feet on it, joints within limits, the root
    at standing height)."""
    from tiangou.retarget.reference_gait import leg_ik

    clip = standing_clip(spec, seconds, fps)
    kin = Kinematics(spec)
    feet = kin.foot_positions(spec.default_q)[0]
    lifted = feet.copy()
    lifted[[1, 2], 2] += 0.05
    q = leg_ik(kin, lifted[None], spec.default_q[None])[0]
    clip.q[:-5] = q
    clip.foot_pos = kin.foot_positions(clip.q, clip.root_pos, clip.root_quat)
    clip.contacts[:-5] = [True, False, False, True]
    return clip


def test_standing_clip_needs_the_load_capacity_torques(tiangou_spec):
    clip = standing_clip(tiangou_spec)
    out = torque_check(tiangou_spec, clip)
    four = load_capacity(tiangou_spec)["stances"][0]
    assert out["torque_ratio_max_calf"] == pytest.approx(four["peak_calf_nm"] / 57.5, rel=1e-3)
    assert out["torque_within_limits"] and out["frames_over_limit"] == 0.0 and out["two_feet_or_fewer"] == 0.0
    assert "torque_within_limits" not in failed_checks(out)


def test_kinematically_fine_but_dynamically_infeasible_clip_fails_by_name(tiangou_spec):
    clip = diagonal_clip(tiangou_spec)
    kin = physical_checks(tiangou_spec, clip.foot_pos, clip.q, clip.root_pos, Kinematics(tiangou_spec).standing_height(),
                          contacts=clip.contacts)
    assert kin["passed"], kin
    out = {**kin, **torque_check(tiangou_spec, clip)}
    assert failed_checks(out) == ["torque_within_limits"]
    assert out["torque_ratio_p95_calf"] > 1.2 and out["frames_over_limit"] > 0.8 and out["two_feet_or_fewer"] > 0.8
    assert out["transmission_needed_calf"] == pytest.approx(out["torque_ratio_p95_calf"])
    # the same clip under a geared knee reading passes, and says which reading it was measured under
    geared = torque_check(tiangou_spec, clip, DynamicsConfig(transmission=(1.0, 1.0, 2.0)))
    assert geared["torque_within_limits"] and "2" in geared["actuator_reading"]


def test_vertical_acceleration_adds_to_the_weight(tiangou_spec):
    clip = standing_clip(tiangou_spec, seconds=2.0, fps=100.0)
    still = torque_demand(tiangou_spec, clip)["torques"]
    shifted = clip.t * 0  # a body bobbing 2 cm at 2 Hz, feet fixed: only the acceleration changes
    shifted = 0.02 * np.sin(2 * np.pi * 2.0 * clip.t)
    clip.root_pos[:, 2] += shifted
    bob = torque_demand(tiangou_spec, clip, DynamicsConfig(accel_window_s=0.0))["torques"]
    peak = 1 + 0.02 * (2 * np.pi * 2.0) ** 2 / 9.81  # |a| max / g
    assert np.abs(bob[:, 2]).max() / np.abs(still[:, 2]).max() == pytest.approx(peak, rel=0.02)


def test_zero_action_hold_of_a_standing_clip_tracks(tiangou_spec):
    clip = standing_clip(tiangou_spec, seconds=2.0)
    cfg = DynamicsConfig(closed_loop={"starts": 2, "seconds": 1.0})
    out = closed_loop_check(clip, EnvConfig(loop={"mode": "none"}), cfg)
    assert out["zero_action_tracks"] and out["zero_action_survival_s"] == pytest.approx(1.0, abs=0.05)
    assert out["zero_action_drift_speed"] < 0.05 and np.isnan(out["zero_action_speed_ratio"])


def test_retarget_reports_dynamic_checks_and_ablation_row(go1, tiangou_spec, trot):
    from tiangou.retarget.ablation import DYNAMIC_COLUMNS, cell_row

    res = retarget(trot, go1, tiangou_spec, RetargetConfig(), "car")
    for name in ("torque_ratio_p95_calf", "frames_over_limit", "torque_within_limits", "actuator_reading"):
        assert name in res.checks
    row = cell_row("Trot", res)
    assert {c for c in DYNAMIC_COLUMNS if not c.startswith("zero_action")} <= set(row)
    assert "dynamic_checks_passed" in row
    off = retarget(trot, go1, tiangou_spec, RetargetConfig(dynamics={"enabled": False}), "car")
    assert "torque_within_limits" not in off.checks
