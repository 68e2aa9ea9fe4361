"""The training-speed options: torch threads of the update alone (train.update_threads), Adam's fused kernel."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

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


def _trained(clips, split, iterations=3, resume=None, save=None, **ppo):
    """Weights, optimizer moments, losses and learning rates after ``iterations`` of a tiny training."""
    cfg = TINY_PPO.model_copy(update=ppo)
    env = make_env(EnvConfig(), clips, 2, seed=0, history=cfg.history)
    trainer = PolicyTrainer(env, cfg, TrainConfig(num_envs=2, num_steps_per_env=8, split_update=split))
    try:
        if resume is not None:
            trainer.load(resume)
        ran = trainer.learn(iterations)
        if save is not None:
            trainer.save(save)
        alg = trainer.runner.alg
        assert (trainer.split is not None) == split
        return {"weights": {**{f"actor.{k}": v.clone() for k, v in alg.actor.state_dict().items()},
                            **{f"critic.{k}": v.clone() for k, v in alg.critic.state_dict().items()}},
                "moments": [(s["exp_avg"].clone(), s["exp_avg_sq"].clone(), float(s["step"]))
                            for s in alg.optimizer.state_dict()["state"].values()],
                "losses": [h.losses for h in ran], "lr": [h.learning_rate for h in ran]}
    finally:
        trainer.close()
        env.close()


def _members(path: str) -> list[tuple[str, bytes]]:
    """A checkpoint's zip records by name, the folder included (torch's fixed ``archive``)."""
    with zipfile.ZipFile(path) as z:
        return sorted((n, z.read(n)) for n in z.namelist())


def _same(a, b) -> None:
    assert a["weights"].keys() == b["weights"].keys()
    assert all(torch.equal(a["weights"][k], b["weights"][k]) for k in a["weights"])
    assert len(a["moments"]) == len(b["moments"]) > 0
    assert all(torch.equal(x[0], y[0]) and torch.equal(x[1], y[1]) and x[2] == y[2]
               for x, y in zip(a["moments"], b["moments"], strict=True))
    assert a["losses"] == b["losses"] and a["lr"] == b["lr"]


@pytest.mark.parametrize("ppo", [{"schedule": "adaptive", "desired_kl": 0.001, "entropy_coef": 0.01},
                                 {"arch": "transformer"}], ids=["mlp-adaptive", "transformer"])
def test_split_update_trains_bitwise_as_rsl_rls_update(trot_clips, ppo):
    """The critic's half on a second thread: the same weights, Adam moments, losses and learning rates."""
    import threading

    before = set(threading.enumerate())
    rsl, split = _trained(trot_clips, False, **ppo), _trained(trot_clips, True, **ppo)
    _same(rsl, split)
    assert rsl["moments"][0][0].abs().sum() > 0  # it trained
    if "schedule" in ppo:  # the adaptive schedule moved the rate, and the critic's step took the moved one
        assert len(set(rsl["lr"])) > 1
    assert not [t for t in threading.enumerate() if t not in before and t.name.startswith("tiangou-critic")]


def test_split_update_resumes_from_either_update_bitwise(trot_clips, tmp_path):
    """A checkpoint of one update resumes under the other: the split halves step on the loaded Adam state."""
    first = str(tmp_path / "model_1.pt")
    _trained(trot_clips, False, iterations=1, save=first)
    _same(_trained(trot_clips, False, iterations=2, resume=first), _trained(trot_clips, True, iterations=2, resume=first))
    split_first = str(tmp_path / "split_1.pt")
    _trained(trot_clips, True, iterations=1, save=split_first)
    assert _members(split_first) == _members(first)  # the same records, Adam's state in the same order
    assert Path(split_first).read_bytes() == Path(first).read_bytes()  # and the same file, byte for byte
    _same(_trained(trot_clips, False, iterations=2, resume=split_first),
          _trained(trot_clips, False, iterations=2, resume=first))


def test_split_update_setting_resolves_and_refuses_what_it_does_not_cover(trot_clips, monkeypatch):
    from tiangou.learn import trainer as trainer_mod
    from tiangou.learn.split_update import unsupported

    assert TrainConfig().split_update is False  # the library's default: rsl-rl's update
    assert load_config().train.split_update == "auto"  # conf/train.yaml: the platform's
    with pytest.raises(ConfigError, match="train.split_update"):
        load_config(overrides=["train.split_update=maybe"])
    env, trainer = tiny_trainer(trot_clips)
    try:
        alg = trainer.runner.alg
        assert unsupported(alg) is None
        assert trainer_mod.split_update(alg, False) is None
        monkeypatch.setattr(trainer_mod, "usable_cpus", lambda: 1)
        assert trainer_mod.split_update(alg, "auto") is None  # one CPU: nothing to split onto
        monkeypatch.setattr(trainer_mod, "usable_cpus", lambda: 2)
        split = trainer_mod.split_update(alg, "auto")
        assert split is not None
        split.close()
        monkeypatch.setattr(alg, "use_mixed_precision", True)
        assert unsupported(alg) == "mixed precision"
        assert trainer_mod.split_update(alg, "auto") is None
        with pytest.raises(ConfigError, match=r"train.split_update: true, but .* mixed precision"):
            trainer_mod.split_update(alg, True)
        monkeypatch.setattr(alg, "use_mixed_precision", False)
        monkeypatch.setattr(alg, "optimizer", torch.optim.SGD(alg.actor.parameters(), lr=0.1))
        assert unsupported(alg) == "the optimizer SGD (Adam only)"
    finally:
        trainer.close()
        env.close()
