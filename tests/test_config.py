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
    for preset in ("quick", "paper"):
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
