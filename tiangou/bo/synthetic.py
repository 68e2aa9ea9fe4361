"""Synthetic objectives over the search grid — known functions, for tests and benchmarks only.

They stand in for "train PPO, return the average return" where the real objective would take
minutes per trial: the true value of every one of the N grid points is known, so the simple
regret of a search can be computed exactly.

- ``ppo_like``: a smooth bowl around a random optimum in the encoded space, with per-factor
  weights and a learning-rate × batch-size interaction (values ≈ 0 … 6, like average returns);
- ``gp_sample``: one draw from the product-RBF prior itself (length scale 0.5, unit variance);
- ``bumps``: six narrow RBF bumps of random heights at random grid points (multimodal).

Each evaluation adds Gaussian noise (``noise_sd``); with ``divergence`` the most aggressive corner
(largest learning rate with the largest clip) returns NaN, as a diverged training run would.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from tiangou.bo.kernel import KernelParams, ProductRBF
from tiangou.bo.space import SearchSpace

NAMES = ("ppo_like", "gp_sample", "bumps")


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
    raise ValueError(f"unknown synthetic objective {name!r} (known: {', '.join(NAMES)})")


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
