"""The training-speed options: torch threads of the update alone (train.update_threads), Adam's fused kernel."""

from __future__ import annotations

import os

import pytest
import torch

from tiangou.config import load_config
from tiangou.errors import ConfigError
from tiangou.learn import EnvConfig, PolicyTrainer, PPOConfig, TrainConfig, make_env
from tiangou.learn import config as config_mod
from tiangou.learn.trainer import torch_threads

TINY_PPO = PPOConfig(actor_hidden_dims=[32, 32], critic_hidden_dims=[32, 32], learning_rate=1e-3, batch_size=8)


def tiny_trainer(clips, **train):
    env = make_env(EnvConfig(), clips, 2, seed=0)
    return env, PolicyTrainer(env, TINY_PPO, TrainConfig(num_envs=2, num_steps_per_env=4, **train))


@pytest.fixture()
def restore_threads():
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


def test_update_threads_resolve_and_validate():
    assert TrainConfig().update_threads is None and TrainConfig().effective_update_threads == 1
    assert TrainConfig(torch_threads=2, workers=2).effective_update_threads == 2  # None: as torch_threads left them
    assert TrainConfig(update_threads=2, workers=1).effective_update_threads == 2
    assert load_config(overrides=["train.update_threads=3"]).train.effective_update_threads == 3
    with pytest.raises(ConfigError, match="train.update_threads"):
        load_config(overrides=["train.update_threads=0"])
    with pytest.raises(ConfigError, match="train.fused_adam"):
        load_config(overrides=["train.fused_adam=maybe"])


def test_update_threads_workers_reading_follows_the_workers_and_the_cpus(monkeypatch):
    """'workers': the update takes the cores of the training's own simulators, never more than it may run on."""
    monkeypatch.setattr(config_mod, "usable_cpus", lambda: 2)
    assert TrainConfig(update_threads="workers", workers=1).effective_update_threads == 1  # a BO trial: 1 thread
    assert TrainConfig(update_threads="workers", workers=2).effective_update_threads == 2
    assert TrainConfig(update_threads="workers", workers=4).effective_update_threads == 2  # capped at the CPUs
    assert load_config(overrides=["train.update_threads=workers", "train.workers=2"]).train.effective_update_threads == 2
    with pytest.raises(ConfigError, match="train.update_threads"):
        load_config(overrides=["train.update_threads=all"])


def test_usable_cpus_counts_this_process_affinity():
    n = config_mod.usable_cpus()
    assert 1 <= n <= (os.cpu_count() or 1)


def test_torch_threads_block_restores_even_on_error(restore_threads):
    torch.set_num_threads(1)
    with torch_threads(2):
        assert torch.get_num_threads() == 2
    assert torch.get_num_threads() == 1
    with pytest.raises(RuntimeError), torch_threads(2):
        raise RuntimeError("update failed")
    assert torch.get_num_threads() == 1


def test_update_runs_on_update_threads_and_rollout_on_torch_threads(trot_clips, restore_threads):
    env, trainer = tiny_trainer(trot_clips, torch_threads=1, update_threads=2)
    alg, seen = trainer.runner.alg, {"step": set(), "gae": set(), "update": set()}
    for name, key in (("compute_returns", "gae"), ("update", "update")):
        f = getattr(alg, name)
        setattr(alg, name, lambda *a, _f=f, _k=key, **k: seen[_k].add(torch.get_num_threads()) or _f(*a, **k))
    step = env.step
    env.step = lambda a: seen["step"].add(torch.get_num_threads()) or step(a)
    try:
        trainer.learn(2)
        assert seen == {"step": {1}, "gae": {2}, "update": {2}}
        assert torch.get_num_threads() == 1  # restored after the update
    finally:
        env.close()


def test_fused_adam_follows_the_config_also_after_a_resume(trot_clips, tmp_path):
    env, fused = tiny_trainer(trot_clips)  # default: fused
    try:
        assert all(g["fused"] is True for g in fused.runner.alg.optimizer.param_groups)
        fused.learn(1)
        path = fused.save(str(tmp_path / "model_1.pt"))
    finally:
        env.close()
    env, loop = tiny_trainer(trot_clips, fused_adam=False)
    try:
        assert all(g["fused"] is None for g in loop.runner.alg.optimizer.param_groups)
        loop.load(path)  # the file's groups say fused: this run's config wins
        assert all(g["fused"] is None for g in loop.runner.alg.optimizer.param_groups)
        loop.learn(1)
    finally:
        env.close()


def test_fused_adam_is_deterministic_and_the_loop_to_rounding(trot_clips):
    def weights(fused: bool) -> dict[str, torch.Tensor]:
        env, trainer = tiny_trainer(trot_clips, fused_adam=fused)
        try:
            trainer.learn(2)
            return {k: v.clone() for k, v in trainer.policy.state_dict().items()}
        finally:
            env.close()

    a, b, loop = weights(True), weights(True), weights(False)
    assert all(torch.equal(a[k], b[k]) for k in a)  # same seed, same result
    assert all(torch.allclose(a[k], loop[k], rtol=1e-5, atol=1e-6) for k in a)
    assert any(not torch.equal(a[k], loop[k]) for k in a if k.startswith("mlp."))  # the fused kernel ran
