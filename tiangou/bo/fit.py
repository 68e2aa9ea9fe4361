"""Kernel hyperparameters by type-II maximum likelihood or maximum a posteriori (scipy L-BFGS-B on log
parameters, analytic gradients).

Fitted: one length scale per factor and the noise variance, and the signal variance too when the
outputs are standardised (with ``prior="paper"`` the signal variance stays Algorithm 2's 100).

``hyperprior`` (``bo.gp.hyperprior``):

- ``none``: maximum likelihood within the bounds (the platform's earlier fit);
- ``dim_scaled``: maximum a posteriori with ``log l_f ~ N(√2 + ½ log D, 3)`` (a log-normal length
  scale whose median grows as √D with D the number of encoded axes, after Hvarfner, Hellsten and
  Nardi, "Vanilla Bayesian optimization performs great in high dimensions", ICML 2024) and
  ``log σ_n² ~ N(−4, 1)`` on the latent (standardised) noise. With few observations the prior
  keeps the length scales long (a smooth, simple surrogate), which is what small budgets want;
  the data shortens them where the objective demands.

The noise variance never goes below ``noise_floor`` (latent units). Each evaluation is an O(n³)
Cholesky plus O(n²) per parameter for the gradient. A refit starts from the last solution (warm
start) plus ``restarts`` random starts, on at most ``max_obs`` observations (a random subset above).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve
from scipy.optimize import minimize

from tiangou.bo.gp import GridGP
from tiangou.bo.kernel import KernelParams, correlation, dlog_correlation

HYPERPRIORS = ("none", "dim_scaled")
#: log-normal hyperprior constants of ``hyperprior="dim_scaled"`` (module docstring)
LS_LOC0, LS_SCALE = float(np.sqrt(2.0)), float(np.sqrt(3.0))
NOISE_LOC, NOISE_SCALE = -4.0, 1.0


@dataclass
class FitBounds:
    """Bounds of the fitted hyperparameters (length scales in encoded units, where axes span [0, 1])."""

    length_scale: tuple[float, float] = (0.05, 10.0)
    noise_var: tuple[float, float] = (1e-4, 100.0)  # in the GP's latent units
    signal_var: tuple[float, float] = (1e-2, 1e2)


def bounds_for(hyperprior: str, noise_floor: float = 1e-4) -> FitBounds:
    """The box of each hyperprior: the log-normal prior's length scales reach further (its median is ≈ 14
    encoded units at D = 11), so its box is wider; the noise starts at ``noise_floor``."""
    if hyperprior == "dim_scaled":
        return FitBounds(length_scale=(0.02, 200.0), noise_var=(noise_floor, 10.0), signal_var=(1e-2, 1e2))
    return FitBounds(noise_var=(max(noise_floor, 1e-8), 100.0))


class _Objective:
    """Negative log posterior (or likelihood) of log hyperparameters, with its gradient."""

    def __init__(self, gp: GridGP, r: np.ndarray, fit_signal: bool, hyperprior: str, rows: np.ndarray):
        self.gp, self.r, self.fit_signal, self.hyperprior = gp, r[rows], fit_signal, hyperprior
        lv = gp.space.levels(gp.idx[rows])
        self.F = len(gp.space.shape)
        # squared encoded distances of every observed pair, per factor (n, n) each
        self.d2 = [d2[np.ix_(lv[:, f], lv[:, f])] for f, d2 in enumerate(gp.kernel.distances)]
        self.D = sum(E.shape[1] for E in gp.space.encodings)
        self.ls_loc = LS_LOC0 + 0.5 * np.log(self.D)

    def __call__(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        F, kind = self.F, self.gp.kernel.kind
        ls = np.exp(theta[:F])
        noise = float(np.exp(theta[F]))
        signal = float(np.exp(theta[F + 1])) if self.fit_signal else self.gp.kernel.params.signal_var
        n = len(self.r)
        C = np.ones((n, n))
        for f in range(F):
            C *= correlation(self.d2[f], float(ls[f]), kind)
        K = signal * C
        K[np.diag_indices_from(K)] += noise + 1e-10 * signal
        try:
            L = np.linalg.cholesky(K)
        except np.linalg.LinAlgError:
            return 1e25, np.zeros_like(theta)
        alpha = cho_solve((L, True), self.r, check_finite=False)
        value = 0.5 * float(self.r @ alpha) + float(np.log(np.diag(L)).sum())
        # d nll / d θ = ½ tr((K⁻¹ − α αᵀ) ∂K/∂θ)
        W = cho_solve((L, True), np.eye(n), check_finite=False) - np.outer(alpha, alpha)
        grad = np.zeros_like(theta)
        SC = signal * C
        for f in range(F):
            grad[f] = 0.5 * float((W * (SC * dlog_correlation(self.d2[f], float(ls[f]), kind))).sum())
        grad[F] = 0.5 * noise * float(np.trace(W))
        if self.fit_signal:
            grad[F + 1] = 0.5 * float((W * SC).sum())
        if self.hyperprior == "dim_scaled":
            z = (theta[:F] - self.ls_loc) / LS_SCALE
            value += 0.5 * float(z @ z)
            grad[:F] += z / LS_SCALE
            zn = (theta[F] - NOISE_LOC) / NOISE_SCALE
            value += 0.5 * zn * zn
            grad[F] += zn / NOISE_SCALE
        return value, grad


def fit_hyperparameters(gp: GridGP, bounds: FitBounds | None = None, restarts: int = 2,
                        rng: np.random.Generator | None = None, hyperprior: str = "none",
                        max_iter: int = 200, max_obs: int | None = None) -> tuple[KernelParams, float]:
    """Maximum-likelihood (``hyperprior="none"``) or MAP ``(KernelParams, noise_var)`` for ``gp``'s
    observations (needs n ≥ 2).

    Starts from the current values (a warm start: the last refit's solution) plus ``restarts`` random
    starts drawn from the prior (``dim_scaled``) or uniformly in the box; returns the best optimum.
    ``max_obs``: fit on at most this many observations, a random subset (drawn with ``rng``) when there
    are more — the fit is O(n³) per evaluation, and a few hundred points pin down eight length scales.
    """
    if hyperprior not in HYPERPRIORS:
        raise ValueError(f"hyperprior must be one of {HYPERPRIORS}, got {hyperprior!r}")
    bounds = bounds or bounds_for(hyperprior)
    rng = rng or np.random.default_rng(0)
    r, _, _ = gp.transform()
    fit_signal = gp.prior == "standardised"
    F = len(gp.space.shape)
    rows = np.arange(gp.n)
    if max_obs is not None and gp.n > max_obs:
        rows = np.sort(rng.choice(gp.n, max_obs, replace=False))
    objective = _Objective(gp, r, fit_signal, hyperprior, rows)
    box = [tuple(np.log(bounds.length_scale))] * F + [tuple(np.log(bounds.noise_var))]
    x0 = [np.log(np.clip(gp.kernel.params.length_scales, *bounds.length_scale)),
          [np.log(np.clip(gp.noise_var, *bounds.noise_var))]]
    if fit_signal:
        box.append(tuple(np.log(bounds.signal_var)))
        x0.append([np.log(np.clip(gp.kernel.params.signal_var, *bounds.signal_var))])
    lo, hi = np.array([b[0] for b in box]), np.array([b[1] for b in box])
    starts = [np.clip(np.concatenate(x0), lo, hi)]
    for _ in range(restarts):
        if hyperprior == "dim_scaled":
            x = rng.uniform(lo, hi)
            x[:F] = rng.normal(objective.ls_loc, LS_SCALE, F)
            x[F] = rng.normal(NOISE_LOC, NOISE_SCALE)
            starts.append(np.clip(x, lo, hi))
        else:
            starts.append(rng.uniform(lo, hi))
    best = None
    for x in starts:
        res = minimize(objective, x, jac=True, method="L-BFGS-B", bounds=list(zip(lo, hi, strict=True)),
                       options={"maxiter": max_iter})
        if best is None or res.fun < best.fun:
            best = res
    assert best is not None  # there is at least one start
    theta = best.x
    signal = float(np.exp(theta[F + 1])) if fit_signal else gp.kernel.params.signal_var
    return KernelParams(signal, np.exp(theta[:F])), float(np.exp(theta[F]))
