"""Small search spaces for exact (dense) reference checks."""

from __future__ import annotations

import os

import numpy as np
import pytest

# the first ephemeral Prefect server start migrates SQLite; give it time on a loaded machine
os.environ.setdefault("PREFECT_SERVER_EPHEMERAL_STARTUP_TIMEOUT_SECONDS", "180")

from tiangou.bo import SearchSpace


@pytest.fixture()
def small_space() -> SearchSpace:
    """3 × 4 × 3 × 2 = 72 points: one factor of every kind that matters."""
    return SearchSpace.from_dict({"factors": [
        {"name": "activation", "kind": "categorical", "values": ["tanh", "relu", "elu"]},
        {"name": "learning_rate", "kind": "log", "values": [5e-4, 1e-5, 5e-5, 1e-4]},
        {"name": "hidden", "kind": "widths", "values": [[256, 256], [512, 256], [1024, 1024]],
         "fields": ["actor_hidden", "critic_hidden"]},
        {"name": "clip", "kind": "ordinal", "values": [0.1, 0.3]},
    ], "baseline": {"activation": "relu", "learning_rate": 1e-5, "hidden": [512, 256], "clip": 0.1},
        "architecture": ["activation", "hidden"]})


@pytest.fixture(scope="session")
def paper_space() -> SearchSpace:
    return SearchSpace.from_yaml()


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
