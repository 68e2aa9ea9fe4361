"""Acquisition: where the next trials go, given the GP posterior over the grid (``bo.gp.acquisition``).

- ``thompson`` (the paper's, Algorithm 2): the argmax of an exact joint posterior draw over every
  allowed candidate (:mod:`tiangou.bo.thompson`).
- ``thompson_tr``: Thompson sampling inside a trust region around the incumbent (the observed point
  with the highest posterior mean): the candidates that differ from it in at most ``r`` factors (a
  Hamming ball on the factor levels, as CASMOPOLITAN does for categorical spaces). Full-grid
  Thompson sampling over 11 encoded dimensions spends a 40-trial budget exploring; the ball keeps
  the draws near what already works while the draw inside it still trades off mean and variance.
  ``r`` starts at ``tr_radius`` and follows the trial history as in TuRBO: ``tr_success``
  improvements of the best value in a row widen it by one factor, ``tr_failure`` trials without
  improvement narrow it by one; a failure at radius 1 restarts it at ``tr_radius``. The radius is
  replayed from the completed trials in order, so a resumed study has the same one.
- ``logei``: log expected improvement (Ament et al., "Unexpected improvements to expected
  improvement for Bayesian optimization", NeurIPS 2023) over the best posterior mean at the
  observed points, on a candidate set: the ``ei_candidates`` allowed points of highest posterior
  mean, the one-factor neighbours of the ``ei_neighbourhood`` best observed points, and
  ``ei_random`` allowed points at random (computing the variance at all 64,512 points would cost
  O(N n²) per suggestion). A batch of q is picked by the kriging believer (each pick conditions a
  copy of the GP on its posterior mean before the next).

The first ``init_trials`` trials come from ``init_design``: ``thompson`` (draws from the prior, as
Algorithm 2 starts), ``random`` (uniform over the allowed grid points) or ``latin`` (a Latin
hypercube over the factor levels: in the first ``init_trials`` trials each factor's levels appear
equally often, in a seeded random order, so the start covers every level of every factor).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from scipy.special import log_ndtr

from tiangou.bo.gp import GridGP
from tiangou.bo.thompson import thompson_batch

ACQUISITIONS = ("thompson", "thompson_tr", "logei")
INIT_DESIGNS = ("thompson", "random", "latin")
_LOG_SQRT_2PI = 0.5 * float(np.log(2 * np.pi))


def log_h(z: np.ndarray) -> np.ndarray:
    """``log(φ(z) + z Φ(z))``, the log of EI at unit scale, accurate for very negative ``z`` too."""
    z = np.asarray(z, dtype=float)
    out = np.empty_like(z)
    hi = z > -1.0
    zh = z[hi]
    out[hi] = np.log(np.exp(-0.5 * zh * zh - _LOG_SQRT_2PI) + zh * np.exp(log_ndtr(zh)))
    zl = z[~hi]
    # φ(z) (1 − |z| Φ(z)/φ(z)), Φ(z)/φ(z) = √(π/2) erfcx(|z|/√2): no cancellation until |z| ≈ 1e4
    from scipy.special import erfcx

    ratio = np.sqrt(np.pi / 2) * erfcx(-zl / np.sqrt(2))
    inner = np.maximum(1.0 + zl * ratio, 1e-300)
    out[~hi] = -0.5 * zl * zl - _LOG_SQRT_2PI + np.log(inner)
    far = zl < -1e3  # asymptote: log h ≈ −z²/2 − log √(2π) − 2 log|z|
    if far.any():
        idx = np.flatnonzero(~hi)[far]
        out[idx] = -0.5 * z[idx] ** 2 - _LOG_SQRT_2PI - 2 * np.log(-z[idx])
    return out


def log_ei(mean: np.ndarray, sd: np.ndarray, best: float) -> np.ndarray:
    """``log E[max(f − best, 0)]`` for ``f ~ N(mean, sd²)``."""
    sd = np.maximum(sd, 1e-12)
    return log_h((mean - best) / sd) + np.log(sd)


@dataclass
class TrustRegion:
    """The Hamming trust region's state, replayed from the trial values (module docstring)."""

    radius: int
    successes: int = 0
    failures: int = 0


def replay_radius(values: list[float], init_trials: int, radius: int, max_radius: int, success_tol: int,
                  failure_tol: int) -> TrustRegion:
    """The trust region after the observations ``values`` (in trial order)."""
    tr = TrustRegion(min(radius, max_radius))
    best, lo = -np.inf, np.inf
    for k, v in enumerate(values):
        span = max(best, v) - min(lo, v) if k else 0.0
        improved = v > best + 1e-3 * span
        best, lo = max(best, v), min(lo, v)
        if k < init_trials:
            continue
        if improved:
            tr.successes, tr.failures = tr.successes + 1, 0
        else:
            tr.successes, tr.failures = 0, tr.failures + 1
        if tr.successes >= success_tol:
            tr.radius, tr.successes = min(max_radius, tr.radius + 1), 0
        elif tr.failures >= failure_tol:
            tr.failures = 0
            tr.radius = tr.radius - 1 if tr.radius > 1 else min(radius, max_radius)
    return tr


