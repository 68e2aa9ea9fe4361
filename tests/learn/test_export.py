"""TorchScript and ONNX exports carry the observation normaliser and equal the actor in onnxruntime."""

from __future__ import annotations

import numpy as np
import onnxruntime as ort
import pytest
import torch
from tensordict import TensorDict

from tiangou.errors import DataError
from tiangou.learn import PPOConfig, build_actor, export_policy, load_actor


def _trained_looking_actor(obs_dim: int = 40) -> torch.nn.Module:
    torch.manual_seed(3)
    actor = build_actor(PPOConfig(activation="elu", actor_hidden_dims=[64, 32]), obs_dim, 12)
    actor.train()
    # give the normaliser statistics far from (0, 1) so that leaving it out would show
    data = torch.randn(500, obs_dim) * torch.linspace(0.1, 8.0, obs_dim) + torch.linspace(-5, 5, obs_dim)
    actor.update_normalization(TensorDict({"policy": data}, batch_size=[500]))
    return actor.eval()


def test_exports_equal_the_actor_with_normaliser(tmp_path):
    actor = _trained_looking_actor()
    result = export_policy(actor, tmp_path, samples=256)
    assert result.max_abs_diff_onnx <= 1e-5 and result.max_abs_diff_torchscript <= 1e-5
    assert (result.obs_dim, result.num_actions) == (40, 12)

    # independent check on other observations and another batch size (the batch axis is dynamic)
    x = (torch.randn(7, 40) * 4 + 1).float()
    with torch.no_grad():
        expected = actor(TensorDict({"policy": x}, batch_size=[7])).numpy()
        unnormalised = actor.mlp(x).numpy()
    onnx_out = ort.InferenceSession(result.onnx).run(["actions"], {"obs": x.numpy()})[0]
    jit_out = torch.jit.load(result.torchscript)(x).detach().numpy()
    np.testing.assert_allclose(onnx_out, expected, atol=1e-5)
    np.testing.assert_allclose(jit_out, expected, atol=1e-5)
    assert np.abs(onnx_out - unnormalised).max() > 1e-2  # the normaliser is really inside


def test_checkpoint_round_trip_and_architecture_mismatch(tmp_path):
    actor = _trained_looking_actor()
    path = tmp_path / "model.pt"
    torch.save({"actor_state_dict": actor.state_dict()}, path)
    loaded = load_actor(path, PPOConfig(activation="elu", actor_hidden_dims=[64, 32]))
    x = torch.randn(5, 40)
    td = TensorDict({"policy": x}, batch_size=[5])
    with torch.no_grad():
        assert torch.equal(loaded(td), actor(td))
    with pytest.raises(DataError, match="architecture"):
        load_actor(path, PPOConfig(actor_hidden_dims=[64, 64]))
    with pytest.raises(DataError, match="not a training checkpoint"):
        load_actor(tmp_path / "missing.pt", PPOConfig())
