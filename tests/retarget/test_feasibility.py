"""Feasibility-aware retargeting: stance timing, posture, speed and the turn's pivot."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.retarget import RetargetConfig, retarget
from tiangou.retarget.config import PostureConfig, SpeedConfig
from tiangou.retarget.feasibility import (
    diagonal_ratio,
    mean_speed,
    posture_raise,
    raised_pose,
    speed_factor,
    stance_warp,
    time_stretch,
    touchdowns,
)
from tiangou.retarget.reference_gait import reference_gait
from tiangou.sim.motion_table import resample


def _schedule(n: int = 200, period: int = 40, duty: float = 0.5, offsets=(0, 20, 20, 0)) -> np.ndarray:
    k = np.arange(n)
    return np.stack([((k - o) % period) < duty * period for o in offsets], axis=1)


def test_stance_warp_keeps_touchdowns_and_stretches_stance():
    stance = _schedule()
    toes = np.random.default_rng(0).normal(size=(len(stance), 4, 3))
    warped_toes, warped = stance_warp(toes, stance, 0.75)
    assert warped_toes.shape == toes.shape and warped.shape == stance.shape
    for f in range(4):
        np.testing.assert_array_equal(touchdowns(warped[:, f]), touchdowns(stance[:, f]))  # order and cycle kept
        td = touchdowns(stance[:, f])
        inner = slice(td[0], td[-1])
        assert warped[inner, f].mean() == pytest.approx(0.75, abs=0.01)
        # the foot is where the source foot was at touchdown, and at the end of the warped swing
        np.testing.assert_allclose(warped_toes[td, f], toes[td, f])
    order = sorted(range(4), key=lambda f: touchdowns(warped[:, f])[0])
    assert order == sorted(range(4), key=lambda f: touchdowns(stance[:, f])[0])
    assert (warped.sum(axis=1) >= 3).mean() > (stance.sum(axis=1) >= 3).mean()


def test_stance_warp_never_shortens_a_stance():
    stance = _schedule(duty=0.8)
    toes = np.zeros((len(stance), 4, 3))
    _, warped = stance_warp(toes, stance, 0.6)
    np.testing.assert_array_equal(warped, stance)


def test_posture_raise_brings_two_leg_stance_within_the_knees(tiangou_spec):
    assert diagonal_ratio(tiangou_spec, tiangou_spec.default_q) > 1.0  # 2 legs at 0.50 m: over 57.5 N·m
    r = posture_raise(tiangou_spec, PostureConfig(enabled=True, raise_m="auto", max_ratio=0.85, max_raise_m=0.12))
    assert 0.0 < r <= 0.12
    assert diagonal_ratio(tiangou_spec, raised_pose(tiangou_spec, r)) <= 0.85
    assert diagonal_ratio(tiangou_spec, raised_pose(tiangou_spec, r - 0.01)) > 0.85  # the smallest such raise
    assert posture_raise(tiangou_spec, PostureConfig(enabled=False)) == 0.0


def test_speed_cap_and_froude(go1, tiangou_spec):
    clip = reference_gait(go1, "Trot", seconds=1.0, rate=50.0, vx=0.8)
    assert speed_factor(clip, tiangou_spec, SpeedConfig(mode="cap", max_speed=0.4)) == pytest.approx(
        0.4 / mean_speed(clip))
    slow = time_stretch(clip, 0.5)
    assert mean_speed(slow) == pytest.approx(0.5 * mean_speed(clip), rel=0.02)
    assert slow.fps == pytest.approx(clip.fps) and slow.duration == pytest.approx(2 * clip.duration, abs=0.03)
    froude = speed_factor(clip, tiangou_spec, SpeedConfig(mode="froude", max_froude=0.05))
    assert froude * mean_speed(clip) == pytest.approx(np.sqrt(0.05 * 9.81 * 0.6), rel=1e-3)
    assert speed_factor(clip, tiangou_spec, SpeedConfig()) == 1.0


def _command(clip, trim: float = 0.3) -> np.ndarray:
    return resample(clip, 0.02, trim_start_s=trim)["command"].mean(axis=0)


@pytest.mark.parametrize("yaw_rate", [1.0, -1.0])
def test_turn_clips_command_a_turn_about_the_body(go1, tiangou_spec, yaw_rate):
    """A source turning at ±1 rad/s with a forward drift (as the MPC's turns have): as printed, the retargeted
    turn moves sideways (its pivot is ahead of the body); with the pivot fixed it commands (0, 0, ±1)."""
    src = reference_gait(go1, "Trot", seconds=2.0, rate=50.0, vx=0.12, yaw_rate=yaw_rate)
    printed = retarget(src, go1, tiangou_spec, RetargetConfig(dynamics={"enabled": False}), "car-jl").clip
    fixed_cfg = RetargetConfig(root_anchor="centre", feasibility={"pivot": {"enabled": True}},
                               dynamics={"enabled": False})
    fixed = retarget(src, go1, tiangou_spec, fixed_cfg, "car-jl").clip
    assert np.abs(_command(printed)[:2]).max() > 0.1
    np.testing.assert_allclose(_command(fixed), [0.0, 0.0, yaw_rate], atol=0.05)
    assert fixed.meta["feasibility"]["root_anchor"] == "centre"


def test_feasibility_options_are_recorded_and_keep_the_checks(go1, tiangou_spec, trot):
    cfg = RetargetConfig(feasibility={"timing": {"enabled": True, "duty": 0.7},
                                      "posture": {"enabled": True, "raise_m": 0.05}})
    res = retarget(trot, go1, tiangou_spec, cfg, "car-jl")
    assert res.checks["passed"], res.checks
    assert res.feasibility["raise_m"] == 0.05 and res.feasibility["stance_height_m"] == pytest.approx(0.55, abs=1e-3)
    assert res.clip.root_pos[:, 2].mean() > 0.53
    assert res.clip.contacts.mean() > trot.contacts.mean()


def test_inset_puts_the_feet_under_the_abduction_axes(go1, tiangou_spec):
    """Tiangou's feet stand 0.08 m outside its abduction axes: inset 0.08 brings them under, and the abduction
    torques of standing vanish."""
    from tiangou.retarget.dynamics import torque_check

    src = reference_gait(go1, "Trot", seconds=0.6, rate=50.0, vx=0.0, duty=0.99, swing_height=0.0)
    plain = retarget(src, go1, tiangou_spec, RetargetConfig(), "car-jl")
    inset = retarget(src, go1, tiangou_spec, RetargetConfig(feasibility={"posture": {"enabled": True, "raise_m": 0.0,
                                                                                     "inset_m": 0.08}}), "car-jl")
    feet_y = np.abs(inset.clip.foot_pos[:, :, 1] - inset.clip.root_pos[:, None, 1])
    np.testing.assert_allclose(feet_y.mean(axis=0), 0.25, atol=0.01)  # the abduction axes sit at y = ±0.25 m
    assert torque_check(tiangou_spec, inset.clip)["torque_ratio_p95_abduction"] < 0.05
    assert torque_check(tiangou_spec, plain.clip)["torque_ratio_p95_abduction"] > 0.25
    assert inset.feasibility["inset_m"] == 0.08


def test_a_body_raised_past_the_knees_reach_drags_the_stance_feet(go1, tiangou_spec):
    """At 0.9 m/s the stride's ends need the knee straighter than its limit once the body is 0.10 m up: the IK
    cannot reach the stance targets and the feet slide; the slip check (where set) fails the clip by name."""
    src = reference_gait(go1, "Trot", seconds=1.0, rate=50.0, vx=0.9)
    speeds = {}
    for lift in (0.05, 0.10):
        cfg = RetargetConfig(feasibility={"posture": {"enabled": True, "raise_m": lift}}, dynamics={"enabled": False},
                             checks={"max_stance_slip_speed": 0.02})
        res = retarget(src, go1, tiangou_spec, cfg, "car-jl")
        speeds[lift] = res.checks["stance_slip_speed_mps"]
        assert res.checks["passed"] is (lift == 0.05), res.checks
    assert speeds[0.05] < 1e-3 and speeds[0.10] > 0.05
    assert np.isclose(res.clip.q[:, 2::3].max(), tiangou_spec.q_upper[2])  # the 0.10 m clip: the knee at its stop
