"""Each CAR component on a constructed case where its effect is known."""

from __future__ import annotations

import numpy as np

from tiangou.retarget.contact_consistency import ContactConsistency
from tiangou.retarget.hybrid_z import HybridZ
from tiangou.retarget.joint_filter import JointLowPass, soft_clip
from tiangou.retarget.root_smoothing import RootSmoothing


def test_root_smoothing_step_follows_alpha_and_beta():
    rs = RootSmoothing(alpha=0.18, beta=0.2)
    ident = np.array([0.0, 0.0, 0.0, 1.0])
    rs.step(np.zeros(3), ident)
    yaw = 0.5  # a 0.5 rad step in yaw and a 1 m step in x
    stepped = np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
    xs, angles = [], []
    for _ in range(10):
        p, q = rs.step(np.array([1.0, 0.0, 0.0]), stepped)
        xs.append(p[0])
        angles.append(2 * np.arctan2(q[2], q[3]))
    n = np.arange(1, 11)
    np.testing.assert_allclose(xs, 1 - (1 - 0.18) ** n, atol=1e-12)
    # slerp by beta each frame: the remaining angle shrinks by (1 - beta) per frame
    np.testing.assert_allclose(angles, yaw * (1 - (1 - 0.2) ** n), atol=1e-9)


def test_root_smoothing_first_frame_passes_and_takes_shortest_arc():
    rs = RootSmoothing()
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    p, q = rs.step(np.array([1.0, 2.0, 3.0]), q0)
    np.testing.assert_allclose(p, [1, 2, 3])
    small = np.array([0.0, 0.0, np.sin(0.05), np.cos(0.05)])
    _, q1 = rs.step(p, -small)  # the same rotation written with the opposite sign
    assert q1[3] > 0  # not the long way round
    np.testing.assert_allclose(2 * np.arctan2(q1[2], q1[3]), 0.2 * 0.1, atol=1e-9)


def test_joint_lowpass_step_follows_eta():
    jl = JointLowPass(eta=0.12)
    jl.step(np.zeros(12))
    out = np.array([jl.step(np.ones(12))[0] for _ in range(20)])
    np.testing.assert_allclose(out, 1 - (1 - 0.12) ** np.arange(1, 21), atol=1e-12)


def test_soft_clip_keeps_interior_and_never_crosses_limits():
    lower, upper = np.full(12, -1.0), np.full(12, 1.0)
    q = np.linspace(-3, 3, 12)
    out = soft_clip(q, lower, upper, 0.1)
    assert (out >= lower).all() and (out <= upper).all()
    inside = np.abs(q) <= 0.9
    np.testing.assert_allclose(out[inside], q[inside])
    assert (np.diff(out) >= 0).all()  # monotone: no folding back near a limit
    np.testing.assert_allclose(soft_clip(np.array([0.95]), -1.0, 1.0, 0.1), [0.9 + 0.1 * np.tanh(0.5)])


def test_contact_consistency_locks_stance_xy_and_releases_in_swing():
    cc = ContactConsistency()
    stance = np.array([True, True, False, False])
    first = np.zeros((4, 3))
    out0 = cc.step(first, stance)
    np.testing.assert_allclose(out0, first)  # touchdown: locked where Eq. 3 puts it
    drifted = first + np.array([0.05, 0.02, 0.01])
    out1 = cc.step(drifted, stance)
    np.testing.assert_allclose(out1[:2, :2], 0.0)  # planted feet keep their XY
    np.testing.assert_allclose(out1[:2, 2], 0.01)  # Z is not CC's business
    np.testing.assert_allclose(out1[2:], drifted[2:])  # swing feet follow the targets
    out2 = cc.step(drifted + 0.1, np.array([False, True, True, False]))
    np.testing.assert_allclose(out2[0, :2], [0.15, 0.12])  # lifted: released
    np.testing.assert_allclose(out2[1, :2], 0.0)  # still planted
    np.testing.assert_allclose(out2[2, :2], [0.15, 0.12])  # new touchdown: locked at this frame's target


def test_hybrid_z_holds_touchdown_height_and_follows_source_in_swing():
    hz = HybridZ(source_ground=0.02, target_ground=0.03)
    targets = np.zeros((4, 3))
    targets[:, 2] = 0.2  # hip-relative Eq. 3 heights, deliberately off the ground
    z_src = np.array([0.02, 0.02, 0.08, 0.05])
    stance = z_src < 0.03
    out = hz.step(targets, z_src, stance)
    np.testing.assert_allclose(out[:, 2], [0.03, 0.03, 0.09, 0.06])
    out = hz.step(targets, np.array([0.025, 0.021, 0.02, 0.04]), np.array([True, True, True, False]))
    np.testing.assert_allclose(out[:, 2], [0.03, 0.03, 0.03, 0.05])  # held, held, touchdown, swing
    np.testing.assert_allclose(out[:, :2], 0.0)
