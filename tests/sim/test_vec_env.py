"""TiangouVecEnv against rsl-rl 5.x: TensorDict groups, auto-reset, time outs, episode log, workers, a runner."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from tiangou.sim.vec_env import TiangouVecEnv


@pytest.fixture()
def vec(trot, turn, cfg, tiangou_spec):
    env = TiangouVecEnv([trot, turn], 3, cfg, seed=0, spec=tiangou_spec)
    yield env
    env.close()


def test_vec_env_implements_the_rsl_rl_interface(vec):
    assert isinstance(vec, VecEnv)
    assert (vec.num_envs, vec.num_actions, vec.max_episode_length) == (3, 12, 50)
    assert vec.episode_length_buf.shape == (3,) and vec.episode_length_buf.dtype == torch.long
    obs = vec.get_observations()
    assert isinstance(obs, TensorDict) and obs.batch_size == torch.Size([3])
    assert obs["policy"].shape == (3, 77) and obs["critic"].shape == (3, 85)
    assert torch.equal(obs["critic"][:, :77], obs["policy"])
    obs, rew, dones, extras = vec.step(torch.zeros(3, 12))
    assert rew.shape == (3,) and rew.dtype == torch.float32 and dones.shape == (3,)
    assert extras["time_outs"].shape == (3,) and isinstance(extras["log"], dict)
    assert torch.all(torch.isfinite(obs["critic"])) and torch.all((rew >= 0) & (rew <= 1))
    assert torch.equal(vec.episode_length_buf, torch.ones(3, dtype=torch.long))


def test_time_limit_from_episode_length_buf_resets_and_logs(vec):
    # rsl-rl's init_at_random_ep_len writes episode_length_buf; the env must honour it
    vec.episode_length_buf[:] = torch.tensor([vec.max_episode_length - 1, 0, 0])
    obs, rew, dones, extras = vec.step(torch.zeros(3, 12))
    assert dones[0] == 1 and bool(extras["time_outs"][0])
    assert vec.episode_length_buf[0] == 0 and vec.episode_length_buf[1] == 1
    log = extras["log"]
    assert log["Episode_Termination/time_out"] == pytest.approx(1.0)
    assert {"Episode_Reward/total", "Episode_Reward/pose", "Episode/length_s"} <= set(log)
    assert 0.0 < log["Episode_Reward/total"] <= 1.0


def test_workers_give_the_same_results_as_one_process(trot, turn, cfg, tiangou_spec):
    actions = torch.from_numpy(np.random.default_rng(0).uniform(-1, 1, (6, 4, 12))).float()
    results = []
    for workers in (1, 2):
        env = TiangouVecEnv([trot, turn], 4, cfg, workers=workers, seed=3, spec=tiangou_spec)
        trace = [env.get_observations()["critic"].clone()]
        for a in actions:
            obs, rew, dones, _ = env.step(a)
            trace += [obs["critic"].clone(), rew.clone(), dones.clone().float()]
        env.close()
        results.append(trace)
    assert all(torch.equal(x, y) for x, y in zip(*results, strict=True))


def test_rsl_rl_runner_learns_one_iteration(trot, cfg, tiangou_spec):
    from rsl_rl.runners import OnPolicyRunner

    env = TiangouVecEnv([trot], 4, cfg, seed=0, spec=tiangou_spec)
    mlp = {"class_name": "rsl_rl.models:MLPModel", "hidden_dims": [32, 32], "activation": "elu"}
    train_cfg = {
        "num_steps_per_env": 8, "save_interval": 100, "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "actor": {**mlp, "distribution_cfg": {"class_name": "rsl_rl.modules.distribution:GaussianDistribution",
                                              "init_std": 0.5, "std_type": "scalar"}},
        "critic": dict(mlp),
        "algorithm": {"class_name": "rsl_rl.algorithms:PPO", "num_learning_epochs": 1, "num_mini_batches": 2},
    }
    runner = OnPolicyRunner(env, train_cfg, log_dir=None, device="cpu")
    before = [p.clone() for p in runner.alg.actor.parameters()]
    runner.learn(1, init_at_random_ep_len=True)
    after = list(runner.alg.actor.parameters())
    assert any(not torch.equal(a, b) for a, b in zip(before, after, strict=True))
    env.close()
