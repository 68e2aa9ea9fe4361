"""Checkpoints are read with ``weights_only=True``: the trainer's own load and resume, a pickle refused.

The malicious checkpoint's object would create a marker file when unpickled (a harmless stand-in
for running arbitrary code); every test asserts the marker is never created.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from tiangou.errors import DataError, UnsafeCheckpoint
from tiangou.learn import EnvConfig, PolicyTrainer, PPOConfig, TrainConfig, load_actor, make_env
from tiangou.learn.checkpoint import RESUME_KEYS, read_checkpoint
from tiangou.learn.run import train_policy

PPO = PPOConfig(actor_hidden_dims=[32, 32], critic_hidden_dims=[32, 32], learning_rate=1e-3, batch_size=8,
                num_learning_epochs=1)


def _touch(path: str) -> None:
    Path(path).write_text("unpickled")


class MarkerOnUnpickle:
    """Unpickling this calls ``_touch(marker)``: what an attacker's ``__reduce__`` would do with ``os.system``."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return _touch, (self.marker,)


@pytest.fixture()
def trained(trot_clips, tmp_path):
    """A platform checkpoint after 2 iterations, and the trainer that wrote it."""
    env = make_env(EnvConfig(), trot_clips, 2, seed=0)
    trainer = PolicyTrainer(env, PPO, TrainConfig(num_envs=2, num_steps_per_env=8, total_env_steps=48),
                            log_dir=str(tmp_path / "first"))
    trainer.learn(2)
    path = trainer.save(str(tmp_path / "model_2.pt"))
    env.close()
    return trainer, Path(path)


def _malicious(good: Path, out: Path, marker: Path) -> Path:
    """``good``'s checkpoint with a pickled object beside its state dicts (a tampered download)."""
    data = torch.load(good, weights_only=True)
    data["infos"] = {"env_steps": 32, "note": MarkerOnUnpickle(marker)}
    torch.save(data, out)
    return out


def test_platform_checkpoint_is_plain_data_and_left_no_temp_file(trained):
    _, path = trained
    data = torch.load(path, weights_only=True)  # what read_checkpoint does; raises if anything is pickled
    assert set(RESUME_KEYS) <= set(data) and data["iter"] == 2 and data["infos"]["env_steps"] == 32
    assert any(k.startswith("obs_normalizer.") for k in data["actor_state_dict"])  # normalisers travel along
    assert not [p for p in path.parent.iterdir() if p.name.endswith(".partial")]
    with zipfile.ZipFile(path) as z:  # the folder is torch's fixed one, not the unique temp name's
        assert {n.split("/", 1)[0] for n in z.namelist()} == {"archive"}


def test_the_same_state_saves_the_same_bytes(trained, tmp_path):
    """Two saves of one state are one file: a cache keyed by a checkpoint's SHA-256 (the pick) can hit."""
    trainer, path = trained
    again = Path(trainer.save(str(tmp_path / "elsewhere" / "model_again.pt")))
    assert again.read_bytes() == Path(path).read_bytes()


def test_resume_restores_what_rsl_rl_load_restores(trained, trot_clips, tmp_path):
    """Our weights_only resume equals rsl-rl's own ``OnPolicyRunner.load`` (safe here: our own file)."""
    first, path = trained
    train = TrainConfig(num_envs=2, num_steps_per_env=8, total_env_steps=48)
    env = make_env(EnvConfig(), trot_clips, 2, seed=1)
    try:
        ours = PolicyTrainer(env, PPO, train, log_dir=str(tmp_path / "ours"))
        ours.load(str(path))
        theirs = PolicyTrainer(env, PPO, train, log_dir=str(tmp_path / "theirs"))
        infos = theirs.runner.load(str(path), map_location="cpu")
        assert infos == {"env_steps": 32, "iterations": 2, "obs_dim": env.num_obs, "num_actions": 12}
        assert ours.runner.current_learning_iteration == theirs.runner.current_learning_iteration == 2
        assert (ours.iteration, ours.env_steps) == (2, 32)
        for name in ("_raw_actor", "_raw_critic"):
            a, b = getattr(ours.runner.alg, name).state_dict(), getattr(theirs.runner.alg, name).state_dict()
            assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
        oa, ob = ours.runner.alg.optimizer.state_dict(), theirs.runner.alg.optimizer.state_dict()
        assert oa["param_groups"] == ob["param_groups"]
        for k, st in oa["state"].items():
            assert all(torch.equal(v, ob["state"][k][n]) for n, v in st.items())
        assert ours.learning_rate == theirs.learning_rate == first.learning_rate
        # and the resumed run trains on from there
        stats = ours.learn(1)
        assert stats[0].iteration == 2 and stats[0].env_steps == 48
    finally:
        env.close()


