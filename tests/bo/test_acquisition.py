"""The surrogate's options and the acquisitions: kernels, the fit's gradient and hyperprior, log EI, the
trust region, and the study file's versions."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import norm

from tiangou.bo import GPConfig, GridGP, KernelParams, Study
from tiangou.bo.acquisition import (
    hamming_ball,
    incumbent,
    log_ei,
    log_h,
    logei_batch,
    observed_mean,
    replay_radius,
    thompson_trust_region,
)
from tiangou.bo.fit import _Objective, bounds_for, fit_hyperparameters
from tiangou.bo.kernel import correlation
from tiangou.errors import DataError


def _gp(space, rng, kernel="rbf", n=12, noise=0.05):
    gp = GridGP(space, KernelParams(1.0, rng.uniform(0.3, 1.2, len(space.factors))), noise, "standardised",
                kernel=kernel)
    for i in rng.choice(space.size, n, replace=False):
        gp.add(int(i), float(np.sin(i / 7.0) + 0.1 * rng.standard_normal()))
    return gp


def test_rbf_product_is_the_rbf_of_the_concatenated_encodings(small_space, rng):
    gp = _gp(small_space, rng)
    idx = np.arange(small_space.size)
    X = small_space.encode(idx)
    scales = np.concatenate([np.full(E.shape[1], ls) for E, ls in
                             zip(small_space.encodings, gp.kernel.params.length_scales, strict=True)])
    d2 = (((X[:, None, :] - X[None, :, :]) / scales) ** 2).sum(-1)
    assert np.allclose(gp.kernel.dense(idx), np.exp(-0.5 * d2))
    assert np.allclose(gp.kernel.cross(small_space.levels(idx), small_space.levels(idx)), np.exp(-0.5 * d2))


def test_matern52_factors_follow_the_formula_and_are_positive_definite(small_space, rng):
    r = np.linspace(0, 3, 31)
    a = np.sqrt(5) * r / 0.7
    assert np.allclose(correlation(r**2, 0.7, "matern52"), (1 + a + a * a / 3) * np.exp(-a))
    gp = _gp(small_space, rng, kernel="matern52")
    K = gp.kernel.dense(np.arange(small_space.size))
    assert np.linalg.eigvalsh(K).min() > -1e-9
    # rougher than the RBF at the same length scale: less correlated at mid range, still 1 at 0
    assert correlation(np.array([0.0]), 0.5, "matern52")[0] == 1.0
    assert correlation(np.array([4.0]), 0.5, "matern52")[0] > correlation(np.array([4.0]), 0.5, "rbf")[0]


@pytest.mark.parametrize("kernel", ["rbf", "matern52"])
@pytest.mark.parametrize("hyperprior", ["none", "dim_scaled"])
def test_fit_gradient_matches_finite_differences(small_space, rng, kernel, hyperprior):
    gp = _gp(small_space, rng, kernel=kernel, n=15)
    r, _, _ = gp.transform()
    obj = _Objective(gp, r, True, hyperprior, np.arange(gp.n))
    theta = np.concatenate([np.log(rng.uniform(0.3, 2.0, len(small_space.factors))), [np.log(0.05)], [0.1]])
    value, grad = obj(theta)
    eps = 1e-6
    fd = np.array([(obj(theta + eps * e)[0] - obj(theta - eps * e)[0]) / (2 * eps) for e in np.eye(len(theta))])
    assert np.isfinite(value)
    assert np.allclose(grad, fd, rtol=1e-4, atol=1e-5)


def test_dimension_scaled_prior_keeps_length_scales_long_with_little_data(paper_space, rng):
    """Six points say little: the MAP stays near the prior's median (≈ 14 encoded units at D = 11), longer
    than maximum likelihood's."""
    gp = GridGP(paper_space, KernelParams(1.0, np.full(8, 0.5)), 0.01, "standardised")
    for i in rng.choice(paper_space.size, 6, replace=False):
        gp.add(int(i), float(rng.standard_normal()))
    ls_map, _ = fit_hyperparameters(gp, bounds_for("dim_scaled"), restarts=0, hyperprior="dim_scaled")
    ls_ml, _ = fit_hyperparameters(gp, bounds_for("none"), restarts=0, hyperprior="none")
    median = np.exp(np.sqrt(2) + 0.5 * np.log(11))
    assert 0.3 * median < np.median(ls_map.length_scales) < 3 * median
    assert np.median(ls_map.length_scales) > np.median(ls_ml.length_scales)


