"""tiangou.deploy.bundle.bundle_checkpoint: a training checkpoint as the robot takes it (what the train stage
registers and tools/bundle_checkpoint.py and tools/pick_checkpoint.py write): exports equal to the actor, and
a bundle whose layout carries the policy's observation window."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tiangou.config import load_config
from tiangou.deploy.bundle import bundle_checkpoint, bundle_info, read_bundle
from tiangou.learn import build_actor
from tiangou.sim.observations import policy_size


@pytest.mark.parametrize("overrides, history", [
    (["ppo.actor_hidden_dims=[32,32]", "ppo.critic_hidden_dims=[32,32]"], 1),
    (["ppo.arch=transformer", "ppo.transformer.history=3", "ppo.transformer.d_model=16",
      "ppo.transformer.layers=1", "ppo.transformer.heads=2"], 3),
])
def test_a_checkpoint_becomes_a_bundle_with_its_window(tmp_path, overrides, history):
    cfg = load_config(overrides=overrides)
    one = policy_size(len(cfg.env.ref_horizon))
    torch.manual_seed(0)
    actor = build_actor(cfg.ppo, one, 12)  # one observation; the Transformer reads a window of them
    path = tmp_path / "model_7.pt"  # as the trainer writes it (tiangou.learn.trainer)
    torch.save({"actor_state_dict": actor.state_dict(), "iter": 7, "infos": {"obs_dim": one, "num_actions": 12}}, path)

    result, bundle = bundle_checkpoint(path, cfg.ppo, cfg.env, [], tmp_path / "out")
    assert result.history == history and result.max_abs_diff_onnx <= 1e-5
    data = (tmp_path / "out" / "deploy_bundle.zip").read_bytes()
    layout = bundle_info(data)["layout"]
    assert bundle["path"].endswith("deploy_bundle.zip") and layout["history"] == history
    assert layout["obs_dim"] == one and layout["robot"] == cfg.env.robot
    policy = read_bundle(data).policy
    out = policy(np.zeros(one * history, dtype=np.float32))
    assert np.asarray(out).shape[-1] == 12 and np.all(np.isfinite(out))