def test_train_policy_resumes_from_a_platform_checkpoint(trained, trot_clips, tmp_path):
    _, path = trained
    out = train_policy(PPO, TrainConfig(num_envs=2, num_steps_per_env=8, total_env_steps=48), EnvConfig(),
                       trot_clips, str(tmp_path / "resumed"), resume_from=str(path))
    assert out.iterations == 3 and out.env_steps == 48 and out.initial_checkpoint is None
    assert torch.load(out.checkpoint, weights_only=True)["iter"] == 3


def test_malicious_checkpoint_is_refused_everywhere_and_never_runs(trained, trot_clips, tmp_path):
    _, good = trained
    marker = tmp_path / "pwned"
    bad = _malicious(good, tmp_path / "model_evil.pt", marker)
    # the crafted object really does run when unpickled freely (so the test would notice a free load)
    probe = _malicious(good, tmp_path / "probe.pt", tmp_path / "probe-marker")
    torch.load(probe, weights_only=False)
    assert (tmp_path / "probe-marker").exists()

    with pytest.raises(UnsafeCheckpoint) as err:
        read_checkpoint(bad)
    message = str(err.value)
    assert str(bad) in message and "refused" in message and "arbitrary code" in message
    assert "MarkerOnUnpickle" in message or "_touch" in message  # names what it would have run
    assert isinstance(err.value, DataError)  # the CLI prints it, exit 2, no traceback

    with pytest.raises(UnsafeCheckpoint, match="refused"):
        load_actor(bad, PPO)  # evaluation and export
    env = make_env(EnvConfig(), trot_clips, 2, seed=0)
    try:
        trainer = PolicyTrainer(env, PPO, TrainConfig(num_envs=2, num_steps_per_env=8), log_dir=str(tmp_path / "r"))
        with pytest.raises(UnsafeCheckpoint, match="refused"):
            trainer.load(str(bad))  # resume
    finally:
        env.close()
    with pytest.raises(UnsafeCheckpoint):
        train_policy(PPO, TrainConfig(num_envs=2, num_steps_per_env=8), EnvConfig(), trot_clips,
                     str(tmp_path / "t"), resume_from=str(bad))
    assert not marker.exists()


def test_corrupt_and_foreign_checkpoints_are_data_errors(trained, tmp_path):
    _, good = trained
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[:200])
    # garbage of every kind: random bytes trip the unpickler in different ways (IndexError, KeyError, ...)
    rng = np.random.default_rng(0)
    garbage = []
    for i in range(40):
        g = tmp_path / f"garbage{i}.pt"
        g.write_bytes(rng.integers(0, 256, size=int(rng.integers(1, 200)), dtype=np.uint8).tobytes())
        garbage.append((g, "not a readable torch checkpoint"))
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, other)
    for path, why in ((truncated, "not a readable torch checkpoint"), *garbage, (other, "no actor_state_dict")):
        with pytest.raises(DataError, match=why) as err:
            read_checkpoint(path)
        assert not isinstance(err.value, UnsafeCheckpoint) and str(path) in str(err.value)
    with pytest.raises(DataError, match="critic_state_dict"):
        read_checkpoint(_actor_only(good, tmp_path / "actor_only.pt"), RESUME_KEYS)  # fine for load_actor, not a resume


def _actor_only(good: Path, out: Path) -> Path:
    torch.save({"actor_state_dict": torch.load(good, weights_only=True)["actor_state_dict"]}, out)
    return out


def test_resume_of_another_architecture_names_the_file(trained, trot_clips, tmp_path):
    _, path = trained
    env = make_env(EnvConfig(), trot_clips, 2, seed=0)
    try:
        wide = PolicyTrainer(env, PPO.model_copy(update={"actor_hidden_dims": [64, 64]}),
                             TrainConfig(num_envs=2, num_steps_per_env=8), log_dir=str(tmp_path / "w"))
        with pytest.raises(DataError, match="does not fit this run's networks") as err:
            wide.load(str(path))
        assert str(path) in str(err.value)
    finally:
        env.close()