def test_fit_on_a_subset_above_max_obs(paper_space, rng):
    gp = GridGP(paper_space, KernelParams(1.0, np.full(8, 0.5)), 0.01, "standardised")
    for i in rng.choice(paper_space.size, 60, replace=False):
        gp.add(int(i), float(np.cos(i / 1000.0)))
    a = fit_hyperparameters(gp, restarts=0, max_obs=20, rng=np.random.default_rng(0))
    b = fit_hyperparameters(gp, restarts=0, max_obs=20, rng=np.random.default_rng(0))
    c = fit_hyperparameters(gp, restarts=0, max_obs=None)
    assert np.allclose(a[0].length_scales, b[0].length_scales)  # the subset is drawn from the rng
    assert not np.allclose(a[0].length_scales, c[0].length_scales)


def test_log_h_is_log_ei_at_unit_scale_and_finite_far_below():
    z = np.linspace(-8, 5, 200)
    direct = np.log(norm.pdf(z) + z * norm.cdf(z))
    assert np.allclose(log_h(z), direct, rtol=1e-7, atol=1e-9)
    far = log_h(np.array([-50.0, -1e3, -1e5]))
    assert np.all(np.isfinite(far)) and far[0] > far[1] > far[2]
    assert np.allclose(log_ei(np.array([1.0]), np.array([2.0]), 0.0),
                       np.log(2.0 * (norm.pdf(0.5) + 0.5 * norm.cdf(0.5))))


def test_logei_picks_the_best_expected_improvement(small_space, rng):
    gp = _gp(small_space, rng)
    allowed = np.ones(small_space.size, dtype=bool)
    allowed[gp.idx] = False
    [pick] = logei_batch(gp, 1, rng, allowed, top=small_space.size, n_random=0)
    every = np.flatnonzero(allowed)
    ei = log_ei(gp.mean()[every], np.sqrt(gp.variance(every)), float(observed_mean(gp).max()))
    assert pick == every[np.argmax(ei)]
    batch = logei_batch(gp, 4, rng, allowed, top=small_space.size, n_random=0)
    assert batch[0] == pick and len(set(batch)) == 4 and all(allowed[b] for b in batch)
    assert gp.n == 12  # the kriging believer conditions a copy


def test_observed_mean_is_the_posterior_mean_at_the_observations(small_space, rng):
    gp = _gp(small_space, rng)
    assert np.allclose(observed_mean(gp), gp.mean()[gp.idx])
    assert incumbent(gp) == gp.idx[np.argmax(gp.mean()[gp.idx])]


def test_trust_region_radius_widens_narrows_and_restarts():
    up = replay_radius([0, 1, 2, 3, 4, 5, 6], init_trials=1, radius=2, max_radius=8, success_tol=3, failure_tol=2)
    assert up.radius == 4  # six improvements: two widenings
    down = replay_radius([5, 1, 1], init_trials=1, radius=2, max_radius=8, success_tol=3, failure_tol=2)
    assert down.radius == 1
    restart = replay_radius([5, 1, 1, 1, 1], init_trials=1, radius=2, max_radius=8, success_tol=3, failure_tol=2)
    assert restart.radius == 2  # a failure streak at radius 1 restarts at the initial radius
    assert replay_radius([5, 1, 1], init_trials=3, radius=2, max_radius=8, success_tol=1, failure_tol=1).radius == 2


