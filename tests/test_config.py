"""Typed config: presets, --set overrides, stable hashes, errors naming the key."""

from __future__ import annotations

import pytest

from flows.sections import register_flow_sections
from tiangou.config import load_config, parse_override, stable_hash
from tiangou.errors import ConfigError

register_flow_sections()  # run, transfer, sweep, compare: what every entry point of flows/ loads


def test_override_changes_value_and_hash():
    base = load_config()
    other = load_config(overrides=["run.seed=7"])
    assert other.run.seed == 7 and base.run.seed is None
    assert base.hash("run") != other.hash("run")
    assert base.hash("robots") == other.hash("robots")


def test_hash_is_stable_and_order_free():
    assert load_config().hash("run") == load_config().hash("run")
    assert stable_hash({"a": 1, "b": [1, 2]}) == stable_hash({"b": [1, 2], "a": 1})


def test_override_values_parse_as_yaml():
    assert parse_override("robots.cards=[go1]") == ("robots", ["cards"], ["go1"])
    assert parse_override("run.log_artifacts=false")[2] is False


def test_unknown_key_named():
    with pytest.raises(ConfigError, match=r"run\.sed: unknown key"):
        load_config(overrides=["run.sed=3"])


def test_wrong_type_named():
    with pytest.raises(ConfigError, match=r"run\.seed: .*integer"):
        load_config(overrides=["run.seed=abc"])


def test_unknown_section_and_bad_syntax():
    with pytest.raises(ConfigError, match="unknown configuration section 'nope'"):
        load_config(overrides=["nope.x=1"])
    with pytest.raises(ConfigError, match="expected section.key=value"):
        load_config(overrides=["seed"])


def test_presets_load_and_unknown_preset_fails():
    from tiangou.paths import conf_dir

    every = sorted(p.stem for p in (conf_dir() / "presets").glob("*.yaml"))
    assert {"quick", "paper", "command", "command_walk", "feasible"} <= set(every)
    for preset in [*every, "command+feasible"]:
        cfg = load_config(preset)
        for name in cfg.to_dict():
            cfg.section(name)
    with pytest.raises(ConfigError, match="unknown preset 'fast'"):
        load_config("fast")


def test_every_section_file_validates():
    cfg = load_config()
    data = cfg.to_dict()
    assert "run" in data and "robots" in data


def test_run_seed_seeds_every_stage_unless_a_stage_sets_its_own():
    base = load_config()
    assert (base.train.seed, base.bo.seed) == (0, 0)
    seeded = load_config(overrides=["run.seed=3"])
    assert (seeded.train.seed, seeded.bo.seed) == (3, 3)
    assert seeded.hash("train") != base.hash("train")  # so the seed is part of every stage's cache key
    own = load_config(overrides=["run.seed=3", "train.seed=5"])
    assert (own.train.seed, own.bo.seed) == (5, 3)


def _conf_with_presets(tmp_path, presets: dict[str, str]):
    """A copy of conf/ with extra preset files (so a test can write its own without touching the project's)."""
    import shutil

    from tiangou.paths import conf_dir

    conf = tmp_path / "conf"
    shutil.copytree(conf_dir(), conf)
    for name, text in presets.items():
        (conf / "presets" / f"{name}.yaml").write_text(text)
    return conf


def test_presets_compose_by_extends_and_by_plus(tmp_path):
    from tiangou.config import Config

    conf = _conf_with_presets(tmp_path, {
        "base": "run: {seed: 1}\ntrain: {num_envs: 8, total_env_steps: 100}\n",
        "over": "extends: base\ntrain: {num_envs: 16}\n",
        "other": "train: {total_env_steps: 300}\nrun: {seed: 4}\n",
        "both": "extends: [over, other]\ntrain: {workers: 2}\n",
    })
    over = Config(preset="over", conf=conf)
    assert (over.run.seed, over.train.num_envs, over.train.total_env_steps) == (1, 16, 100)  # the base under it
    plus = Config(preset="over+other", conf=conf)  # other over over
    assert (plus.run.seed, plus.train.num_envs, plus.train.total_env_steps) == (4, 16, 300)
    assert Config(preset="other+over", conf=conf).run.seed == 1  # the order is the merge order
    both = Config(preset="both", conf=conf)
    assert (both.run.seed, both.train.num_envs, both.train.total_env_steps, both.train.workers) == (4, 16, 300, 2)
    assert both.to_dict() == Config(preset="over+other", conf=conf, overrides=["train.workers=2"]).to_dict()


def test_preset_composition_errors_name_the_file(tmp_path):
    from tiangou.config import Config

    conf = _conf_with_presets(tmp_path, {
        "loop_a": "extends: loop_b\n", "loop_b": "extends: loop_a\n",
        "stray": "extends: nowhere\n", "badext": "extends: {a: 1}\n", "x": "run: {seed: 2}\n",
    })
    with pytest.raises(ConfigError, match=r"loop_a\.yaml: extends: a cycle \(loop_a -> loop_b -> loop_a\)"):
        Config(preset="loop_a", conf=conf)
    with pytest.raises(ConfigError, match=r"unknown preset 'nowhere' \(extended by stray\)"):
        Config(preset="stray", conf=conf)
    with pytest.raises(ConfigError, match=r"badext\.yaml: extends: expected a preset name or a list"):
        Config(preset="badext", conf=conf)
    with pytest.raises(ConfigError, match="an empty name"):
        Config(preset="x+", conf=conf)
    with pytest.raises(ConfigError, match="unknown preset 'y'"):
        Config(preset="x+y", conf=conf)


