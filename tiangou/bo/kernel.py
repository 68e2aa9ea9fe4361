"""The kernel on the encoded grid, factorised over the search-space factors.

``k(h, h') = s² Π_f κ(||e_f(h) - e_f(h')|| / l_f) = s² Π_f K_f[h_f, h'_f]``

with one length scale ``l_f`` per factor (shared by a factor's encoded axes) and ``κ`` either

- ``rbf`` (the paper's): ``κ(r) = exp(-r²/2)`` — the product over factors is exactly the RBF on the
  concatenated encodings, ``s² exp(-Σ_f ||Δe_f||² / (2 l_f²))``;
- ``matern52``: ``κ(r) = (1 + √5 r + 5r²/3) exp(-√5 r)`` per factor. The product of per-factor
  Matérn kernels is a valid kernel (a product of positive-definite kernels), rougher than the RBF
  (twice differentiable), but it is *not* the Matérn of the joint distance: it is the product form
  that keeps the grid's Kronecker structure, as for the RBF.

Because the grid is
a Cartesian product, the prior covariance over all of it is the Kronecker product
``s² ⊗_f K_f`` (factor matrices of 3–7 rows), and a prior draw over the whole grid is
``s (⊗_f S_f) z`` with ``S_f S_fᵀ = K_f`` — never forming the (N × N) matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiangou.bo.space import SearchSpace


@dataclass
class KernelParams:
    """Kernel hyperparameters: signal variance ``s²``, one length scale per factor (encoded units)."""

    signal_var: float
    length_scales: np.ndarray  # (F,)

    def copy(self) -> KernelParams:
        return KernelParams(float(self.signal_var), np.array(self.length_scales, dtype=float))


KERNELS = ("rbf", "matern52")
SQRT5 = float(np.sqrt(5.0))


def correlation(d2: np.ndarray, length_scale: float | np.ndarray, kind: str = "rbf") -> np.ndarray:
    """``κ`` of squared encoded distances ``d2`` at ``length_scale`` (module docstring)."""
    if kind == "rbf":
        return np.exp(-0.5 * d2 / np.asarray(length_scale) ** 2)
    if kind == "matern52":
        a = SQRT5 * np.sqrt(d2) / np.asarray(length_scale)
        return (1.0 + a + a * a / 3.0) * np.exp(-a)
    raise ValueError(f"kernel must be one of {KERNELS}, got {kind!r}")


def dlog_correlation(d2: np.ndarray, length_scale: float | np.ndarray, kind: str = "rbf") -> np.ndarray:
    """``∂ log κ / ∂ log l`` at squared distances ``d2`` (for the marginal-likelihood gradient)."""
    if kind == "rbf":
        return d2 / np.asarray(length_scale) ** 2
    a = SQRT5 * np.sqrt(d2) / np.asarray(length_scale)
    return (a * a / 3.0) * (1.0 + a) / (1.0 + a + a * a / 3.0)


def squared_distances(E: np.ndarray) -> np.ndarray:
    """Squared Euclidean distances between a factor's encoded levels ``E`` (L × d), shape (L, L)."""
    return ((E[:, None, :] - E[None, :, :]) ** 2).sum(-1)


