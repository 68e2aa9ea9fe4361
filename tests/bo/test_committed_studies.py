"""The study files committed under docs/ load, and the figures docs/bo.md quotes from them are what they hold."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tiangou.bo import Study

DOCS = Path(__file__).resolve().parents[2] / "docs"


@pytest.mark.parametrize("name", sorted(p.name for p in DOCS.glob("bo-study-*.json")))
def test_committed_study_loads_with_its_trials(name):
    study = Study.load(DOCS / name)
    assert study.completed(), f"{name}: no completed trial"
    for trial in study.completed():
        assert study.space.index_of(trial.config) == trial.index
        assert np.isfinite(trial.value)


def test_command_trot_study_hstar_readings_differ_as_documented():
    study = Study.load(DOCS / "bo-study-command-trot.json")
    ran = {t.index: t for t in study.completed()}
    assert len(ran) == 16
    mean = study.gp.mean()
    grid, trials = study.best_index("grid"), study.best_index("trials")
    # among the trials: the best posterior mean of a configuration that was measured
    assert trials in ran and ran[trials].id == 13
    assert study.space.config(trials)["actor_hidden"] == [1024, 512]
    # over the grid: an unvisited configuration whose mean lies above every measured value
    assert grid not in ran
    assert mean[grid] > max(t.value for t in ran.values()) > mean[trials]
    assert study.space.config(grid)["actor_hidden"] == [512, 256]
