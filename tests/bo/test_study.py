"""Study: suggestions, failures, persistence and resumption, hierarchical phases."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import spearmanr

from tiangou.bo import GPConfig, HierarchicalConfig, Study, SyntheticObjective


def test_batch_suggestions_are_distinct_and_skip_pending(small_space):
    study = Study(small_space, GPConfig(fit=False), seed=3)
    first = study.suggest(q=4)
    second = study.suggest(q=4)
    idx = [small_space.index_of(c) for c in first + second]
    assert len(set(idx)) == 8
    assert len(study.pending()) == 8
    # asynchronous observe: results arrive in any order
    for c in reversed(second):
        study.observe(c, 1.0)
    assert len(study.completed()) == 4 and len(study.pending()) == 4


def test_exhausted_space_returns_fewer(small_space):
    study = Study(small_space, GPConfig(fit=False))
    seen = set()
    while True:
        batch = study.suggest(q=10)
        if not batch:
            break
        for c in batch:
            seen.add(small_space.index_of(c))
            study.observe(c, float(len(seen)))
    assert len(seen) == small_space.size == len(study.completed())


def test_failed_trial_is_recorded_and_not_retried(small_space):
    study = Study(small_space, GPConfig(fit=False), seed=1)
    [c] = study.suggest()
    study.observe(c, float("nan"))  # a diverged run
    [c2] = study.suggest()
    study.fail(c2, "crash")
    assert [t.status for t in study.trials] == ["failed", "failed"]
    assert "non-finite" in study.trials[0].error and study.trials[1].error == "crash"
    bad = {small_space.index_of(c), small_space.index_of(c2)}
    for _ in range(20):
        for cfg in study.suggest(q=3):
            assert small_space.index_of(cfg) not in bad
            study.observe(cfg, 1.0)
    assert study.gp.n == len(study.completed()) == 60


def test_killed_study_resumes_without_losing_or_repeating(small_space, tmp_path):
    path = tmp_path / "study.json"
    obj = SyntheticObjective(small_space, "bumps", seed=2, noise_sd=0.0)
    study = Study(small_space, GPConfig(fit=True, refit_every=3, min_fit_obs=3), seed=5, path=path)
    done = []
    for _ in range(3):
        batch = study.suggest(q=2)
        for c in batch:
            study.observe(c, obj(c))
            done.append(small_space.index_of(c))
    running = study.suggest(q=2)  # the process dies while these two trials run
    study.observe(running[0], obj(running[0]))
    done.append(small_space.index_of(running[0]))
    mean_before = study.gp.mean()
    del study

    resumed = Study.load(path)
    assert [t.index for t in resumed.completed()] == done
    assert [t.config for t in resumed.pending()] == [running[1]]
    assert np.allclose(resumed.gp.mean(), mean_before, atol=1e-8)
    # the interrupted trial runs again; new suggestions never repeat a completed one
    resumed.observe(running[1], obj(running[1]))
    later = [small_space.index_of(c) for c in resumed.suggest(q=5)]
    assert not set(later) & set(done) and len(set(later)) == 5
    data = json.loads(path.read_text())
    assert len(data["trials"]) == 13 and sum(t["status"] == "complete" for t in data["trials"]) == 8


def _synthetic_study(space, rounds):
    """A full-mode study after ``rounds`` batches of 2 on the ppo-like synthetic objective (which diverges)."""
    obj = SyntheticObjective(space, "ppo_like", seed=0, noise_sd=0.05, divergence=True)
    study = Study(space, GPConfig(fit=True, refit_every=5), seed=0)
    noise = np.random.default_rng(0)
    for _ in range(rounds):
        for c in study.suggest(q=2):
            study.observe(c, obj(c, noise))
    return study, obj


def test_full_mode_finds_good_configs_and_best_is_posterior_argmax(paper_space):
    study, obj = _synthetic_study(paper_space, 12)
    best = study.best()
    mean = study.gp.mean()
    mean[[t.index for t in study.failed()]] = -np.inf  # h* is never a configuration that failed
    assert study.best_index() == int(np.argmax(mean))
    # after 24 of 64,512 points the posterior mean already ranks the whole grid with the truth
    assert spearmanr(study.gp.mean(), obj.values).correlation > 0.15  # an unfitted model ranks at ~0
    assert paper_space.index_of(best) == study.best_index()
    table = study.posterior_table(top=5)
    assert [r["rank"] for r in table] == [1, 2, 3, 4, 5]
    assert table[0]["posterior_mean"] >= table[-1]["posterior_mean"]


def test_hstar_among_the_trials_is_the_best_posterior_mean_a_trial_ran(paper_space):
    """best_index("trials"): the highest posterior mean among configurations completed trials ran, where the
    grid's argmax (Algorithm 2 as printed) may be one no trial ran; a failed trial's configuration is never h*."""
    study, _ = _synthetic_study(paper_space, 8)
    ran = sorted({t.index for t in study.completed()})
    mean = study.gp.mean()
    among = study.best_index("trials")
    assert among in ran and among == ran[int(np.argmax(mean[ran]))]
    assert study.best("trials") == paper_space.config(among)
    grid = study.best_index("grid")
    assert mean[grid] >= mean[among]
    assert grid not in ran  # 16 trials on 64,512 points: the grid's best is an extrapolation here
    assert among not in {t.index for t in study.failed()} - set(ran)
    with pytest.raises(ValueError, match="among='best'"):
        study.best_index("best")


def test_hierarchical_phases(paper_space, tmp_path):
    cfg = HierarchicalConfig(arch_trials=4, ppo_trials=6, pool_architectures=4, pool_ppo=7)
    obj = SyntheticObjective(paper_space, "ppo_like", seed=1, noise_sd=0.05)
    study = Study(paper_space, GPConfig(fit=False), mode="hierarchical", hierarchical=cfg, seed=0,
                  path=tmp_path / "h.json")
    noise = np.random.default_rng(0)
    for _ in range(16):
        for c in study.suggest(q=3):
            study.observe(c, obj(c, noise))
    phases = [t.phase for t in study.trials]
    assert phases[:4] == ["arch"] * 4 and phases[4:10] == ["ppo"] * 6 and set(phases[10:]) == {"pool"}
    cand = study.schedule.candidates
    assert len(cand["arch"]) == 21 and len(cand["ppo"]) == 3072 and len(set(cand["pool"].tolist())) == 28
    base = paper_space.baseline
    for t in study.trials[:4]:  # PPO knobs at baseline while the network is searched
        assert t.config["learning_rate"] == base["learning_rate"] and t.config["gamma"] == base["gamma"]
    nets = {(t.config["activation"], tuple(t.config["actor_hidden"])) for t in study.trials[4:10]}
    assert len(nets) == 1
    # 38 pool trials over 28 candidates: repeats are allowed there, and h* is in the pool
    assert len(study.trials) == 48
    assert study.best_index() in set(cand["pool"].tolist())
    resumed = Study.load(tmp_path / "h.json")
    assert np.array_equal(resumed.schedule.candidates["pool"], cand["pool"])


def test_hierarchical_phase_with_too_few_candidates_hands_on(paper_space):
    # 25 network trials but only 21 networks: the last 4 go to the next phase
    cfg = HierarchicalConfig(arch_trials=25, ppo_trials=3)
    study = Study(paper_space, GPConfig(fit=False), mode="hierarchical", hierarchical=cfg)
    for _ in range(6):
        for c in study.suggest(q=5):
            study.observe(c, 1.0)
    phases = [t.phase for t in study.trials]
    assert len(phases) == 30 and phases[:21] == ["arch"] * 21 and phases[21:28] == ["ppo"] * 7
