"""Looping clips (env.loop): a cyclic gait repeats with its root carried over, in the env as on the robot."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.deploy.reference import ReferenceClip
from tiangou.sim.motion_table import MotionTable, loop_segment, resample
from tiangou.transforms import yaw_of


def test_loop_segment_skips_an_off_cycle_start():
    t = np.arange(200) * 0.02
    q = 0.3 * np.sin(2 * np.pi * t[:, None] / 0.4 + np.arange(12)[None] * 0.4)
    q[:5] += 0.5  # a start-up transient that no later frame matches
    start, length = loop_segment(q)
    assert start >= 5
    assert np.abs(q[start + length] - q[start]).max() < 0.05
    assert abs(length * 0.02 / 0.4 - round(length * 0.02 / 0.4)) < 0.05  # whole cycles


def test_unrolled_table_matches_the_robot_side_player(turn):
    """Frame for frame, the env's unrolled reference is the deploy player's wrapped one."""
    part = resample(turn, 0.02, "wrap")
    loop = int(part["loop"])
    table = MotionTable([turn], 0.02, robot="tiangou", loop="wrap", unroll_frames=3 * loop)
    assert table.lengths[0] == 4 * loop
    clip = ReferenceClip("turn", part["q"], part["root_pos"], part["root_quat"],
                         np.concatenate([part["phase"], part["command"]], axis=1), loop)
    for j in (0, loop - 1, loop, loop + 7, 2 * loop + 3, 4 * loop - 1):
        pos, yaw, row = clip.virtual(j) if j < 2 * loop else (None, None, None)
        if pos is not None:  # the player's virtual() covers two laps
            np.testing.assert_allclose(table.root_pos[j], pos, atol=1e-9)
            assert abs(np.unwrap([yaw, yaw_of(table.root_quat[j:j + 1])[0]])[1] - yaw) < 1e-9
            np.testing.assert_allclose(table.q[j], part["q"][row])
    # the root keeps moving across every wrap: no jump back to the start
    step = np.linalg.norm(np.diff(table.root_pos[:, :2], axis=0), axis=1)
    assert step.max() < 3 * np.median(step)
    # the phase runs over the loop, the heading-frame command repeats
    np.testing.assert_allclose(table.phase[loop], table.phase[0], atol=1e-12)
    np.testing.assert_allclose(table.command[loop + 5], table.command[5])
    # the world-frame velocity turns with the heading gained over a lap
    dyaw = yaw_of(table.root_quat[loop:loop + 1])[0] - yaw_of(table.root_quat[:1])[0]
    c, s = np.cos(dyaw), np.sin(dyaw)
    v0 = table.lin_vel[0]
    np.testing.assert_allclose(table.lin_vel[loop, :2], [c * v0[0] - s * v0[1], s * v0[0] + c * v0[1]], atol=1e-9)


@pytest.mark.parametrize("mode", ["wrap", "none"])
def test_episode_outlasts_the_clip_only_when_looping(trot, mode):
    from tiangou.sim.batch import ImitationBatch
    from tiangou.sim.config import EnvConfig

    cfg = EnvConfig(episode_seconds=3.0, loop={"mode": mode}, rsi=False,
                    termination={"max_root_distance": 50.0, "max_tilt": 3.0, "non_foot_contact": False})
    batch = ImitationBatch([trot], 1, cfg, seed=0)  # a 2 s clip
    try:
        steps = 0
        for _ in range(cfg.max_episode_length):
            terminated, truncated = batch.step(np.zeros((1, 12)))
            steps += 1
            if terminated[0] or truncated[0]:
                break
        clip_steps = int(round(trot.duration / cfg.control_dt))
        if mode == "wrap":
            assert steps == cfg.max_episode_length > clip_steps
            assert batch.table.root_pos[batch.row[0], 0] > 1.2  # 0.5 m/s for 3 s, carried over the loop
        else:
            assert steps == clip_steps
    finally:
        batch.close()


def test_trimming_a_clip_to_nothing_is_a_clear_error(trot):
    from tiangou.errors import DataError

    with pytest.raises(DataError, match="trim_start_s"):
        resample(trot, 0.02, "wrap", trim_start_s=5.0)
