"""Small shared inputs for the environment tests: a synthetic trot clip and a tiny config."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def trot(tiangou_spec):
    from tiangou.sim.reference import synthetic_trot_clip

    return synthetic_trot_clip(tiangou_spec, seconds=2.0, fps=50.0, speed=0.5)


@pytest.fixture(scope="session")
def turn(tiangou_spec):
    from tiangou.sim.reference import synthetic_trot_clip

    return synthetic_trot_clip(tiangou_spec, seconds=1.5, fps=60.0, speed=0.3, yaw_rate=0.4)


@pytest.fixture()
def cfg():
    from tiangou.sim.config import EnvConfig

    return EnvConfig(episode_seconds=1.0)


@pytest.fixture(params=["pybullet", "mujoco"])
def backend(request):
    """Each CPU physics backend (``env.backend``); the GPU one is tested in tests/sim/test_backends.py."""
    return request.param
