"""Kernel hyperparameters by type-II maximum likelihood (scipy L-BFGS-B on log parameters).

Fitted: one length scale per factor and the noise variance, and the signal variance too when the
outputs are standardised (with ``prior="paper"`` the signal variance stays Algorithm 2's 100).
The negative log marginal likelihood of the n observations is an O(n³) Cholesky per evaluation;
the study refits only every ``refit_every`` observations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from tiangou.bo.gp import GridGP
from tiangou.bo.kernel import KernelParams, ProductRBF


@dataclass
class FitBounds:
    """Bounds of the fitted hyperparameters (length scales in encoded units, where axes span [0, 1])."""

    length_scale: tuple[float, float] = (0.05, 10.0)
    noise_var: tuple[float, float] = (1e-4, 100.0)  # in the GP's latent units
    signal_var: tuple[float, float] = (1e-2, 1e2)


def _nll(theta: np.ndarray, gp: GridGP, r: np.ndarray, fit_signal: bool) -> float:
    F = len(gp.space.shape)
    ls = np.exp(theta[:F])
    noise = float(np.exp(theta[F]))
    signal = float(np.exp(theta[F + 1])) if fit_signal else gp.kernel.params.signal_var
    lv = gp.space.levels(gp.idx)
    K = np.full((gp.n, gp.n), signal)
    for f, (E, lf) in enumerate(zip(gp.space.encodings, ls, strict=True)):
        K *= ProductRBF.factor_matrix(E, float(lf))[np.ix_(lv[:, f], lv[:, f])]
    K[np.diag_indices_from(K)] += noise + 1e-10 * signal
    try:
        L = np.linalg.cholesky(K)
    except np.linalg.LinAlgError:
        return 1e25
    a = np.linalg.solve(L, r)
    return float(0.5 * a @ a + np.log(np.diag(L)).sum())


def fit_hyperparameters(gp: GridGP, bounds: FitBounds | None = None, restarts: int = 2,
                        rng: np.random.Generator | None = None) -> tuple[KernelParams, float]:
    """Maximum-likelihood ``(KernelParams, noise_var)`` for ``gp``'s observations (needs n ≥ 2).

    Starts from the current values plus ``restarts`` random starts; returns the best optimum.
    """
    bounds = bounds or FitBounds()
    rng = rng or np.random.default_rng(0)
    r, _, _ = gp.transform()
    fit_signal = gp.prior == "standardised"
    F = len(gp.space.shape)
    box = [tuple(np.log(bounds.length_scale))] * F + [tuple(np.log(bounds.noise_var))]
    x0 = [np.log(np.clip(gp.kernel.params.length_scales, *bounds.length_scale)),
          [np.log(np.clip(gp.noise_var, *bounds.noise_var))]]
    if fit_signal:
        box.append(tuple(np.log(bounds.signal_var)))
        x0.append([np.log(np.clip(gp.kernel.params.signal_var, *bounds.signal_var))])
    lo, hi = np.array([b[0] for b in box]), np.array([b[1] for b in box])
    starts = [np.clip(np.concatenate(x0), lo, hi)] + [rng.uniform(lo, hi) for _ in range(restarts)]
    best = None
    for x in starts:
        res = minimize(_nll, x, args=(gp, r, fit_signal), method="L-BFGS-B", bounds=list(zip(lo, hi, strict=True)))
        if best is None or res.fun < best.fun:
            best = res
    theta = best.x
    signal = float(np.exp(theta[F + 1])) if fit_signal else gp.kernel.params.signal_var
    return KernelParams(signal, np.exp(theta[:F])), float(np.exp(theta[F]))
