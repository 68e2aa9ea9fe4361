"""The typed config → rsl-rl train_cfg mapping, the batch-size rule, and the paper's tables in conf/ppo."""

from __future__ import annotations

import pytest

from tiangou.config import load_config, read_yaml
from tiangou.errors import ConfigError
from tiangou.learn import PPOConfig, TrainConfig, minibatch_plan, train_cfg
from tiangou.paths import conf_dir


def test_exact_division():
    plan = minibatch_plan(16, 24, 64)
    assert (plan.rollout, plan.num_mini_batches, plan.mini_batch_size, plan.unused) == (384, 6, 64, 0)
    assert plan.exact


@pytest.mark.parametrize(("envs", "steps", "batch", "count", "size", "unused"), [
    (10, 10, 64, 2, 50, 0),     # 100/64 = 1.56 -> 2 mini-batches of 50
    (10, 10, 30, 3, 33, 1),     # 3.33 -> 3 of 33, one sample left out
    (7, 9, 10, 6, 10, 3),       # 6.3 -> 6 of 10, 3 left out
    (4, 8, 256, 1, 32, 0),      # larger than the rollout: one mini-batch of all of it
    (5, 5, 10, 3, 8, 1),        # 2.5 rounds half up to 3
])
def test_non_divisible_sizes_round_to_nearest(envs, steps, batch, count, size, unused):
    plan = minibatch_plan(envs, steps, batch)
    assert (plan.num_mini_batches, plan.mini_batch_size, plan.unused) == (count, size, unused)
    assert plan.unused < plan.num_mini_batches  # never more than one sample per mini-batch is lost
    assert plan.num_mini_batches * plan.mini_batch_size + plan.unused == plan.rollout
    assert not plan.exact


def test_train_cfg_maps_every_knob():
    ppo = PPOConfig(activation="elu", actor_hidden_dims=[256, 512], critic_hidden_dims=[1024, 1024],
                    learning_rate=5e-5, clip_param=0.3, num_learning_epochs=3, batch_size=32, gamma=0.93,
                    lam=0.96, schedule="adaptive")
    train = TrainConfig(num_envs=8, num_steps_per_env=16, save_interval=7)
    cfg = train_cfg(ppo, train, logger={"class_name": "x:Y", "run_id": "r"})
    assert cfg["num_steps_per_env"] == 16 and cfg["save_interval"] == 7
    assert cfg["obs_groups"] == {"actor": ["policy"], "critic": ["critic"]}
    assert cfg["actor"]["hidden_dims"] == [256, 512] and cfg["critic"]["hidden_dims"] == [1024, 1024]
    assert cfg["actor"]["activation"] == cfg["critic"]["activation"] == "elu"
    assert cfg["actor"]["distribution_cfg"]["class_name"].endswith("GaussianDistribution")
    assert "distribution_cfg" not in cfg["critic"]
    alg = cfg["algorithm"]
    assert (alg["learning_rate"], alg["clip_param"], alg["num_learning_epochs"], alg["gamma"], alg["lam"]) == (
        5e-5, 0.3, 3, 0.93, 0.96)
    assert alg["num_mini_batches"] == 4 and alg["schedule"] == "adaptive"
    assert cfg["logger"] == {"class_name": "x:Y", "run_id": "r"}


def test_baseline_and_paper_optimum_match_tables():
    base = load_config().ppo
    assert (base.activation, base.actor_hidden_dims, base.critic_hidden_dims) == ("relu", [512, 512], [512, 512])
    assert (base.learning_rate, base.clip_param, base.num_learning_epochs, base.batch_size, base.gamma, base.lam) == (
        1e-5, 0.2, 1, 64, 0.95, 0.95)
    assert base.schedule == "fixed"
    best = PPOConfig.model_validate(read_yaml(conf_dir() / "ppo" / "paper_optimum.yaml"))
    assert (best.actor_hidden_dims, best.critic_hidden_dims, best.clip_param, best.batch_size) == (
        [512, 256], [512, 256], 0.1, 128)
    assert (best.activation, best.learning_rate, best.gamma, best.lam, best.num_learning_epochs) == (
        "relu", 1e-5, 0.95, 0.95, 1)


def test_bad_values_are_rejected_naming_the_key():
    with pytest.raises(ConfigError, match="ppo.activation"):
        load_config(overrides=["ppo.activation=sigmoid"])
    with pytest.raises(ConfigError, match="ppo.actor_hidden_dims"):
        load_config(overrides=["ppo.actor_hidden_dims=[]"])
    with pytest.raises(ConfigError, match="train.num_envs"):
        load_config(overrides=["train.num_envs=0"])


def test_iterations_cover_the_budget():
    t = TrainConfig(num_envs=16, num_steps_per_env=24, total_env_steps=1000)
    assert t.batch_per_iteration == 384 and t.iterations == 3  # ceil(1000 / 384)


@pytest.mark.parametrize(("reading", "count", "size"), [("samples", 48, 32), ("minibatches", 32, 48)])
def test_batch_reading_gives_the_stated_minibatch_count(reading, count, size):
    """64 envs x 24 steps = 1536 samples, batch size 32: 48 mini-batches of 32 samples, or 32 of 48."""
    plan = minibatch_plan(64, 24, 32, reading)
    assert (plan.num_mini_batches, plan.mini_batch_size, plan.unused, plan.reading) == (count, size, 0, reading)
    assert plan.exact
    ppo = PPOConfig(batch_size=32, batch_reading=reading)
    assert train_cfg(ppo, TrainConfig(num_envs=64, num_steps_per_env=24))["algorithm"]["num_mini_batches"] == count


def test_minibatch_reading_caps_at_the_rollout_and_reports_leftovers():
    assert minibatch_plan(2, 8, 32, "minibatches").num_mini_batches == 16  # 16 samples: 16 mini-batches of one
    plan = minibatch_plan(10, 10, 64, "minibatches")
    assert (plan.num_mini_batches, plan.mini_batch_size, plan.unused) == (64, 1, 36) and not plan.exact
    with pytest.raises(ValueError, match="batch reading"):
        minibatch_plan(10, 10, 64, "rows")


def test_default_batch_reading_keeps_the_ppo_hash():
    """At its default the reading is left out of the section's dump, so cache keys and study files stand."""
    from tiangou.config import stable_hash

    cfg = load_config()
    assert cfg.ppo.batch_reading == "samples" and "batch_reading" not in cfg.ppo.model_dump(mode="json")
    dump = cfg.ppo.model_dump(mode="json")
    assert set(dump) == set(PPOConfig.model_fields) - {"batch_reading"}  # every other field, as before the key
    assert cfg.hash("ppo") == stable_hash(dump)
    other = load_config(None, ["ppo.batch_reading=minibatches"])
    assert other.ppo.model_dump(mode="json")["batch_reading"] == "minibatches"
    assert other.hash("ppo") != cfg.hash("ppo")
    assert PPOConfig.model_validate(other.ppo.model_dump(mode="json")).batch_reading == "minibatches"
    with pytest.raises(ConfigError, match="ppo.batch_reading"):
        load_config(None, ["ppo.batch_reading=rows"]).section("ppo")
