"""bo.env, bo.cost and ppo.batch_reading: what they change in a study's file name, and what a trial does under each cost."""

from __future__ import annotations

import pytest

from tiangou.errors import ConfigError

#: the bo keys that came with bo.env and bo.cost
NEW_BO_KEYS = ("env", "cost", "wall_budget_s", "clip_reduce")


def _path(preset, overrides):
    from flows.bo import study_path, trial_settings
    from tiangou.bo import SearchSpace
    from tiangou.config import load_config

    cfg = load_config(preset, overrides)
    return cfg, study_path(cfg, trial_settings(cfg, SearchSpace.from_yaml(cfg.bo.space)))


@pytest.mark.parametrize(("preset", "overrides"), [(None, []), ("quick", []), ("paper", []),
                                                   ("quick", ["train.clips=[/a/b.parquet]", "bo.study=x"]),
                                                   (None, ["bo.objective=synthetic"])])
def test_defaults_keep_the_study_file_name(preset, overrides):
    """At their defaults the new keys change nothing: the hash is the one of the formula before them."""
    from flows.bo import RUN_ONLY_KEYS
    from tiangou.bo import SearchSpace
    from tiangou.config import stable_hash

    cfg, path = _path(preset, overrides)
    bo = cfg.bo.model_dump(mode="json")
    old_key = {k: v for k, v in bo.items() if k not in RUN_ONLY_KEYS and k not in NEW_BO_KEYS}
    if cfg.bo.objective == "synthetic":
        old_settings = {"space": SearchSpace.from_yaml(cfg.bo.space).to_dict(), "synthetic": bo["synthetic"]}
    else:
        train = {**cfg.train.model_dump(mode="json"), **cfg.bo.train}
        train.pop("split_update")  # came later, and stays out of the trials (test_split_update_...)
        ppo = cfg.ppo.model_dump(mode="json")
        assert "batch_reading" not in ppo  # at its default the ppo dump is what it was
        old_settings = {"ppo": ppo, "train": train, "env": cfg.env.model_dump(mode="json"),
                        "clips": [str(c) for c in train.get("clips", [])]}
    assert path.name == f"{cfg.bo.study}-{stable_hash({'bo': old_key, 'objective': old_settings})}.json"


def test_cost_env_and_batch_reading_make_other_studies():
    _, base = _path("quick", [])
    seen = {base.name}
    for overrides in (["bo.cost=per_second"], ["bo.cost=wall_budget"], ["bo.cost=wall_budget", "bo.wall_budget_s=60"],
                      ["bo.env={backend: mujoco}"], ["ppo.batch_reading=minibatches"], ["bo.clip_reduce=min"]):
        _, path = _path("quick", overrides)
        assert path.name not in seen, overrides
        seen.add(path.name)
    # what does nothing keeps the study: a wall budget under cost none, env overrides equal to the env section
    assert _path("quick", ["bo.wall_budget_s=60"])[1] == base
    assert _path("quick", ["bo.env={backend: pybullet}"])[1] == base
    assert _path("quick", ["ppo.batch_reading=samples"])[1] == base
    assert _path("quick", ["bo.clip_reduce=mean"])[1] == base


def test_update_threads_keeps_the_study_and_stays_off_the_trials():
    """The final training's train.update_threads (bitwise the same training) is not the trials' setting."""
    from flows.bo import trial_settings
    from tiangou.bo import SearchSpace

    cfg, path = _path("command", ["train.update_threads=workers"])
    assert cfg.train.update_threads == "workers" and path == _path("command", [])[1]
    assert trial_settings(cfg, SearchSpace.from_yaml(cfg.bo.space))["train"]["update_threads"] is None


def test_split_update_keeps_the_study_and_stays_off_the_trials():
    """train.split_update (a second thread, bitwise the same training) neither names a study nor reaches a trial:
    two trials at once fill the cores, and a trial's TrainConfig without the key runs rsl-rl's update."""
    from flows.bo import trial_settings
    from tiangou.bo import SearchSpace
    from tiangou.learn import TrainConfig

    cfg, path = _path("command", [])
    assert cfg.train.split_update == "auto"  # conf/train.yaml: the final training splits where it can
    for setting in ("true", "false"):
        assert _path("command", [f"train.split_update={setting}"])[1] == path
    train = trial_settings(cfg, SearchSpace.from_yaml(cfg.bo.space))["train"]
    assert "split_update" not in train and TrainConfig.model_validate(train).split_update is False


def test_hstar_is_a_reading_of_the_study_not_part_of_it():
    """bo.hstar picks h* from a finished study: the same file under either reading."""
    cfg, path = _path("command", ["bo.hstar=trials"])
    assert cfg.bo.hstar == "trials" and path == _path("command", [])[1] == _path("command", ["bo.hstar=grid"])[1]
    assert _path("command", [])[0].bo.hstar == "trials"  # the preset's reading (beyond the paper)
    assert _path(None, [])[0].bo.hstar == "grid"  # the default: Algorithm 2 as printed
    with pytest.raises(ConfigError, match=r"bo.*hstar"):
        _path(None, ["bo.hstar=best"])


def test_bo_env_reaches_the_trials_only():
    from flows.bo import trial_settings
    from tiangou.bo import SearchSpace

    cfg, _ = _path("quick", ["bo.env={backend: mujoco, mujoco: {threads: 2}}"])
    settings = trial_settings(cfg, SearchSpace.from_yaml(cfg.bo.space))
    assert settings["env"]["backend"] == "mujoco" and settings["env"]["mujoco"]["threads"] == 2
    assert settings["env"]["mujoco"]["integrator"] == cfg.env.mujoco.integrator  # merged key by key
    assert cfg.env.backend == "pybullet"  # the final training's env section is untouched
    with pytest.raises(ConfigError, match="bo.env"):
        _path("quick", ["bo.env={backend: bullet}"])


