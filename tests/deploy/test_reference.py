"""Reference playback: loop frames, root carried over the loop, clip selection and phase-consistent switches."""

from __future__ import annotations

import numpy as np

from tiangou.deploy.reference import ReferenceClip, ReferencePlayer, loop_frame


def _clip(name, period, n=200, vx=0.5, yaw_rate=0.0, dt=0.02):
    t = np.arange(n) * dt
    q = 0.3 * np.sin(2 * np.pi * t[:, None] / period + np.arange(12)[None] * 0.4)
    yaw = yaw_rate * t
    pos = np.stack([np.cumsum(vx * np.cos(yaw) * dt), np.cumsum(vx * np.sin(yaw) * dt), np.full(n, 0.5)], axis=1)
    quat = np.stack([np.zeros(n), np.zeros(n), np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)
    pc = np.zeros((n, 5))
    pc[:, 0], pc[:, 1] = np.sin(2 * np.pi * t / t[-1]), np.cos(2 * np.pi * t / t[-1])
    pc[:, 2], pc[:, 4] = vx, yaw_rate
    return ReferenceClip(name, q, pos, quat, pc, loop_frame(q))


def test_loop_frame_is_a_whole_number_of_cycles():
    q = _clip("trot", period=0.36).q
    loop = loop_frame(q)
    assert loop >= 100 and abs((loop * 0.02) / 0.36 - round(loop * 0.02 / 0.36)) < 0.1
    assert np.abs(q[loop] - q[0]).max() < 0.1


def test_root_carries_over_the_loop():
    c = _clip("turn", period=0.36, vx=0.4, yaw_rate=0.5)
    p_last, yaw_last, _ = c.virtual(c.loop)
    p_next, _, row = c.virtual(c.loop + 1)
    assert row == 1
    step = np.linalg.norm(p_next[:2] - p_last[:2])
    assert abs(step - 0.4 * 0.02) < 2e-3  # one frame's travel, not a jump back to the start
    assert abs(yaw_last - c.yaw[c.loop]) < 1e-9


def test_selection_and_switching():
    clips = [_clip("Stand", 0.5, vx=0.0), _clip("Trot", 0.36, vx=0.8), _clip("Backward Trot", 0.36, vx=-0.6),
             _clip("Turn Left", 0.36, vx=0.2, yaw_rate=0.9)]
    p = ReferencePlayer(clips, [1, 2])
    assert p.current.name == "Stand"
    assert p.select(np.array([0.9, 0, 0])) == 1 and p.select(np.array([-0.8, 0, 0])) == 2
    assert p.select(np.array([0.0, 0, 1.0])) == 3
    for _ in range(37):
        p.advance()
    q_before = p.q_target().copy()
    assert p.set_command(np.array([0.9, 0, 0])) and p.current.name == "Trot"
    nearest = np.min(np.sum((clips[1].q[: clips[1].loop] - q_before) ** 2, axis=1))
    assert np.isclose(np.sum((p.q_target() - q_before) ** 2), nearest)
    fixed, future = p.rows(np.array([5.0, 1.0, 0.5]), 0.0)
    assert fixed.shape == (5 + 24,) and future.shape == (2, 3)
    assert 0 < future[0, 0] - 5.0 < future[1, 0] - 5.0  # ahead of the robot, in its heading


def _gaits():
    return [_clip("Stand", 0.5, vx=0.0), _clip("Trot", 0.36, vx=0.8), _clip("Backward Trot", 0.36, vx=-0.6),
            _clip("Turn Left", 0.36, vx=0.05, yaw_rate=0.9), _clip("Turn Right", 0.36, vx=0.05, yaw_rate=-0.9)]


def test_a_reversal_passes_through_stand_for_its_steps():
    forward, backward, left, right = np.array([0.9, 0, 0]), np.array([-0.8, 0, 0]), np.array([0, 0, 1.0]), np.array([0, 0, -1.0])
    p = ReferencePlayer(_gaits(), [1, 2], via_stand_steps=5)
    assert p.still == 0
    assert p.reverses(1, 2) and p.reverses(2, 1)
    assert not any(p.reverses(a, b) for a, b in [(3, 4), (4, 3), (1, 3), (2, 3), (3, 2), (0, 2), (1, 0)])
    assert p.set_command(forward) and p.current.name == "Trot"  # from Stand: direct
    for _ in range(20):
        p.advance()
    assert p.set_command(backward) and p.current.name == "Stand" and p.passing == 5
    names = []
    for _ in range(7):
        p.set_command(backward)
        names.append(p.current.name)
        p.advance()
    assert names == ["Stand"] * 5 + ["Backward Trot"] * 2  # five control steps of Stand, then the new clip
    assert p.set_command(forward) and p.current.name == "Stand"  # the way back passes through Stand too
    assert p.set_command(left) and p.current.name == "Turn Left" and p.passing == 0  # a new command ends the pass
    assert p.set_command(right) and p.current.name == "Turn Right"  # a turn reversal is direct
    p.set_command(backward)
    assert p.set_command(forward) and p.current.name == "Stand" and p.passing == 5
    assert not p.set_command(np.zeros(3)) and p.passing == 0 and p.current.name == "Stand"  # stand: stays, pass over
    assert p.set_command(forward) and p.current.name == "Trot"  # from Stand: direct


def test_reversals_are_direct_with_no_steps_or_no_still_clip():
    backward = np.array([-0.8, 0, 0])
    direct = ReferencePlayer(_gaits(), [1, 2])
    direct.set_command(np.array([0.9, 0, 0]))
    assert direct.set_command(backward) and direct.current.name == "Backward Trot"
    moving = ReferencePlayer(_gaits()[1:], [1, 2], via_stand_steps=5)
    assert moving.still is None
    moving.set_command(np.array([0.9, 0, 0]))
    assert moving.current.name == "Trot" and moving.set_command(backward) and moving.current.name == "Backward Trot"
