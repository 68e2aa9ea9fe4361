"""A policy trained on clips retargeted to a raised posture is handed over from that posture, not the default."""

from __future__ import annotations

import numpy as np

from tests.deploy.test_push import _push
from tiangou.retarget.feasibility import raised_pose, stand_pose
from tiangou.robots.kinematics import Kinematics
from tiangou.sim.reference import synthetic_trot_clip


def test_stand_pose_raises_and_insets_the_feet(tiangou_spec):
    plain = synthetic_trot_clip(tiangou_spec, seconds=0.5)
    assert stand_pose(tiangou_spec, [plain]) is None
    raised = synthetic_trot_clip(tiangou_spec, seconds=0.5)
    raised.meta["feasibility"] = {"raise_m": 0.1, "inset_m": 0.08}
    q = stand_pose(tiangou_spec, [plain, raised])
    kin = Kinematics(tiangou_spec)
    feet, default = kin.foot_positions(q)[0], kin.foot_positions(tiangou_spec.default_q)[0]
    np.testing.assert_allclose(feet[:, 2], default[:, 2] - 0.1, atol=1e-5)
    np.testing.assert_allclose(np.abs(feet[:, 1]), np.abs(default[:, 1]) - 0.08, atol=1e-5)
    np.testing.assert_allclose(raised_pose(tiangou_spec, 0.0), tiangou_spec.default_q, atol=1e-9)


def test_agent_ramps_to_the_bundles_stand_pose(memq_agent, tiangou_spec, tmp_path):
    from tiangou.config import load_config
    from tiangou.deploy.bundle import build_bundle
    from tiangou.learn.checkpoint import build_actor
    from tiangou.learn.export import export_policy
    from tiangou.sim.observations import policy_size

    _, agent, pusher = memq_agent
    assert np.array_equal(agent._stand_q(), tiangou_spec.default_q)  # no bundle: the default pose
    cfg = load_config(overrides=["ppo.actor_hidden_dims=[32,32]", "ppo.critic_hidden_dims=[32,32]"])
    ex = export_policy(build_actor(cfg.ppo, policy_size(len(cfg.env.ref_horizon)), 12), tmp_path)
    clip = synthetic_trot_clip(tiangou_spec, seconds=1.0)
    clip.meta["feasibility"] = {"raise_m": 0.1, "inset_m": 0.0}
    b = build_bundle(tmp_path / "bundle.zip", ex.torchscript, [clip], cfg.env, tiangou_spec)
    assert _push(pusher, (tmp_path / "bundle.zip").read_bytes(), b["layout"]).accepted
    agent.tick(0.0)
    np.testing.assert_allclose(agent._stand_q(), raised_pose(tiangou_spec, 0.1))