def test_cost_needs_the_train_objective():
    from flows.bo import check_study_config
    from tiangou.bo import SearchSpace
    from tiangou.config import load_config

    cfg = load_config(None, ["bo.objective=synthetic", "bo.cost=per_second"])
    with pytest.raises(ConfigError, match="bo.cost=per_second needs bo.objective=train"):
        check_study_config(cfg, SearchSpace.from_yaml(cfg.bo.space))
    with pytest.raises(ConfigError, match="bo.cost"):
        load_config(None, ["bo.cost=seconds"]).section("bo")


def test_clip_reduce_needs_a_trial_on_clips_and_no_per_second_cost():
    from flows.bo import check_study_config
    from tiangou.bo import SearchSpace
    from tiangou.config import load_config

    for overrides, message in ((["bo.objective=synthetic"], "bo.clip_reduce=min needs bo.objective=train"),
                               (["bo.cost=per_second"], "bo.clip_reduce=min with bo.cost=per_second")):
        cfg = load_config(None, ["bo.clip_reduce=min", *overrides])
        with pytest.raises(ConfigError, match=message):
            check_study_config(cfg, SearchSpace.from_yaml(cfg.bo.space))
    with pytest.raises(ConfigError, match="bo.clip_reduce"):
        load_config(None, ["bo.clip_reduce=median"]).section("bo")


def test_worst_clip_return_reads_the_per_clip_returns():
    from tasks.bo import worst_clip_return

    metrics = {"average_return": 30.0, "clip.stand.return": 50.0, "clip.stand.survival": 1.0,
               "clip.trot.return": 10.0, "clip.turn_left.return": 30.0}
    assert worst_clip_return(metrics) == 10.0
    with pytest.raises(ConfigError, match="no per-clip returns"):
        worst_clip_return({"average_return": 3.0})


#: a trial at its smallest: 32x32 networks, 2 envs x 8 steps, one short evaluation episode
TINY_SETTINGS = {"train": {"num_envs": 2, "num_steps_per_env": 8, "total_env_steps": 16, "save_interval": 1000,
                           "eval_episodes": 1, "eval_max_steps": 10}}
TRIAL = {"activation": "relu", "actor_hidden": [32, 32], "critic_hidden": [32, 32], "learning_rate": 1e-4,
         "clip": 0.2, "epochs": 1, "batch_size": 8, "gamma": 0.95, "lam": 0.95}


def _trial(cost: dict | None, clips: list[str] | None = None, **extra):
    from tasks.bo import bo_trial
    from tasks.tracking import tracked_run
    from tiangou.config import load_config

    cfg = load_config(None, [f"train.{k}={v}" for k, v in TINY_SETTINGS["train"].items()])
    settings = {"ppo": cfg.ppo.model_dump(mode="json"), "train": cfg.train.model_dump(mode="json"),
                "env": cfg.env.model_dump(mode="json"), "clips": clips or [], **extra}
    if clips:
        settings["train"]["clips"] = clips
        settings["train"]["eval_episodes"] = 2  # one episode per clip
    if cost:
        settings["cost"] = cost
    with tracked_run("tiangou-test-bo-cost", "study") as parent:
        return bo_trial.fn(0, TRIAL, "train", settings, "tiangou-test-bo-cost", parent.run_id)


def test_per_second_cost_divides_the_gain_over_the_untrained_policy():
    out = _trial({"mode": "per_second"})
    assert out["status"] == "ok", out
    gain = out["average_return"] - out["untrained_return"]
    assert out["value"] == pytest.approx(gain / out["learn_seconds"])
    from tasks.tracking import client

    run = client().get_run(out["mlflow_run_id"])
    assert run.data.tags["bo.cost"] == "per_second"
    assert run.data.metrics["objective_value"] == pytest.approx(out["value"])
    assert "untrained_return" in run.data.metrics


def test_wall_budget_cost_trains_for_seconds_not_steps():
    out = _trial({"mode": "wall_budget", "wall_budget_s": 1.0})
    assert out["status"] == "ok", out
    assert out["learn_seconds"] >= 1.0
    assert out["env_steps"] > TINY_SETTINGS["train"]["total_env_steps"]  # past the step budget: the clock ended it
    assert out["value"] == out["average_return"]
    plain = _trial(None)  # no cost: the step budget, the return as the value
    assert plain["env_steps"] == 16 and plain["value"] == plain["average_return"] and "untrained_return" not in plain


def test_clip_reduce_min_scores_a_trial_by_its_worst_clip(tmp_path, tiangou_spec):
    from tasks.tracking import client
    from tiangou.learn.clip_metrics import per_clip_from_metrics
    from tiangou.sim.reference import synthetic_trot_clip

    clips = []
    for name, speed in (("stand", 0.0), ("trot", 0.6)):
        clip = synthetic_trot_clip(tiangou_spec, seconds=1.5, fps=50.0, speed=speed)
        clips.append(str(clip.save(tmp_path / f"{name}.parquet")))
    out = _trial(None, clips, clip_reduce="min")
    assert out["status"] == "ok", out
    run = client().get_run(out["mlflow_run_id"])
    returns = {k: v["return"] for k, v in per_clip_from_metrics(
        {k[len("eval."):]: v for k, v in run.data.metrics.items() if k.startswith("eval.")}).items()}
    assert len(returns) == 2 and len(set(returns.values())) == 2
    assert out["value"] == pytest.approx(min(returns.values())) and out["value"] < max(returns.values())
    assert out["average_return"] == pytest.approx(run.data.metrics["eval.average_return"])
    assert run.data.metrics["objective_value"] == pytest.approx(out["value"])
    assert run.data.tags["bo.clip_reduce"] == "min"
