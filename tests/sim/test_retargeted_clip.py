"""The env on real data: the shipped Go1 log's Trot, CAR-retargeted onto Tiangou."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.paths import PROJECT_ROOT
from tiangou.retarget.pipeline import retarget
from tiangou.sim.batch import ImitationBatch
from tiangou.sim.config import EnvConfig


@pytest.fixture(scope="module")
def car_trot(go1, tiangou_spec):
    from tiangou.retarget.sources import load_source

    log = load_source(PROJECT_ROOT / "data" / "sample_go1_log.parquet", go1)
    return retarget(log.select_gait("Trot"), go1, tiangou_spec).clip


def test_reference_state_of_a_car_clip_scores_one_and_pd_tracks_it(car_trot, tiangou_spec):
    assert car_trot.robot == "tiangou"
    batch = ImitationBatch([car_trot], 2, EnvConfig(), tiangou_spec, seed=0)
    for frame in (3, 40):
        batch.set_reference_state(0, 0, frame)
        reward, _ = batch.compute_reward()
        assert reward[0] == pytest.approx(1.0, abs=1e-6)
    batch.reset()
    rewards = []
    for _ in range(30):
        terminated, _ = batch.step(np.zeros((2, 12)))
        rewards.append(batch.reward.copy())
        assert not terminated.any(), batch.reasons
    # zero offsets plus the gravity offset follow a CAR trot without falling, well above chance
    assert np.mean(rewards) > 0.5
    batch.close()
