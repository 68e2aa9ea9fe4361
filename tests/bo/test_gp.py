"""The factorised GP equals a dense GP on a small grid; its draws have that mean and variance."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.bo import GridGP, KernelParams
from tiangou.bo.fit import fit_hyperparameters
from tiangou.bo.thompson import thompson_batch


def _gp(space, rng, n=9, prior="paper", repeat=True):
    params = KernelParams(100.0 if prior == "paper" else 1.0, rng.uniform(0.3, 1.2, len(space.factors)))
    gp = GridGP(space, params, noise_var=0.5, prior=prior, prior_mean=1.0)
    idx = rng.choice(space.size, n, replace=False)
    if repeat:
        idx = np.append(idx, idx[0])  # a repeated (noisy) observation
    y = rng.normal(3.0, 2.0, len(idx))
    for i, v in zip(idx, y, strict=True):
        gp.add(int(i), float(v))
    return gp, idx, y


def _dense(gp, idx, y):
    every = np.arange(gp.space.size)
    K = gp.kernel.dense(every)
    r, shift, scale = gp.transform()
    Kxx = K[np.ix_(idx, idx)] + gp.noise_var * np.eye(len(idx))
    Ksx = K[:, idx]
    mean = shift + scale * Ksx @ np.linalg.solve(Kxx, r)
    cov = scale**2 * (K - Ksx @ np.linalg.solve(Kxx, Ksx.T))
    return mean, cov


@pytest.mark.parametrize("prior", ["paper", "standardised"])
def test_posterior_equals_dense_gp(small_space, rng, prior):
    gp, idx, y = _gp(small_space, rng, prior=prior)
    mean, cov = _dense(gp, idx, y)
    assert np.allclose(gp.mean(), mean, atol=1e-8)
    assert np.allclose(gp.variance(np.arange(small_space.size)), np.diag(cov), atol=1e-8)
    # the Kronecker factorisation is the dense kernel on concatenated encodings
    lv = small_space.levels(np.arange(small_space.size))
    assert np.allclose(gp.kernel.cross(lv, lv), gp.kernel.dense(np.arange(small_space.size)))


def test_incremental_factor_equals_rebuild(small_space, rng):
    gp, idx, y = _gp(small_space, rng, n=12)
    mean, var = gp.mean(), gp.variance(np.arange(small_space.size))
    gp.set_hyperparameters(gp.kernel.params, gp.noise_var)
    assert np.allclose(gp.mean(), mean) and np.allclose(gp.variance(np.arange(small_space.size)), var)


def test_draws_match_posterior_mean_and_covariance(small_space, rng):
    gp, idx, y = _gp(small_space, rng, n=7)
    mean, cov = _dense(gp, idx, y)
    S = 20000
    draws = gp.draws(S, rng)  # (N, S)
    sd = np.sqrt(np.diag(cov))
    # mean within 5 standard errors, variance within 6% (chi-square spread at S=20000 is ~1%)
    assert np.all(np.abs(draws.mean(1) - mean) < 5 * sd / np.sqrt(S) + 1e-9)
    assert np.allclose(draws.var(1), np.diag(cov), rtol=0.06, atol=1e-6)
    # joint: the empirical covariance of two correlated points matches too
    i, j = 3, 40
    emp = np.cov(draws[i], draws[j])[0, 1]
    assert abs(emp - cov[i, j]) < 0.06 * np.sqrt(cov[i, i] * cov[j, j]) + 1e-6


def test_prior_draws_have_kernel_covariance(small_space, rng):
    gp = GridGP(small_space, KernelParams(2.0, np.full(4, 0.6)), noise_var=0.1)
    draws = gp.draws(20000, rng)
    K = gp.kernel.dense(np.arange(small_space.size))
    assert np.allclose(np.cov(draws), K, atol=0.1)


def test_thompson_picks_argmax_of_a_draw(small_space, rng):
    gp, idx, y = _gp(small_space, rng)
    allowed = np.ones(small_space.size, dtype=bool)
    allowed[idx] = False
    for seed in range(5):
        pick = thompson_batch(gp, 1, np.random.default_rng(seed), allowed)
        draw = gp.draws(1, np.random.default_rng(seed))[:, 0]
        assert pick == [int(np.argmax(np.where(allowed, draw, -np.inf)))]
    batch = thompson_batch(gp, 6, rng, allowed)
    assert len(set(batch)) == 6 and not set(batch) & set(idx.tolist())


def test_fit_increases_marginal_likelihood(small_space, rng):
    truth = np.sin(3 * small_space.encode(np.arange(small_space.size)).sum(1))
    gp = GridGP(small_space, KernelParams(1.0, np.full(4, 5.0)), noise_var=1.0, prior="standardised")
    for i in rng.choice(small_space.size, 30, replace=False):
        gp.add(int(i), float(truth[i] + 0.01 * rng.standard_normal()))
    before = gp.log_marginal_likelihood()
    params, noise = fit_hyperparameters(gp, rng=rng)
    gp.set_hyperparameters(params, noise)
    assert gp.log_marginal_likelihood() > before + 1.0


def test_full_grid_draws_are_finite(paper_space, rng):
    gp = GridGP(paper_space, KernelParams(100.0, np.full(8, 0.5)), noise_var=1.0)
    for i in rng.choice(paper_space.size, 30, replace=False):
        gp.add(int(i), float(rng.normal()))
    d = gp.draws(2, rng)
    assert d.shape == (64512, 2) and np.isfinite(d).all()
    # at an observed point the posterior sd has shrunk well below the prior's 10
    assert np.sqrt(gp.variance(gp.idx[:3])).max() < 1.0


def test_a_one_factor_space_works():
    from tiangou.bo import GPConfig, SearchSpace, Study

    study = Study(SearchSpace.from_dict({"factors": [{"name": "lr", "kind": "log", "values": [1e-4, 1e-3, 1e-2]}]}),
                  GPConfig(fit=False))
    [cfg] = study.suggest(1)
    study.observe(cfg, 1.0)
    assert study.gp.mean().shape == (3,) and study.best()["lr"] in (1e-4, 1e-3, 1e-2)