def test_the_command_walk_preset_is_the_measured_one_training_recipe():
    """conf/presets/command_walk.yaml is the command preset trained on the ppo section of
    conf/ppo/command_walk.yaml as it is (no study), section by section; the command preset carries the budget of
    the flow run docs/training.md measured (128 envs over 2 workers, 1.6M env steps, no payload, the pick every
    20th checkpoint from 200)."""
    from tiangou.config import read_yaml
    from tiangou.paths import conf_dir

    walk = read_yaml(conf_dir() / "ppo" / "command_walk.yaml")
    measured = [f"ppo.{k}={v!r}" if isinstance(v, str) else f"ppo.{k}={v}" for k, v in walk.items()]
    measured += ["transfer.ppo_from=baseline"]
    preset, flow_run = load_config("command_walk"), load_config("command", measured)
    for name in flow_run.to_dict():
        assert preset.section(name).model_dump() == flow_run.section(name).model_dump(), name
    assert preset.hash("train") == flow_run.hash("train") and preset.hash("env") == flow_run.hash("env")
    assert preset.ppo.gamma == 0.99 and preset.transfer.ppo_source == "baseline"
    assert (preset.train.num_envs, preset.train.workers, preset.train.total_env_steps) == (128, 2, 1_600_000)
    assert list(preset.env.randomization.payload_kg) == [0.0, 0.0]
    assert (preset.transfer.pick.every, preset.transfer.pick.start) == (20, 200)
    assert load_config("command").ppo.learning_rate != preset.ppo.learning_rate  # the preset does change the ppo


def test_the_command_preset_runs_the_committed_studys_definition():
    """The command preset's bo stage runs the study that docs/bo-study-command-trot.json records: its space, mode,
    seed, GP and trial count, its trials on the forward Trot on MuJoCo with the payload they ran under, h* read
    among the trials; the final training keeps its own env (no payload) and budget."""
    import json
    from pathlib import Path

    import flows.sections  # noqa: F401  (registers the transfer section)
    from flows.bo import trial_settings
    from tiangou.bo import SearchSpace

    cfg = load_config("command")
    committed = json.loads((Path(__file__).parents[1] / "docs" / "bo-study-command-trot.json").read_text())
    assert committed["space"] == SearchSpace.from_yaml(cfg.bo.space).to_dict()
    assert (committed["mode"], committed["seed"], len(committed["trials"])) == (cfg.bo.mode, cfg.bo.seed, cfg.bo.trials)
    assert committed["gp"] == cfg.bo.gp.model_dump(mode="json")
    assert cfg.transfer.ppo_source == "bo" and cfg.transfer.bo_gaits == ["Trot"] and cfg.bo.hstar == "trials"
    trials = trial_settings(cfg, SearchSpace.from_yaml(cfg.bo.space))
    assert trials["env"]["backend"] == "mujoco" and trials["env"]["start"]["stand"] == 0.0
    assert trials["env"]["randomization"]["payload_kg"] == [0.0, 40.0]
    assert (trials["train"]["total_env_steps"], trials["train"]["num_envs"]) == (200_000, 32)
    assert list(cfg.env.randomization.payload_kg) == [0.0, 0.0] and cfg.train.total_env_steps == 1_600_000


def test_the_command_walk_feasible_preset_is_the_measured_run_and_feasible_stands():
    """command_walk_feasible = command_walk with the feasible clips' options, as the flow run of docs/training.md
    set them; the feasible preset, now extending feasible_clips, keeps its own sections."""
    feasibility = ["retarget.root_anchor=centre", "retarget.feasibility.timing.enabled=true",
                   "retarget.feasibility.timing.duty=0.7", "retarget.feasibility.pivot.enabled=true",
                   "retarget.feasibility.posture.enabled=true", "retarget.feasibility.posture.raise_m=auto",
                   "retarget.feasibility.posture.max_ratio=0.7", "retarget.feasibility.posture.max_raise_m=0.10",
                   "retarget.feasibility.posture.inset_m=0.08", "env.gravity_offset_share=com"]
    preset, run = load_config("command_walk_feasible"), load_config("command_walk", feasibility)
    for name in run.to_dict():
        assert preset.section(name).model_dump() == run.section(name).model_dump(), name
    assert load_config("command_walk+feasible_clips").to_dict() == preset.to_dict()
    feasible = load_config("feasible")
    assert feasible.retarget.root_anchor == "centre" and feasible.env.gravity_offset_share == "com"
    assert feasible.train.num_envs == 32 and feasible.env.reward.command.weight == load_config().env.reward.command.weight
