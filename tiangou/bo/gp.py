"""A Gaussian process over the whole search grid with exact joint posterior draws.

Observations ``y_j`` at grid points ``x_j`` (j < n) with noise variance ``σ_n²``. The posterior
state is the Cholesky factor ``L`` of ``K_XX + σ_n² I`` (n × n), extended by one row per
observation: for a new point ``h`` with kernel column ``k = K(X, h)``, ``c = L⁻¹ k`` and
``d = sqrt(σ_h² + σ_n² − cᵀc)``. That is the sequential conjugate update of Eq. 12 — the gain
``k (σ_h² + σ_n²)⁻¹`` on the innovation ``y − μ_h`` with ``σ_h²`` the current posterior variance at
``h`` — written for correlated candidates, in O(n²) per observation.

Thompson draws are exact joint samples of ``f`` over all N grid points by the pathwise
(Matheron) rule: ``f_post = f + K(·, X) (K_XX + σ_n² I)⁻¹ (y − f(X) − ε)`` with ``f`` a prior draw
(Kronecker, :mod:`tiangou.bo.kernel`) and ``ε ~ N(0, σ_n² I)``; ``K(·, X) v`` is a GEMM of the two
block factors (:class:`~tiangou.bo.kernel.GridBlocks`), so nothing N × N or N × n is stored.

Outputs: ``prior="paper"`` models raw returns with mean 0 and ``s² = 100`` (Algorithm 2's
N(0, 100)); ``prior="standardised"`` models ``(y − ȳ)/sd(y)`` (mean/variance re-estimated from the
data, then mapped back).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_solve, solve_triangular

from tiangou.bo.kernel import GridBlocks, KernelParams, ProductKernel
from tiangou.bo.space import SearchSpace


class GridGP:
    """GP posterior over ``space``'s grid; values are in the objective's units."""

    # the grown arrays of the observations (_grow): Cholesky factor, left/right blocks, grid levels
    _L: np.ndarray
    _A: np.ndarray
    _B: np.ndarray
    _lv: np.ndarray

    def __init__(self, space: SearchSpace, params: KernelParams, noise_var: float, prior: str = "paper",
                 prior_mean: float = 0.0, kernel: str = "rbf"):
        if prior not in ("paper", "standardised"):
            raise ValueError(f"prior must be 'paper' or 'standardised', got {prior!r}")
        self.space, self.prior, self.prior_mean = space, prior, float(prior_mean)
        self.kernel = ProductKernel(space, params, kernel)
        self.blocks = GridBlocks(space)
        self.noise_var = float(noise_var)
        self.n = 0
        self._cap = 0
        self._grow(64)
        self.y = np.zeros(0)
        self.idx = np.zeros(0, dtype=np.int64)

    # ---- state ----------------------------------------------------------------------------------
    def _grow(self, cap: int) -> None:
        L = np.zeros((cap, cap))
        A = np.zeros((cap, len(self.blocks.left_levels)))
        B = np.zeros((cap, len(self.blocks.right_levels)))
        lv = np.zeros((cap, len(self.space.shape)), dtype=np.int64)
        if self._cap:
            n = self.n
            L[:n, :n], A[:n], B[:n], lv[:n] = self._L[:n, :n], self._A[:n], self._B[:n], self._lv[:n]
        self._L, self._A, self._B, self._lv, self._cap = L, A, B, lv, cap

    def add(self, index: int, y: float) -> None:
        """Condition on ``y`` at grid point ``index``: one O(n²) row appended to the factor."""
        if self.n == self._cap:
            self._grow(2 * self._cap)
        n = self.n
        lv = self.space.levels(int(index))[None, :]
        k_self = self.kernel.params.signal_var + self.noise_var
        if n:
            k = self.kernel.cross(self._lv[:n], lv)[:, 0]
            c = solve_triangular(self._L[:n, :n], k, lower=True, check_finite=False)
            d2 = k_self - c @ c
            self._L[n, :n] = c
        else:
            d2 = k_self
        # jitter keeps d real when a point is repeated with very small noise
        self._L[n, n] = np.sqrt(max(d2, 1e-12 * k_self))
        a, b = self.blocks.columns(self.kernel, lv)
        self._A[n], self._B[n], self._lv[n] = a[0], b[0], lv[0]
        self.n += 1
        self.y = np.append(self.y, float(y))
        self.idx = np.append(self.idx, int(index))

    def set_hyperparameters(self, params: KernelParams, noise_var: float) -> None:
        """New kernel/noise: rebuild the factor from the stored observations (O(n³), on refits only)."""
        idx, y = self.idx.copy(), self.y.copy()
        self.kernel.set_params(params)
        self.noise_var = float(noise_var)
        self.n, self.y, self.idx = 0, np.zeros(0), np.zeros(0, dtype=np.int64)
        if len(idx):
            lv = self.space.levels(idx)
            K = self.kernel.cross(lv, lv) + self.noise_var * np.eye(len(idx))
            if len(idx) > self._cap:
                self._grow(int(2 ** np.ceil(np.log2(len(idx)))))
            n = len(idx)
            self._L[:n, :n] = np.linalg.cholesky(K + 1e-10 * self.kernel.params.signal_var * np.eye(n))
            self._A[:n], self._B[:n] = self.blocks.columns(self.kernel, lv)
            self._lv[:n] = lv
            self.n, self.y, self.idx = n, y, idx

    # ---- output transform -----------------------------------------------------------------------
    def transform(self) -> tuple[np.ndarray, float, float]:
        """Latent targets ``r`` and the map back: ``y = shift + scale · r``."""
        if self.prior == "paper" or self.n == 0:
            return self.y - self.prior_mean, self.prior_mean, 1.0
        shift = float(self.y.mean())
        scale = float(self.y.std()) if self.n > 1 and self.y.std() > 0 else 1.0
        return (self.y - shift) / scale, shift, scale

    def _solve(self, R: np.ndarray) -> np.ndarray:
        return cho_solve((self._L[:self.n, :self.n], True), R, check_finite=False)

    def cross_matmul(self, V: np.ndarray) -> np.ndarray:
        """``K(grid, X) V`` for V (n, q) -> (N, q), one (|A| × n)(n × |B|) GEMM per column."""
        n = self.n
        A, B = self._A[:n], self._B[:n]
        out = np.empty((self.space.size, V.shape[1]))
        for j in range(V.shape[1]):
            out[:, j] = ((A * V[:, j:j + 1]).T @ B).reshape(-1)
        return out

    # ---- posterior ------------------------------------------------------------------------------
    def mean(self) -> np.ndarray:
        """Posterior mean over the whole grid, shape (N,)."""
        r, shift, scale = self.transform()
        if self.n == 0:
            return np.full(self.space.size, shift)
        return shift + scale * self.cross_matmul(self._solve(r)[:, None])[:, 0]

    def variance(self, index: np.ndarray, chunk: int = 4096) -> np.ndarray:
        """Posterior variance of the latent ``f`` at grid points ``index`` (m,), in output units²."""
        index = np.atleast_1d(np.asarray(index))
        _, _, scale = self.transform()
        out = np.full(len(index), self.kernel.params.signal_var)
        if self.n:
            L = self._L[:self.n, :self.n]
            for s in range(0, len(index), chunk):
                lv = self.space.levels(index[s:s + chunk])
                C = solve_triangular(L, self.kernel.cross(self._lv[:self.n], lv), lower=True, check_finite=False)
                out[s:s + chunk] -= (C * C).sum(0)
        return scale**2 * np.clip(out, 0.0, None)

    def draws(self, q: int, rng: np.random.Generator) -> np.ndarray:
        """``q`` exact joint posterior draws of ``f`` over the whole grid, shape (N, q)."""
        r, shift, scale = self.transform()
        out = np.empty((self.space.size, q))
        # one column at a time: each stays in cache, which beats the batched tensordots for q > 1
        for j in range(q):
            f = self.kernel.prior_draws(rng.standard_normal((self.space.size, 1)))
            if self.n:
                eps = np.sqrt(self.noise_var) * rng.standard_normal((self.n, 1))
                f += self.cross_matmul(self._solve(r[:, None] - f[self.idx] - eps))
            out[:, j] = shift + scale * f[:, 0]
        return out

    def log_marginal_likelihood(self) -> float:
        """log p(r | X) of the latent targets under the current hyperparameters."""
        if self.n == 0:
            return 0.0
        r, _, _ = self.transform()
        L = self._L[:self.n, :self.n]
        a = solve_triangular(L, r, lower=True, check_finite=False)
        return float(-0.5 * a @ a - np.log(np.diag(L)).sum() - 0.5 * self.n * np.log(2 * np.pi))
