"""Fixtures of the retargeting tests: small constructed Go1 gaits (exact FK ground truth)."""

from __future__ import annotations

import pytest

from tiangou.retarget.reference_gait import reference_gait


@pytest.fixture(scope="session")
def trot(go1):
    """1 s of a constructed Go1 trot at 50 Hz (planted stance feet, no slip in the source)."""
    return reference_gait(go1, "Trot", seconds=1.0, rate=50.0, vx=0.4)


@pytest.fixture(scope="session")
def drifting_trot(go1):
    """The same trot with every stance foot sliding forward at 0.1 m/s in the source."""
    return reference_gait(go1, "Trot", seconds=1.0, rate=50.0, vx=0.4, stance_drift=(0.1, 0.0))
