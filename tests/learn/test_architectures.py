"""The DDPM actor and the Transformer actor-critic: their maths, and each architecture end to end.

End to end, per architecture, at tiny size: rsl-rl trains it, the evaluation runs it, it exports to
TorchScript and ONNX (both equal to the live actor), the deploy bundle carries it, and the
robot-side agent runs it on the simulated robot over LCM (memq://, in lockstep).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from tests.deploy.conftest import KEY
from tests.learn.conftest import TINY_PPO, TINY_TRAIN
from tiangou.errors import ConfigError, DataError
from tiangou.learn import EnvConfig, PPOConfig, TrainConfig, load_actor
from tiangou.learn.models import DenoisingChain, HistoryTransformer, cosine_schedule
from tiangou.learn.rsl_config import train_cfg
from tiangou.sim.history import ObsHistory

SMALL = {"ddpm": {"steps": 4}, "transformer": {"history": 3, "d_model": 16, "heads": 2, "layers": 1, "ff_dim": 32}}
ARCHS = ("mlp", "ddpm", "transformer")


def _ppo(arch: str, **extra) -> PPOConfig:
    return PPOConfig(**TINY_PPO, arch=arch, **SMALL, **extra)


# -- the DDPM chain ---------------------------------------------------------------------------------------------
def test_ddpm_posterior_coefficients_are_bounded_and_the_last_step_returns_the_prediction():
    chain = DenoisingChain(5, 3, [16], "relu", steps=10)
    betas = cosine_schedule(10)
    assert torch.all(betas > 0) and torch.all(betas <= 0.999) and torch.all(betas[1:] >= betas[:-1])
    assert torch.all((chain.c1 >= 0) & (chain.c1 <= 1)) and torch.all((chain.c2 >= 0) & (chain.c2 <= 1))
    assert chain.c1[0] == pytest.approx(1.0) and chain.c2[0] == pytest.approx(0.0)
    # consistency: for x_k = sqrt(ᾱ_k)·x0 (no noise) and a perfect prediction x0, the posterior mean is sqrt(ᾱ_{k-1})·x0
    alphas = 1 - betas
    abar = torch.cumprod(alphas, 0)
    abar_prev = torch.cat([torch.ones(1, dtype=abar.dtype), abar[:-1]])
    mean = chain.c1.double() + chain.c2.double() * abar.sqrt()
    assert torch.allclose(mean, abar_prev.sqrt(), atol=1e-6)


def test_ddpm_runs_the_denoiser_k_times_and_its_gradient_reaches_every_step():
    chain = DenoisingChain(5, 3, [16], "relu", steps=6)
    calls = []
    chain.denoiser.register_forward_hook(lambda _m, inp, _out: calls.append(inp[0][:, 5:8].detach().clone()))
    cond = torch.randn(4, 5)
    out = chain(cond)
    assert len(calls) == 6 and torch.all(calls[0] == 0)  # x_K = 0: the chain starts at the prior's mean
    assert not torch.allclose(calls[1], calls[2])  # each step moves x_k
    assert torch.allclose(out, chain(cond))  # deterministic: the policy's mean is a function of s
    out.sum().backward()
    assert all(p.grad is not None and torch.any(p.grad != 0) for p in chain.denoiser.parameters())


# -- the Transformer ------------------------------------------------------------------------------------------
def test_transformer_attends_to_the_whole_window_and_the_extra_token():
    torch.manual_seed(0)
    net = HistoryTransformer(history=4, token_dim=5, extra_dim=3, out_dim=2, d_model=16, heads=2, layers=1, ff_dim=32)
    x = torch.randn(6, 4 * 5 + 3)
    base = net(x)
    for sl in (slice(0, 5), slice(10, 15), slice(20, 23)):  # the oldest observation, a middle one, the extra token
        y = x.clone()
        y[:, sl] += 1.0
        assert not torch.allclose(net(y), base, atol=1e-6), sl
    from tiangou.learn.models import TransformerModel

    with pytest.raises(ValueError, match="multiple of the transformer history"):
        TransformerModel(TensorDict({"policy_history": torch.zeros(1, 10)}, batch_size=[1]),
                         {"actor": ["policy_history"]}, "actor", 12, history=3)


def test_transformer_config_checks_heads():
    from tiangou.config import load_config

    with pytest.raises(ConfigError, match="multiple of heads"):
        load_config(overrides=["ppo.transformer.d_model=30", "ppo.transformer.heads=4"])


def test_model_classes_and_observation_groups_per_arch():
    t = TrainConfig(num_envs=2, num_steps_per_env=8)
    cfgs = {a: train_cfg(_ppo(a), t) for a in ARCHS}
    assert cfgs["mlp"]["actor"]["class_name"] == cfgs["ddpm"]["critic"]["class_name"] == "rsl_rl.models:MLPModel"
    assert cfgs["ddpm"]["actor"]["class_name"] == "tiangou.learn.models:DDPMModel"
    assert cfgs["ddpm"]["actor"]["steps"] == 4
    assert cfgs["transformer"]["critic"]["class_name"] == "tiangou.learn.models:TransformerModel"
    assert cfgs["transformer"]["obs_groups"] == {"actor": ["policy_history"], "critic": ["policy_history", "critic"]}
    assert cfgs["mlp"]["obs_groups"] == {"actor": ["policy"], "critic": ["critic"]}


# -- the observation window -------------------------------------------------------------------------------------
def test_obs_history_keeps_the_last_h_oldest_first_and_refills_new_episodes():
    h = ObsHistory(2, 2, 3)
    h.reset(np.array([[1, 1], [5, 5]]))
    h.push(np.array([[2, 2], [6, 6]]))
    out = h.push(np.array([[3, 3], [7, 7]]), fresh=np.array([False, True]))
    np.testing.assert_array_equal(out[0], [1, 1, 2, 2, 3, 3])
    np.testing.assert_array_equal(out[1], [7, 7, 7, 7, 7, 7])


def test_vec_env_policy_history_group_follows_steps_and_resets(trot_clips, tiangou_spec):
    from tiangou.sim.vec_env import TiangouVecEnv

    env = TiangouVecEnv(trot_clips, 2, EnvConfig(episode_seconds=0.1), seed=0, spec=tiangou_spec, history=3)
    try:
        d = env.num_obs
        first = env.get_observations()
        np.testing.assert_array_equal(first["policy_history"][:, -d:], first["policy"])
        np.testing.assert_array_equal(first["policy_history"][:, :d], first["policy"])  # filled with the first
        prev = first["policy"].clone()
        obs, _, dones, _ = env.step(torch.zeros(2, 12))
        assert not dones.any()
        np.testing.assert_array_equal(obs["policy_history"][:, -d:], obs["policy"])
        np.testing.assert_array_equal(obs["policy_history"][:, d:2 * d], prev)
        for _ in range(10):  # 0.1 s episodes: 5 steps, then the time limit resets them
            obs, _, dones, _ = env.step(torch.zeros(2, 12))
            if dones.any():
                break
        assert dones.all()
        for k in range(3):  # a new episode's window holds only its first observation
            np.testing.assert_array_equal(obs["policy_history"][:, k * d:(k + 1) * d], obs["policy"])
    finally:
        env.close()
    plain = TiangouVecEnv(trot_clips, 1, EnvConfig(), seed=0, spec=tiangou_spec)
    assert "policy_history" not in plain.get_observations().keys()
    plain.close()


# -- each architecture end to end -------------------------------------------------------------------------------
@pytest.fixture(scope="module", params=ARCHS)
def trained(request, tmp_path_factory, trot_clips):
    from tiangou.learn import train_policy

    arch = request.param
    p = _ppo(arch)
    t = TrainConfig(**TINY_TRAIN)
    out = train_policy(p, t, EnvConfig(), trot_clips, str(tmp_path_factory.mktemp(f"train-{arch}")))
    return arch, p, t, out


def test_each_architecture_trains_evaluates_and_exports(trained, trot_clips, tmp_path):
    from tiangou.learn import evaluate_checkpoint, export_checkpoint

    arch, p, t, out = trained
    assert out.iterations == 2 and out.env_steps == 32
    assert all(np.isfinite(v) for s in out.history for v in s.losses.values())
    before, after = (load_actor(out.initial_checkpoint, p), load_actor(out.checkpoint, p))
    moved = [k for k, v in after.state_dict().items() if not torch.equal(v, before.state_dict()[k])]
    assert any(k.startswith("mlp.") for k in moved)  # the update reached the network, not only the normaliser
    assert {"collect_s", "learn_s", "loss_surrogate"} <= set(out.curve()[0])
    result = evaluate_checkpoint(out.checkpoint, p, t, EnvConfig(), trot_clips)
    assert len(result.returns) == 2 and all(np.isfinite(result.returns)) and min(result.lengths) >= 1
    ex = export_checkpoint(out.checkpoint, p, tmp_path)
    assert ex.max_abs_diff_torchscript <= 1e-5 and ex.max_abs_diff_onnx <= 1e-5
    window = p.transformer.history if arch == "transformer" else 1
    assert ex.history == window and ex.obs_dim == window * 77 and ex.num_actions == 12


def test_a_checkpoint_of_one_architecture_is_refused_as_another(trained):
    arch, p, _, out = trained
    other = "ddpm" if arch != "ddpm" else "transformer"
    with pytest.raises(DataError, match=f"ppo.arch {other}"):
        load_actor(out.checkpoint, _ppo(other))


def test_each_architecture_runs_through_the_robot_agent(trained, trot_clips, tiangou_spec, tmp_path):
    from tiangou.config import load_config
    from tiangou.deploy.bundle import build_bundle, read_bundle
    from tiangou.deploy.lockstep import Lockstep
    from tiangou.learn import export_checkpoint

    arch, p, _, out = trained
    ex = export_checkpoint(out.checkpoint, p, tmp_path)
    cfg = load_config()
    b = build_bundle(tmp_path / "bundle.zip", ex.torchscript, trot_clips, EnvConfig(), tiangou_spec, onnx=ex.onnx,
                     history=ex.history)
    data = (tmp_path / "bundle.zip").read_bytes()
    assert b["layout"]["history"] == ex.history
    onnx = read_bundle(data, runtime="onnx")
    window = np.random.default_rng(0).normal(size=ex.obs_dim).astype(np.float32)
    np.testing.assert_allclose(onnx.policy(window), read_bundle(data).policy(window), atol=1e-5)

    if arch == "transformer":  # a layout that misstates the window is refused when the bundle is read
        from tiangou.errors import DeployError

        build_bundle(tmp_path / "wrong.zip", ex.torchscript, trot_clips, EnvConfig(), tiangou_spec, history=1)
        with pytest.raises(DeployError, match=r"does not take 77 inputs \(77 observations × history 1"):
            read_bundle((tmp_path / "wrong.zip").read_bytes())

    step = Lockstep(cfg.deploy, KEY, tiangou_spec)
    try:
        assert step.push(data).accepted
        step.run(1.0 + cfg.deploy.agent.ramp_s)
        agent = step.agent
        assert agent.mode == "policy" and agent.fault == "" and agent.sent > 40
        if arch == "transformer":
            h = agent._history.buf[0]
            assert h.shape == (p.transformer.history, 77)
            assert not np.allclose(h[0], h[-1])  # a moving window, not the first observation repeated
            # after a damping spell the policy starts over with a window of the current observation only
            step.run(cfg.deploy.agent.watchdog_s * 3, state=False)
            assert agent.mode == "damping"
            ticks = agent._last_policy_tick
            for _ in range(int((cfg.deploy.agent.ramp_s + 0.5) / 0.002)):
                step.run(0.002)
                if agent._last_policy_tick > ticks:
                    break
            assert agent.mode == "policy" and agent._last_policy_tick == agent._ticks
            h = agent._history.buf[0]
            assert np.array_equal(h, np.broadcast_to(h[-1], h.shape))
    finally:
        step.close()


def test_the_bo_trial_objective_takes_any_architecture():
    """BO's trial (train + evaluate in one MLflow run) runs a Transformer unchanged."""
    from tasks.train import train_and_evaluate

    ppo = _ppo("transformer").model_dump(mode="json")
    out = train_and_evaluate(ppo, TrainConfig(**TINY_TRAIN).model_dump(mode="json"), EnvConfig().model_dump(mode="json"),
                             [], _experiment="tiangou-test-train")
    assert out["status"] == "ok" and out["env_steps"] == 32 and np.isfinite(out["average_return"])