class ProductKernel:
    """The factorised kernel (``kind``: ``rbf`` or ``matern52``) over ``space``'s grid."""

    def __init__(self, space: SearchSpace, params: KernelParams, kind: str = "rbf"):
        if kind not in KERNELS:
            raise ValueError(f"kernel must be one of {KERNELS}, got {kind!r}")
        self.space, self.kind = space, kind
        self.distances = [squared_distances(E) for E in space.encodings]
        self.set_params(params)

    def set_params(self, params: KernelParams) -> None:
        self.params = params.copy()
        self.factors = [correlation(d2, float(ls), self.kind)
                        for d2, ls in zip(self.distances, self.params.length_scales, strict=True)]
        self._roots: list[np.ndarray] | None = None

    @staticmethod
    def factor_matrix(E: np.ndarray, length_scale: float, kind: str = "rbf") -> np.ndarray:
        """``K_f``: the correlation between a factor's encoded levels ``E`` (L × d), shape (L, L)."""
        return correlation(squared_distances(E), length_scale, kind)

    def roots(self) -> list[np.ndarray]:
        """Square roots ``S_f`` with ``S_f S_fᵀ = K_f`` (symmetric eigen roots, so PSD factors that are
        numerically singular, e.g. with long length scales, still give exact draws)."""
        if self._roots is None:
            out = []
            for K in self.factors:
                w, U = np.linalg.eigh(K)
                out.append(U * np.sqrt(np.clip(w, 0.0, None)))
            self._roots = out
        return self._roots

    def cross(self, levels_a: np.ndarray, levels_b: np.ndarray) -> np.ndarray:
        """``k`` between level vectors ``levels_a`` (n, F) and ``levels_b`` (m, F), shape (n, m)."""
        out = np.full((len(levels_a), len(levels_b)), self.params.signal_var)
        for f, K in enumerate(self.factors):
            out *= K[np.ix_(levels_a[:, f], levels_b[:, f])]
        return out

    def prior_draws(self, z: np.ndarray) -> np.ndarray:
        """Prior function values over the whole grid from standard normals ``z`` (N, q) -> (N, q)."""
        q = z.shape[1]
        x = z.reshape(*self.space.shape, q)
        for axis, S in enumerate(self.roots()):
            x = np.moveaxis(np.tensordot(S, x, axes=([1], [axis])), 0, axis)
        return np.sqrt(self.params.signal_var) * x.reshape(-1, q)

    def dense(self, index: np.ndarray) -> np.ndarray:
        """The kernel from the concatenated encodings, factor by factor (reference for tests; (n, n))."""
        index = np.atleast_1d(index)
        out = np.full((len(index), len(index)), self.params.signal_var)
        lv = self.space.levels(index)
        for f, (E, ls) in enumerate(zip(self.space.encodings, self.params.length_scales, strict=True)):
            X = E[lv[:, f]]
            out *= correlation(((X[:, None, :] - X[None, :, :]) ** 2).sum(-1), float(ls), self.kind)
        return out


#: the paper's kernel (the product RBF), under its earlier name
ProductRBF = ProductKernel


class GridBlocks:
    """The grid split into two blocks of factors (left × right), for fast cross-covariances.

    ``K(grid, X) w`` for observed points ``X`` is ``Σ_j w_j a_j ⊗ b_j`` with ``a_j`` the left-block
    kernel column of ``x_j`` (|A|,) and ``b_j`` the right-block one (|B|,), i.e. the GEMM
    ``A diag(w) Bᵀ`` — N·n multiply-adds without ever storing the (N × n) cross-covariance.
    """

    def __init__(self, space: SearchSpace):
        shape = space.shape
        # split where |A| + |B| is smallest: the per-observation column cost
        best, split = None, 1
        for s in range(1, len(shape)):
            cost = int(np.prod(shape[:s])) + int(np.prod(shape[s:]))
            if best is None or cost < best:
                best, split = cost, s
        self.split = split
        self.left_shape, self.right_shape = shape[:split], shape[split:]
        self.left_levels = np.stack(np.unravel_index(np.arange(int(np.prod(self.left_shape))), self.left_shape), -1)
        # a one-factor space has an empty right block: one column of ones
        self.right_levels = (np.stack(np.unravel_index(np.arange(int(np.prod(self.right_shape))), self.right_shape), -1)
                             if self.right_shape else np.zeros((1, 0), dtype=np.int64))

    def columns(self, kernel: ProductKernel, levels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Left (n, |A|) and right (n, |B|) kernel rows of observed level vectors (n, F).

        The signal variance is carried by the left block."""
        s = self.split
        a = np.full((len(levels), len(self.left_levels)), kernel.params.signal_var)
        for f in range(s):
            a *= kernel.factors[f][levels[:, f]][:, self.left_levels[:, f]]
        b = np.ones((len(levels), len(self.right_levels)))
        for f in range(s, len(kernel.factors)):
            b *= kernel.factors[f][levels[:, f]][:, self.right_levels[:, f - s]]
        return a, b
