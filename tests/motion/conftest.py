"""A small real Go1 log: the shipped sample (written by the simulator), trimmed."""

from __future__ import annotations

import pandas as pd
import pytest

from tiangou.paths import data_dir


@pytest.fixture(scope="session")
def sample_log() -> pd.DataFrame:
    return pd.read_parquet(data_dir() / "sample_go1_log.parquet")


@pytest.fixture
def small_log(sample_log) -> pd.DataFrame:
    """The first 2 s (sensor + ground-truth columns)."""
    return sample_log[sample_log["t"] < 2.0].reset_index(drop=True).copy()
