"""Training options beyond the paper's episodes: the command-tracking term, heading termination, clip
switches within an episode, starts from rest and from Stand, the agent's leash, pushes and payloads."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.sim.batch import ImitationBatch
from tiangou.sim.config import CommandRewardConfig, EnvConfig
from tiangou.sim.reward import TERM_NAMES, command_kernel
from tiangou.transforms import yaw_of

COMMAND = slice(44, 47)  # the policy group's command block (tiangou.sim.observations)


@pytest.fixture(scope="module")
def stand(tiangou_spec):
    from tiangou.sim.reference import synthetic_trot_clip

    return synthetic_trot_clip(tiangou_spec, seconds=2.0, fps=50.0, speed=0.0)


def _cfg(**kw) -> EnvConfig:
    return EnvConfig.model_validate({"episode_seconds": 2.0, **kw})


def test_command_term_is_one_at_the_command_and_falls_off_it():
    c = CommandRewardConfig(weight=0.5, sigma_lin=0.25, sigma_yaw=0.25, yaw_share=0.5)
    cmd = np.array([[0.9, 0.0, 0.0], [0.9, 0.0, 0.0], [0.9, 0.0, 0.0], [0.0, 0.0, 1.0]])
    planar = np.array([[0.9, 0.0], [0.6, 0.0], [0.0, 0.0], [0.0, 0.0]])
    yaw = np.array([0.0, 0.0, 0.0, 0.2])
    r = command_kernel(c, cmd, planar, yaw)
    assert r[0] == pytest.approx(1.0)
    assert 1.0 > r[1] > r[2]  # falls off the command, monotonically
    assert r[2] == pytest.approx(0.5 * np.exp(-0.81 / 0.25) + 0.5)  # standing under 0.9 m/s: the speed half is gone
    assert r[3] == pytest.approx(0.5 + 0.5 * np.exp(-0.64 / 0.25))


def test_command_weight_blends_the_reward_and_zero_is_eq13(trot, tiangou_spec):
    paper = ImitationBatch([trot], 1, _cfg(), tiangou_spec, seed=0)
    blend = ImitationBatch([trot], 1, _cfg(reward={"command": {"weight": 0.4}}), tiangou_spec, seed=0)
    for b in (paper, blend):
        b.set_reference_state(0, 0, 20)
        b.worlds.set_base_state(0, b.worlds.pos[0] + [0.05, 0, 0], b.worlds.quat[0], [0.0, 0.0, 0.0])
    r0, t0 = paper.compute_reward()
    r1, t1 = blend.compute_reward()
    assert len(TERM_NAMES) == t0.shape[1] == 5
    eq13 = paper.cfg.reward
    assert r0[0] == pytest.approx(eq13.w_pose * t0[0, 0] + eq13.w_velocity * t0[0, 1] + eq13.w_root_pose * t0[0, 2]
                                  + eq13.w_root_velocity * t0[0, 3])
    assert np.allclose(t0, t1)
    assert r1[0] == pytest.approx(0.6 * r0[0] + 0.4 * t1[0, 4])
    assert t1[0, 4] < 0.9  # a robot standing still under a 0.5 m/s clip's command loses the speed kernel
    paper.close()
    blend.close()


def test_heading_termination_fires_and_is_off_by_default(trot, tiangou_spec):
    for limit, fires in ((None, False), (0.5, True)):
        b = ImitationBatch([trot], 1, _cfg(termination={"max_heading_error": limit, "max_root_distance": 5.0}),
                           tiangou_spec, seed=0)
        w = b.worlds
        turned = np.array([0.0, 0.0, np.sin(0.4), np.cos(0.4)])  # 0.8 rad of yaw off the reference
        w.set_base_state(0, w.pos[0], turned)
        w.read_state()
        b.step(np.zeros((1, 12)))
        assert bool(b.reasons[0, 3]) is fires
        b.close()


def test_a_switch_within_an_episode_changes_the_reference_and_the_command(trot, turn, tiangou_spec):
    cfg = _cfg(switch={"enabled": True, "interval_s": [0.2, 0.2]}, clip_sampling="uniform")
    b = ImitationBatch([trot, turn], 1, cfg, tiangou_spec, seed=3)
    clip0 = int(b.clip[0])
    assert np.allclose(b.obs[0, COMMAND], b.table.command[b.row[0]])
    before = b.reference_state()[0].copy()
    for _ in range(9):
        b.step(np.zeros((1, 12)))
    assert b.clip[0] == clip0  # 0.2 s = 10 control steps
    last = b.reference_state()[0].copy()
    b.step(np.zeros((1, 12)))
    assert b.clip[0] != clip0
    assert np.allclose(b.commands[0], b.table.clip_command[b.clip[0]])
    row = int(b.row[0])
    assert np.allclose(b.obs[0, COMMAND], b.table.command[row])  # the new clip's command in the observation
    assert not np.allclose(b.table.command[row], b.table.command[int(b.table.offsets[clip0])])
    # the new reference continues from the old one: the root moves by one step's worth, not a jump
    now = b.reference_state()[0]
    assert np.linalg.norm(now[24:26] - last[24:26]) < 0.05
    assert abs(float(yaw_of(now[27:31]) - yaw_of(last[27:31]))) < 0.05
    # at the phase-consistent frame: the new clip's pose is the nearest of its loop to the robot's
    t = b.table
    loop = t.offsets[b.clip[0]] + np.arange(t.loops[b.clip[0]])
    assert row in loop
    assert np.linalg.norm(before[24:26] - now[24:26]) > 0.0
    b.close()


def test_a_start_from_rest_has_zero_velocities(trot, tiangou_spec):
    b = ImitationBatch([trot], 3, _cfg(start={"rest": 1.0}), tiangou_spec, seed=0)
    w = b.worlds
    w.read_state()
    assert np.allclose(w.lin_vel, 0.0, atol=1e-6) and np.allclose(w.ang_vel, 0.0, atol=1e-6)
    assert np.allclose(w.dq, 0.0, atol=1e-6)
    moving = ImitationBatch([trot], 3, _cfg(), tiangou_spec, seed=0)
    moving.worlds.read_state()
    assert np.abs(moving.worlds.lin_vel[:, 0]).max() > 0.1  # RSI copies the reference's velocity
    b.close()
    moving.close()


def test_a_stand_start_begins_on_stand_and_switches_to_the_drawn_clip(stand, trot, tiangou_spec):
    cfg = _cfg(start={"stand": 1.0, "stand_s": [0.1, 0.1]}, clip_sampling="uniform")
    b = ImitationBatch([stand, trot], 4, cfg, tiangou_spec, seed=1)
    assert b.stand_clip == 0
    drawn = b.pending_clip.copy()
    started_on_stand = drawn >= 0
    assert started_on_stand.any() and np.all(b.clip[started_on_stand] == 0)
    for _ in range(5):
        b.step(np.zeros((4, 12)))
    assert np.all(b.clip[started_on_stand] == drawn[started_on_stand])
    with pytest.raises(ValueError, match="Stand clip"):
        ImitationBatch([trot], 1, cfg, tiangou_spec, seed=0)
    b.close()


@pytest.mark.parametrize("via_stand_s", [0.0, 0.1])
def test_a_reversal_switch_passes_through_stand_as_the_agent_does(stand, trot, tiangou_spec, via_stand_s):
    """env.switch.via_stand_s: forward to backward plays Stand for that long first; other switches are direct."""
    from tiangou.sim.motion_table import reverses
    from tiangou.sim.reference import synthetic_trot_clip

    back = synthetic_trot_clip(tiangou_spec, seconds=2.0, fps=50.0, speed=-0.5)
    cfg = _cfg(switch={"enabled": True, "interval_s": [1.0, 1.0], "via_stand_s": via_stand_s},
               clip_sampling="uniform")
    n, forward, backward = 16, 1, 2
    b = ImitationBatch([stand, trot, back], n, cfg, tiangou_spec, seed=0)
    assert reverses(b.table.clip_command[forward], b.table.clip_command[backward])
    assert not reverses(b.table.clip_command[forward], b.table.clip_command[0])  # Stand is no direction
    for i in range(n):
        b.set_reference_state(i, forward, 10)
    b.next_switch[:] = b.steps + 1
    b.step(np.zeros((n, 12)))
    pending = b.pending_clip.copy()
    if via_stand_s == 0:  # the default: every switch direct, no pending clip
        assert np.all(pending == -1) and set(b.clip.tolist()) == {0, backward}
        b.close()
        return
    passing = pending == backward
    assert passing.any() and (~passing).any()  # some drew the backward clip, the others Stand
    assert np.all(b.clip == 0)  # both went to Stand: the reversal through it, the others directly
    assert np.all(pending[~passing] == -1)
    assert np.all(b.next_switch[passing] == b.steps[passing] + 5)  # 0.1 s at 50 Hz, then the backward clip
    assert np.all(b.next_switch[~passing] == b.steps[~passing] + 50)  # a plain switch's interval
    for _ in range(5):
        b.step(np.zeros((n, 12)))
    assert np.all(b.clip[passing] == backward) and np.all(b.pending_clip == -1)
    assert np.allclose(b.obs[passing][:, COMMAND], b.table.command[b.row[passing]])  # backward's command observed
    assert np.all(b.clip[~passing] == 0)
    with pytest.raises(ValueError, match="via_stand_s.*Stand clip"):
        ImitationBatch([trot, back], 1, cfg, tiangou_spec, seed=0)
    b.close()


def test_via_stand_is_left_out_of_the_env_dump_at_zero():
    """So every cache key and BO study file name made before env.switch.via_stand_s stands."""
    assert "via_stand_s" not in EnvConfig().model_dump(mode="json")["switch"]
    assert EnvConfig.model_validate({"switch": {"via_stand_s": 0.5}}).model_dump(mode="json")["switch"]["via_stand_s"] == 0.5
    with pytest.raises(ValueError, match="via_stand_s"):
        EnvConfig.model_validate({"switch": {"via_stand_s": -1}})


def test_the_leash_keeps_the_reference_near_the_robot(trot, tiangou_spec):
    on = ImitationBatch([trot], 1, _cfg(leash={"enabled": True, "distance": 0.3, "yaw": 0.5}), tiangou_spec, seed=0)
    off = ImitationBatch([trot], 1, _cfg(), tiangou_spec, seed=0)
    for b in (on, off):
        w = b.worlds
        w.set_base_state(0, w.pos[0] + [0.0, 1.0, 0.0], w.quat[0])
        w.read_state()  # the leash acts on the state measured at the end of the last step
        b.step(np.zeros((1, 12)))
    ref = on.reference_state()[0]
    assert np.linalg.norm(ref[24:26] - on.worlds.pos[0, :2]) == pytest.approx(0.3, abs=0.02)
    assert not on.reasons[0, 0] and off.reasons[0, 0]  # only the unleashed reference ends the episode
    # the observed future root is the leashed one too
    future = on.obs[0, 42 + 5 + 12 * 2: 42 + 5 + 12 * 2 + 3]
    assert np.linalg.norm(future[:2]) < 0.45
    on.close()
    off.close()


def test_pushes_kick_the_base_and_payloads_stay_within_the_feasible_cap(trot, tiangou_spec):
    cfg = _cfg(randomization={"enabled": True, "payload_kg": [0.0, 40.0], "payload_cap": "feasible",
                              "push": {"enabled": True, "interval_s": [0.02, 0.02], "max_velocity": 1.0}})
    b = ImitationBatch([trot], 6, cfg, tiangou_spec, seed=0)
    assert b._payload_high is not None and 0 < b._payload_high < 40
    extra = b.worlds.base_mass - b.worlds.base_mass0
    assert np.all(extra >= -0.1 * b.worlds.base_mass0 - 1e-9)
    assert np.all(extra <= 0.1 * b.worlds.base_mass0 + b._payload_high + 1e-9)
    assert np.ptp(extra) > 0.5
    calm = ImitationBatch([trot], 6, cfg.model_copy(update={"randomization": cfg.randomization.model_copy(
        update={"push": cfg.randomization.push.model_copy(update={"enabled": False})})}), tiangou_spec, seed=0)
    b.step(np.zeros((6, 12)))
    calm.step(np.zeros((6, 12)))
    assert np.abs(b.worlds.lin_vel[:, :2] - calm.worlds.lin_vel[:, :2]).max() > 0.2
    b.close()
    calm.close()


def test_the_payload_curriculum_opens_the_range_from_its_step_and_leaves_the_dump_alone(trot, tiangou_spec):
    from tiangou.sim.config import RandomizationConfig

    dr = RandomizationConfig(enabled=True, payload_kg=(0.0, 40.0), payload_from_env_steps=1000,
                             payload_ramp_env_steps=500)
    assert [dr.payload_fraction(s) for s in (0, 999, 1000, 1250, 1500, 9000)] == [0.0, 0.0, 0.0, 0.5, 1.0, 1.0]
    assert RandomizationConfig(payload_from_env_steps=1000).payload_fraction(1000) == 1.0  # no ramp: at once
    assert "payload_from_env_steps" not in RandomizationConfig().model_dump()  # the env's hash as before the keys
    assert RandomizationConfig(payload_from_env_steps=5).model_dump()["payload_from_env_steps"] == 5
    # the evaluation's episodes draw the whole range
    nominal = _cfg(randomization=dr.model_dump()).nominal_episodes().randomization
    assert nominal.payload_fraction(0) == 1.0 and nominal.payload_kg == (0.0, 40.0)

    base = {"enabled": True, "payload_kg": [0.0, 40.0], "mass_scale": [1.0, 1.0]}
    curriculum = ImitationBatch([trot], 8, _cfg(randomization={**base, "payload_from_env_steps": 10_000}),
                                tiangou_spec, seed=0)
    none = ImitationBatch([trot], 8, _cfg(randomization={**base, "payload_kg": [0.0, 0.0]}), tiangou_spec, seed=0)
    assert curriculum.payload_fraction == 0.0
    assert np.array_equal(curriculum.worlds.base_mass, none.worlds.base_mass)  # no payload: the same draws as none
    assert np.allclose(curriculum.worlds.base_mass, curriculum.worlds.base_mass0)
    curriculum.payload_fraction = 0.5
    curriculum.reset()
    extra = curriculum.worlds.base_mass - curriculum.worlds.base_mass0
    assert np.all(extra <= 20.0 + 1e-9) and np.ptp(extra) > 1.0  # half the range: 0-20 kg
    curriculum.close()
    none.close()


def test_the_options_validate():
    with pytest.raises(ValueError, match="interval_s"):
        _cfg(switch={"enabled": True, "interval_s": [3.0, 1.0]})
    with pytest.raises(ValueError, match="40 kg"):
        _cfg(payload_kg=20.0, randomization={"payload_kg": [0.0, 30.0]})
    with pytest.raises(ValueError):
        _cfg(reward={"command": {"weight": 1.5}})