def observed_mean(gp: GridGP) -> np.ndarray:
    """Posterior mean of ``f`` at the observed points (n,), in output units: ``K_XX α = r − σ_n² α``."""
    r, shift, scale = gp.transform()
    alpha = gp._solve(r)
    return shift + scale * (r - gp.noise_var * alpha)


def incumbent(gp: GridGP) -> int:
    """Grid index of the observed point with the highest posterior mean (robust to a lucky noisy value)."""
    return int(gp.idx[int(np.argmax(observed_mean(gp)))])


def hamming_distances(gp: GridGP, center: int) -> np.ndarray:
    """(N,) uint8: how many factors of each grid point differ from ``center``'s levels, summed over the grid's
    axes by broadcasting (no N × F array)."""
    shape = gp.space.shape
    c = gp.space.levels(int(center))
    d = np.zeros(shape, dtype=np.uint8)
    for f, size in enumerate(shape):
        d += (np.arange(size) != c[f]).astype(np.uint8).reshape([size if i == f else 1 for i in range(len(shape))])
    return d.reshape(-1)


def hamming_ball(gp: GridGP, center: int, radius: int) -> np.ndarray:
    """(N,) bool: grid points whose levels differ from ``center``'s in at most ``radius`` factors."""
    return hamming_distances(gp, center) <= radius


def thompson_trust_region(gp: GridGP, q: int, rng: np.random.Generator, allowed: np.ndarray,
                          radius: int) -> list[int]:
    """Thompson draws with the argmax restricted to the ball of ``radius`` around the incumbent; the ball
    is widened (one factor at a time) while it holds fewer allowed points than ``q``."""
    if gp.n == 0:
        return thompson_batch(gp, q, rng, allowed)
    center = incumbent(gp)
    F = len(gp.space.shape)
    r = radius
    dist = hamming_distances(gp, center)
    region = allowed & (dist <= r)
    while region.sum() < min(q, int(allowed.sum())) and r < F:
        r += 1
        region = allowed & (dist <= r)
    return thompson_batch(gp, q, rng, region)


def ei_candidates(gp: GridGP, mean: np.ndarray, allowed: np.ndarray, rng: np.random.Generator, top: int,
                  neighbourhood: int, n_random: int) -> np.ndarray:
    """The candidate set of ``logei`` (module docstring), indices of allowed points."""
    ok = np.flatnonzero(allowed)
    if len(ok) <= top + n_random:
        return ok
    parts = [ok[np.argpartition(-mean[ok], top)[:top]]]
    if gp.n and neighbourhood:
        om = observed_mean(gp)
        best_obs = np.unique(gp.idx[np.argsort(-om)[:neighbourhood]])
        for c in best_obs:
            near = np.flatnonzero(hamming_distances(gp, int(c)) <= 1)
            parts.append(near[allowed[near]])
    parts.append(rng.choice(ok, size=n_random, replace=False))
    return np.unique(np.concatenate(parts))


def logei_batch(gp: GridGP, q: int, rng: np.random.Generator, allowed: np.ndarray, top: int = 1024,
                neighbourhood: int = 5, n_random: int = 1024) -> list[int]:
    """Up to ``q`` distinct picks of log EI, by the kriging believer for q > 1."""
    allowed = allowed.copy()
    q = min(q, int(allowed.sum()))
    if q <= 0:
        return []
    if gp.n == 0:
        return thompson_batch(gp, q, rng, allowed)
    model = gp
    out: list[int] = []
    for j in range(q):
        mean = model.mean()
        cand = ei_candidates(model, mean, allowed, rng, top, neighbourhood, n_random)
        if len(cand) == 0:
            break
        sd = np.sqrt(model.variance(cand))
        best = float(observed_mean(model).max())
        pick = int(cand[int(np.argmax(log_ei(mean[cand], sd, best)))])
        out.append(pick)
        allowed[pick] = False
        if j < q - 1:
            model = copy.deepcopy(model) if model is gp else model
            model.add(pick, float(mean[pick]))
    return out


def latin_levels(shape: tuple[int, ...], n_init: int, seed: int) -> np.ndarray:
    """The Latin design's level vectors (n_init, F): factor f's column is a seeded permutation of
    ``floor(k L_f / n_init)``, k < n_init (module docstring)."""
    rng = np.random.default_rng([seed, 0x1A71])
    cols = [np.floor(rng.permutation(n_init) * L / n_init).astype(np.int64) for L in shape]
    return np.stack(cols, axis=1)


def initial_batch(gp: GridGP, design: str, first: int, q: int, n_init: int, seed: int, rng: np.random.Generator,
                  allowed: np.ndarray) -> list[int]:
    """Up to ``q`` picks of the initial design for trials ``first``, ``first + 1``, … (< ``n_init``)."""
    allowed = allowed.copy()
    if design == "thompson":
        return thompson_batch(gp, q, rng, allowed)
    out: list[int] = []
    design_lv = latin_levels(gp.space.shape, n_init, seed) if design == "latin" else None
    for k in range(first, first + q):
        if not allowed.any():
            break
        pick = None
        if design_lv is not None and k < n_init:
            i = int(gp.space.index(design_lv[k]))
            pick = i if allowed[i] else None
        if pick is None:  # random, or the design's point is taken: a random allowed point
            pick = int(rng.choice(np.flatnonzero(allowed)))
        out.append(pick)
        allowed[pick] = False
    return out
