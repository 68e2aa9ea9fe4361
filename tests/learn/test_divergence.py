"""NaN/inf detection raises TrainingDiverged naming what diverged and when."""

from __future__ import annotations

import math

import pytest
import torch

from tiangou.errors import TiangouError, TrainingDiverged
from tiangou.learn.divergence import check_losses, check_observations, check_tensor


def test_finite_values_pass():
    check_tensor("actions", torch.zeros(3, 12), 0)
    check_observations({"policy": torch.ones(2, 5), "critic": torch.ones(2, 7)}, 0)
    check_losses({"value": 0.5, "surrogate": -0.1}, 0)


def test_nan_and_inf_are_caught():
    x = torch.zeros(4, 12)
    x[2, 3] = float("nan")
    with pytest.raises(TrainingDiverged, match=r"NaN in actions at iteration 5 \(1 of 48"):
        check_tensor("actions", x, 5)
    x[2, 3] = float("inf")
    with pytest.raises(TrainingDiverged, match="inf in actions"):
        check_tensor("actions", x, 5)
    with pytest.raises(TrainingDiverged, match="observation group 'critic'"):
        check_observations({"policy": torch.ones(1, 2), "critic": torch.full((1, 2), math.nan)}, 1)
    with pytest.raises(TrainingDiverged, match="surrogate loss at iteration 3"):
        check_losses({"value": 1.0, "surrogate": math.nan}, 3)
    assert issubclass(TrainingDiverged, TiangouError)
