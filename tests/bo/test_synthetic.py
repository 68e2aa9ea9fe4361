"""The standard test functions discretised onto the search grid (tiangou.bo.synthetic)."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.bo import SearchSpace, SyntheticObjective
from tiangou.bo.synthetic import (
    H6_FMIN,
    H6_XMIN,
    SPAN,
    STANDARD,
    branin,
    continuous_axes,
    continuous_optimum,
    hartmann6,
    levy,
    true_values,
)


def test_published_optima() -> None:
    assert hartmann6(H6_XMIN)[0] == pytest.approx(H6_FMIN, abs=1e-5)
    minimisers = np.array([[-np.pi, 12.275], [np.pi, 2.275], [9.42478, 2.475]])
    np.testing.assert_allclose(branin(minimisers), 0.397887, atol=1e-5)
    assert levy(np.ones((1, 8)))[0] == pytest.approx(0.0, abs=1e-12)


def test_paper_space_axes(paper_space: SearchSpace) -> None:
    names = [n for n, _ in continuous_axes(paper_space)]
    assert names == ["learning_rate", "clip", "epochs", "batch_size", "gamma", "lam", "hidden", "hidden"]


@pytest.mark.parametrize("name", sorted(STANDARD))
def test_values_span_and_argmax(paper_space: SearchSpace, name: str) -> None:
    argmaxes = set()
    for seed in range(4):
        v = true_values(paper_space, name, seed)
        assert v.shape == (paper_space.size,) and np.isfinite(v).all()
        assert v.min() == pytest.approx(0.0, abs=1e-9) and v.max() == pytest.approx(SPAN, abs=1e-9)
        top = v >= v.max() - 1e-9
        if name == "branin":  # only learning_rate × batch_size (× activation) matter: one cell of 48
            assert top.sum() == paper_space.size // 48
        elif name == "hartmann6":  # hidden is irrelevant: 7 ties at most
            assert top.sum() <= 7
        else:
            assert top.sum() == 1
        assert continuous_optimum(paper_space, name, seed) >= v.max() - 1e-9
        argmaxes.add(int(np.argmax(v)))
    assert len(argmaxes) >= 2  # different seeds, different problems
    np.testing.assert_array_equal(true_values(paper_space, name, 3), v)  # and the same seed, the same one


def test_hartmann6_optimum_structure(paper_space: SearchSpace) -> None:
    for seed in range(3):
        v = true_values(paper_space, "hartmann6", seed)
        opt = continuous_optimum(paper_space, "hartmann6", seed)
        # the grid misses the narrow optimum: strictly below it, but well above the bulk of the grid
        assert SPAN < opt < 2 * SPAN
        assert np.median(v) < 0.25 * SPAN


def test_objective_wraps_them(paper_space: SearchSpace) -> None:
    obj = SyntheticObjective(paper_space, "levy", seed=1, noise_sd=0.0, divergence=True)
    assert obj.best_value <= SPAN and obj.diverges.sum() == paper_space.size // 16
    i = int(np.flatnonzero(~obj.diverges)[5])
    assert obj(paper_space.config(i)) == pytest.approx(obj.values[i])


def test_too_few_axes(small_space: SearchSpace) -> None:
    assert len(continuous_axes(small_space)) == 4  # learning_rate, clip, hidden[0], hidden[1]
    assert np.ptp(true_values(small_space, "branin", 0)) == pytest.approx(SPAN)
    assert np.isfinite(true_values(small_space, "levy", 0)).all()
    with pytest.raises(ValueError, match="hartmann6.*at least 6 continuous.*has 4"):
        true_values(small_space, "hartmann6", 0)
    only_categorical = SearchSpace.from_dict({"factors": [{"name": "a", "kind": "categorical", "values": [1, 2]}]})
    with pytest.raises(ValueError, match="levy.*has 0 .*none"):
        true_values(only_categorical, "levy", 0)
    with pytest.raises(ValueError, match="unknown synthetic objective"):
        true_values(small_space, "rosenbrock", 0)
