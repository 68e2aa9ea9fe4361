"""Detect a diverged run: NaN or inf in actions, observations, rewards or losses.

A hyperparameter search has to treat a diverged run as a failed trial, so every check raises the
one :class:`tiangou.errors.TrainingDiverged` with what went non-finite and at which iteration.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import torch

from tiangou.errors import TrainingDiverged


def check_tensor(name: str, value: torch.Tensor, iteration: int) -> None:
    """Raise :class:`TrainingDiverged` if ``value`` holds a NaN or inf."""
    if not bool(torch.isfinite(value).all()):
        bad = int((~torch.isfinite(value)).sum())
        kind = "NaN" if bool(torch.isnan(value).any()) else "inf"
        raise TrainingDiverged(f"{kind} in {name} at iteration {iteration} ({bad} of {value.numel()} values)")


def check_observations(obs: Mapping[str, torch.Tensor], iteration: int) -> None:
    """Every observation group must be finite (a blown-up simulation shows here first)."""
    for group, value in obs.items():
        check_tensor(f"observation group '{group}'", value, iteration)


def check_losses(losses: Mapping[str, float], iteration: int) -> None:
    """Every PPO loss of an update must be finite."""
    for name, value in losses.items():
        if value is not None and not math.isfinite(float(value)):
            raise TrainingDiverged(f"{value} in the {name} loss at iteration {iteration}")
