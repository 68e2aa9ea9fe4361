from __future__ import annotations

import numpy as np
import pytest

from tiangou.errors import ConfigError


def test_paper_space_has_64512_configurations(paper_space):
    assert paper_space.shape == (3, 7, 4, 4, 3, 4, 4, 4)
    assert paper_space.size == 64512
    # 21 network configurations × 3,072 PPO combinations
    assert len(paper_space.subgrid({"activation": None})) == 64512
    base = paper_space.baseline_levels()
    ppo = [f.name for f in paper_space.factors if f.name not in paper_space.architecture]
    assert len(paper_space.subgrid({k: base[k] for k in ppo})) == 21


def test_config_round_trip_and_actor_critic_alike(paper_space, rng):
    for i in rng.integers(0, paper_space.size, 50):
        cfg = paper_space.config(int(i))
        assert cfg["actor_hidden"] == cfg["critic_hidden"]
        assert paper_space.index_of(cfg) == i
    bad = paper_space.config(0) | {"critic_hidden": [1024, 1024]}
    with pytest.raises(ConfigError, match="disagree"):
        paper_space.index_of(bad)
    with pytest.raises(ConfigError, match="not one of"):
        paper_space.index_of(paper_space.config(0) | {"learning_rate": 0.3})


def test_encodings_normalised_log_and_categorical(paper_space):
    for E in paper_space.encodings:
        assert E.min() >= 0 and E.max() <= 1
    lr = paper_space.factor("learning_rate")
    e = lr.encoding()[:, 0]
    # log scale: 1e-5 -> 0, 5e-4 -> 1, 1e-4 exactly where log10 puts it
    assert e[lr.values.index(1e-5)] == 0 and e[lr.values.index(5e-4)] == 1
    assert np.isclose(e[lr.values.index(1e-4)], 1 / np.log10(50))
    act = paper_space.factor("activation").encoding()
    d = ((act[:, None] - act[None]) ** 2).sum(-1)
    assert np.allclose(d[~np.eye(3, dtype=bool)], 2.0)  # every pair equally far apart


def test_command_space_is_the_papers_with_gamma_held_at_a_2s_horizon(paper_space):
    from tiangou.bo.space import SearchSpace
    from tiangou.paths import conf_dir

    space = SearchSpace.from_yaml(conf_dir() / "search_space_command.yaml")
    assert space.size == 64512 // 4 == 16128
    assert space.factor("gamma").values == [0.99]
    for f in paper_space.factors:
        if f.name != "gamma":
            assert space.factor(f.name).values == f.values and space.factor(f.name).kind == f.kind, f.name
    # a one-level factor encodes as a constant: it takes no part in the GP's distances
    enc = space.encode(np.arange(space.size)[:50])
    assert enc.shape[0] == 50 and np.isfinite(enc).all()
    assert space.config(0)["gamma"] == 0.99 and space.baseline_levels()["gamma"] == 0