def test_trust_region_thompson_stays_in_the_ball(paper_space, rng):
    gp = _gp(paper_space, rng, n=20)
    allowed = np.ones(paper_space.size, dtype=bool)
    allowed[gp.idx] = False
    centre = paper_space.levels(incumbent(gp))
    picks = thompson_trust_region(gp, 4, rng, allowed, radius=1)
    assert len(set(picks)) == 4
    for p in picks:
        assert (paper_space.levels(p) != centre).sum() <= 1
    assert hamming_ball(gp, incumbent(gp), 8).all()


@pytest.mark.parametrize("acquisition", ["thompson_tr", "logei"])
def test_study_with_each_acquisition_improves_on_its_start(paper_space, acquisition):
    from tiangou.bo import SyntheticObjective

    obj = SyntheticObjective(paper_space, "ppo_like", seed=3, noise_sd=0.05)
    study = Study(paper_space, GPConfig(acquisition=acquisition, hyperprior="dim_scaled"), seed=3)
    noise = np.random.default_rng(0)
    for _ in range(20):
        [cfg] = study.suggest(1)
        study.observe(cfg, obj(cfg, noise))
    values = [t.value for t in study.completed()]
    start = study.gp_config.init_trials
    assert np.mean(values[-10:]) > np.mean(values[:start])  # guided trials are better than the design's
    if acquisition == "thompson_tr":
        assert 1 <= study.trust_radius() <= 8


def test_study_files_of_version_1_load_with_their_meaning_and_newer_ones_are_refused(small_space, tmp_path):
    path = tmp_path / "s.json"
    study = Study(small_space, GPConfig(fit=False), seed=1, path=path)
    [cfg] = study.suggest(1)
    study.observe(cfg, 1.0)
    data = json.loads(path.read_text())
    assert data["version"] == 2
    for key in ("kernel", "hyperprior", "acquisition", "refit_growth", "fit_restarts", "noise_floor",
                "fit_restarts_below", "fit_max_obs", "init_trials", "tr_radius", "tr_success", "tr_failure",
                "ei_candidates", "ei_random"):
        data["gp"].pop(key)
    data["version"] = 1
    path.write_text(json.dumps(data))
    old = Study.load(path)
    assert (old.gp_config.kernel, old.gp_config.acquisition, old.gp_config.hyperprior) == ("rbf", "thompson", "none")
    assert len(old.completed()) == 1
    data["version"] = 99
    path.write_text(json.dumps(data))
    with pytest.raises(DataError, match="version 99"):
        Study.load(path)


def test_latin_start_covers_every_level_and_resumes_alike(paper_space, tmp_path):
    cfg = GPConfig(init_design="latin", init_trials=12, fit=False)
    study = Study(paper_space, cfg, seed=4)
    trials = study.suggest_trials(12)
    levels = paper_space.levels(np.array([t.index for t in trials]))
    for f, size in enumerate(paper_space.shape):
        counts = np.bincount(levels[:, f], minlength=size)
        assert counts.min() >= 1 and counts.max() - counts.min() <= 1, (paper_space.factors[f].name, counts)
    # the design depends on the seed and the trial number only: a study saved and loaded mid-design continues it
    path = tmp_path / "latin.json"
    first = Study(paper_space, cfg, seed=4, path=path)
    for t in first.suggest_trials(5):
        first.observe(t.config, 1.0)
    again = Study.load(path)
    assert [t.index for t in again.suggest_trials(7)] == [t.index for t in trials[5:]]


def test_random_start_and_the_acquisition_share_a_batch(small_space):
    study = Study(small_space, GPConfig(init_design="random", init_trials=3, fit=False), seed=2)
    batch = study.suggest_trials(6)  # 3 from the design, 3 from the trust region
    assert len({t.index for t in batch}) == 6
