"""Synthetic objectives over the search grid — known functions, for tests and benchmarks only.

They stand in for "train PPO, return the average return" where the real objective would take
minutes per trial: the true value of every one of the N grid points is known, so the simple
regret of a search can be computed exactly.

- ``ppo_like``: a smooth bowl around a random optimum in the encoded space, with per-factor
  weights and a learning-rate × batch-size interaction (values ≈ 0 … 6, like average returns);
- ``gp_sample``: one draw from the product-RBF prior itself (length scale 0.5, unit variance);
- ``bumps``: six narrow RBF bumps of random heights at random grid points (multimodal).

Standard test functions, discretised onto the same grid (negated: larger is better):

- ``branin``: Branin (3 global minima) on two axes, the other factors irrelevant (a test of
  low effective dimension);
- ``hartmann6``: Hartmann-6 (one global optimum, narrow, with 4 local ones) on six axes;
- ``levy``: Levy (highly multimodal) on every continuous axis.

How the grid is mapped onto them. Every factor's encoded axes already lie in [0, 1] (see
:mod:`tiangou.bo.space`); the *continuous axes* are those of the non-categorical factors, taken
as coordinates ``u``: first the single-axis factors (ordinal, log, log2) in file order, then the
axes of the multi-axis ones (``widths``: one per layer) in file order. On the paper's space that
is ``learning_rate, clip, epochs, batch_size, gamma, lam, hidden[0], hidden[1]`` (8 axes, each
with only 3–4 distinct grid values; ``hidden`` has 7 points in its 2-d square).

- ``hartmann6``: ``x = u`` on the first 6 continuous axes (the 6 ordinal/log factors of the
  paper's space), through a seeded permutation of the 6 coordinates and a seeded reflection
  ``x_j -> 1 - x_j`` of each: the domain [0, 1]^6 and the optimum value 3.32237 are unchanged.
- ``branin``: ``x1 = -5 + 15 u_a``, ``x2 = 15 u_b`` with (a, b) = (learning_rate, batch_size)
  where the space has both (else its first two continuous axes), seeded swap and reflection of
  the two (8 variants in all); the grid sees only the 4 × 4 cells of those two factors.
- ``levy``: ``x_j = 20 u_j - 10 + δ_j`` on every continuous axis, a seeded permutation of the
  coordinates and a seeded shift δ_j that puts the optimum (x = 1) at u_j ∈ [0.15, 0.85], not at
  the centre of the cube nor at a grid corner. (Levy ripples with period 4 in x while the grid
  steps by ≈ 7, so on the grid it is a bowl with pseudo-random ripples.)

Each categorical factor adds an offset per level: a seeded level 0, the others −U(0.1, 0.5) ×
the span of the function over the grid. The sum is then rescaled affinely so that it spans
exactly 0 … 6 over the grid (like ``ppo_like``), so one ``noise_sd`` means the same on every
objective; :func:`continuous_optimum` is the continuous optimum under that same map (≥ 6: the
grid's best is at most the function's). A space with too few continuous axes for a function is
a ``ValueError``.

Each evaluation adds Gaussian noise (``noise_sd``); with ``divergence`` the most aggressive corner
(largest learning rate with the largest clip) returns NaN, as a diverged training run would.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from tiangou.bo.kernel import KernelParams, ProductRBF
from tiangou.bo.space import SearchSpace

NAMES = ("ppo_like", "gp_sample", "bumps", "branin", "hartmann6", "levy")
#: the standard test functions and how many continuous axes each needs
STANDARD = {"branin": 2, "hartmann6": 6, "levy": 1}
#: what the rescaled objectives span over the grid
SPAN = 6.0


def _encoded_grid(space: SearchSpace) -> list[np.ndarray]:
    """Per-factor encodings of every grid point: list of (N, d_f)."""
    lv = space.levels(np.arange(space.size))
    return [E[lv[:, f]] for f, E in enumerate(space.encodings)]


def true_values(space: SearchSpace, name: str, seed: int) -> np.ndarray:
    """The noiseless objective at every grid point, shape (N,)."""
    # a stream of its own: a study seeded alike must not draw this very function as its prior sample
    rng = np.random.default_rng([seed, 0x5EED, 17])
    if name == "gp_sample":
        k = ProductRBF(space, KernelParams(1.0, np.full(len(space.factors), 0.5)))
        return k.prior_draws(rng.standard_normal((space.size, 1)))[:, 0]
    enc = _encoded_grid(space)
    if name == "ppo_like":
        centre = space.levels(int(rng.integers(space.size)))
        out = np.full(space.size, 6.0)
        for f, (E, e) in enumerate(zip(space.encodings, enc, strict=True)):
            w = rng.uniform(0.5, 2.0)
            out -= w * ((e - E[centre[f]]) ** 2).sum(1)
        names = [f.name for f in space.factors]
        if "learning_rate" in names and "batch_size" in names:
            a, b = enc[names.index("learning_rate")][:, 0], enc[names.index("batch_size")][:, 0]
            out -= 1.5 * (a - b) ** 2  # large steps want large batches
        return out
    if name == "bumps":
        X = np.concatenate(enc, axis=1)
        out = np.zeros(space.size)
        for _ in range(6):
            c = X[int(rng.integers(space.size))]
            out += rng.uniform(1.0, 5.0) * np.exp(-0.5 * ((X - c) ** 2).sum(1) / 0.35**2)
        return out
    if name in STANDARD:
        return _standard(space, name, rng)[0]
    raise ValueError(f"unknown synthetic objective {name!r} (known: {', '.join(NAMES)})")


# ---- standard test functions (minimisation form, as published; x: (n, d)) ----------------------------

_H6_ALPHA = np.array([1.0, 1.2, 3.0, 3.2])
_H6_A = np.array([[10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
                  [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
                  [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
                  [17.0, 8.0, 0.05, 10.0, 0.1, 14.0]])
_H6_P = 1e-4 * np.array([[1312, 1696, 5569, 124, 8283, 5886],
                         [2329, 4135, 8307, 3736, 1004, 9991],
                         [2348, 1451, 3522, 2883, 3047, 6650],
                         [4047, 8828, 8732, 5743, 1091, 381]])
#: the published minimisers and minima
H6_XMIN = np.array([0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573])
H6_FMIN = -3.32237
BRANIN_FMIN = 0.397887


def hartmann6(x: np.ndarray) -> np.ndarray:
    """Hartmann-6 on [0, 1]^6 (minimum −3.32237 at :data:`H6_XMIN`)."""
    x = np.atleast_2d(x)
    return -(_H6_ALPHA * np.exp(-(_H6_A * (x[:, None, :] - _H6_P) ** 2).sum(-1))).sum(-1)


def branin(x: np.ndarray) -> np.ndarray:
    """Branin on [−5, 10] × [0, 15] (minimum 0.397887 at (−π, 12.275), (π, 2.275), (9.42478, 2.475))."""
    x = np.atleast_2d(x)
    x1, x2 = x[:, 0], x[:, 1]
    b, c, t = 5.1 / (4 * np.pi**2), 5 / np.pi, 1 / (8 * np.pi)
    return (x2 - b * x1**2 + c * x1 - 6) ** 2 + 10 * (1 - t) * np.cos(x1) + 10


def levy(x: np.ndarray) -> np.ndarray:
    """Levy in d dimensions (minimum 0 at x = 1)."""
    w = 1 + (np.atleast_2d(x) - 1) / 4
    head = np.sin(np.pi * w[:, 0]) ** 2
    mid = ((w[:, :-1] - 1) ** 2 * (1 + 10 * np.sin(np.pi * w[:, :-1] + 1) ** 2)).sum(1)
    tail = (w[:, -1] - 1) ** 2 * (1 + np.sin(2 * np.pi * w[:, -1]) ** 2)
    return head + mid + tail


def continuous_axes(space: SearchSpace) -> list[tuple[str, int]]:
    """(factor name, encoding column) of every continuous axis, in the order of the module docstring."""
    single = [(f.name, 0) for f, E in zip(space.factors, space.encodings, strict=True)
              if f.kind != "categorical" and E.shape[1] == 1]
    multi = [(f.name, j) for f, E in zip(space.factors, space.encodings, strict=True)
             if f.kind != "categorical" and E.shape[1] > 1 for j in range(E.shape[1])]
    return single + multi


def _axis_coordinates(space: SearchSpace, axes: list[tuple[str, int]]) -> np.ndarray:
    """Coordinates u in [0, 1] of every grid point on ``axes``: (N, len(axes))."""
    lv = space.levels(np.arange(space.size))
    names = [f.name for f in space.factors]
    cols = []
    for name, j in axes:
        f = names.index(name)
        cols.append(space.encodings[f][lv[:, f], j])
    return np.stack(cols, axis=1)


def _standard(space: SearchSpace, name: str, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """(values over the grid, the continuous optimum) of a standard function, both rescaled."""
    axes = continuous_axes(space)
    need = STANDARD[name]
    if len(axes) < need:
        raise ValueError(f"synthetic objective {name!r} needs at least {need} continuous (non-categorical) "
                         f"encoded axes; this search space has {len(axes)} "
                         f"({', '.join(f'{n}[{j}]' for n, j in axes) or 'none'})")
    if name == "hartmann6":
        u = _axis_coordinates(space, axes[:6])
        perm, flip = rng.permutation(6), rng.integers(0, 2, 6).astype(bool)
        x = np.where(flip, 1 - u, u)[:, perm]
        g, g_opt = -hartmann6(x), -H6_FMIN
    elif name == "branin":
        names = [n for n, _ in axes]
        pair = ([("learning_rate", 0), ("batch_size", 0)] if {"learning_rate", "batch_size"} <= set(names)
                else axes[:2])
        u = _axis_coordinates(space, pair)
        perm, flip = rng.permutation(2), rng.integers(0, 2, 2).astype(bool)
        u = np.where(flip, 1 - u, u)[:, perm]
        g, g_opt = -branin(np.stack([-5 + 15 * u[:, 0], 15 * u[:, 1]], axis=1)), -BRANIN_FMIN
    else:  # levy
        d = len(axes)
        u = _axis_coordinates(space, axes)[:, rng.permutation(d)]
        u_opt = rng.uniform(0.15, 0.85, d)  # where x = 1 lies: x = 1 + 20 (u - u_opt) = 20 u - 10 + δ
        g, g_opt = -levy(1 + 20 * (u - u_opt)), 0.0
    span = float(np.ptp(g))
    lv = space.levels(np.arange(space.size))
    for f, factor in enumerate(space.factors):
        if factor.kind == "categorical" and factor.size > 1:
            offsets = -rng.uniform(0.1, 0.5, factor.size) * span
            offsets[rng.integers(factor.size)] = 0.0
            g = g + offsets[lv[:, f]]
    lo, hi = float(g.min()), float(g.max())
    if hi <= lo:
        raise ValueError(f"synthetic objective {name!r} is constant over this search space")
    scale = SPAN / (hi - lo)
    return (g - lo) * scale, (g_opt - lo) * scale


def continuous_optimum(space: SearchSpace, name: str, seed: int) -> float:
    """The optimum of standard function ``name``'s continuous version, on the grid's scale (≥ grid max)."""
    if name not in STANDARD:
        raise ValueError(f"{name!r} is not one of the standard functions ({', '.join(STANDARD)})")
    return _standard(space, name, np.random.default_rng([seed, 0x5EED, 17]))[1]


def burn_cpu(seconds: float) -> None:
    """Busy CPU work for ``seconds`` (a stand-in for a training run's compute, not a sleep)."""
    end = time.perf_counter() + seconds
    a = np.ones((64, 64))
    while time.perf_counter() < end:
        a = np.tanh(a @ a * 1e-3)


class SyntheticObjective:
    """A known objective over ``space``: ``obj(config)`` -> noisy value (NaN where it "diverges")."""

    def __init__(self, space: SearchSpace, name: str = "ppo_like", seed: int = 0, noise_sd: float = 0.05,
                 work_s: float = 0.0, divergence: bool = False):
        self.space, self.name, self.noise_sd, self.work_s = space, name, float(noise_sd), float(work_s)
        self.values = true_values(space, name, seed)
        self.diverges = np.zeros(space.size, dtype=bool)
        names = [f.name for f in space.factors]
        if divergence and "learning_rate" in names and "clip" in names:
            lv = space.levels(np.arange(space.size))
            lr_f, clip_f = space.factor("learning_rate"), space.factor("clip")
            lr_top = int(np.argmax(lr_f.values))
            clip_top = int(np.argmax(clip_f.values))
            self.diverges = (lv[:, names.index("learning_rate")] == lr_top) & (lv[:, names.index("clip")] == clip_top)
        self.best_value = float(self.values[~self.diverges].max())

    def true_value(self, index: int) -> float:
        return float("nan") if self.diverges[index] else float(self.values[index])

    def __call__(self, config: dict[str, Any], rng: np.random.Generator | None = None) -> float:
        """Noisy value of ``config`` (burns ``work_s`` of CPU first)."""
        if self.work_s:
            burn_cpu(self.work_s)
        i = self.space.index_of(config)
        rng = rng or np.random.default_rng()
        return self.true_value(i) + self.noise_sd * float(rng.standard_normal())
