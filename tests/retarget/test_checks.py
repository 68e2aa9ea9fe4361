"""Physical checks: each check fails on the motion it exists for, and failures are listed by name."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.retarget.checks import CHECKS, failed_checks, physical_checks


def _standing(spec, frames: int = 20):
    """A clip standing at the default pose: feet resting on the ground, root at standing height."""
    feet = np.zeros((frames, 4, 3))
    feet[..., 2] = spec.foot_radius  # sphere resting on z = 0
    q = np.tile(spec.default_q, (frames, 1))
    root = np.tile([0.0, 0.0, 0.5], (frames, 1))
    contacts = np.ones((frames, 4), dtype=bool)
    return feet, q, root, contacts


def test_a_standing_clip_passes_every_check(tiangou_spec):
    feet, q, root, contacts = _standing(tiangou_spec)
    checks = physical_checks(tiangou_spec, feet, q, root, 0.5, contacts=contacts)
    assert checks["passed"] and failed_checks(checks) == [] and checks["stance_foot_gap_m"] == 0.0


def test_feet_that_never_reach_the_ground_fail_by_name(tiangou_spec):
    feet, q, root, contacts = _standing(tiangou_spec)
    feet[:, 2, 2] += 0.05  # one foot hovers 5 cm above the ground through its stance
    checks = physical_checks(tiangou_spec, feet, q, root, 0.5, contacts=contacts)
    assert abs(checks["stance_foot_gap_m"] - 0.05) < 1e-12
    assert failed_checks(checks) == ["stance_feet_on_ground"] and not checks["passed"]
    # the same foot lifted only in its swing frames is fine: stance is the source's flags
    feet, q, root, contacts = _standing(tiangou_spec)
    feet[5:10, 2, 2] += 0.05
    contacts[5:10, 2] = False
    assert physical_checks(tiangou_spec, feet, q, root, 0.5, contacts=contacts)["passed"]


def test_failed_checks_lists_checks_only(tiangou_spec):
    feet, q, root, contacts = _standing(tiangou_spec)
    feet[3, 0, 2] = -0.05  # through the floor
    root[:, 2] = 0.1  # far below standing height
    checks = physical_checks(tiangou_spec, feet, q, root, 0.5, contacts=contacts)
    names = failed_checks(checks)
    assert names == ["feet_above_ground", "root_height_plausible"]
    assert "passed" not in names and set(names) <= set(CHECKS)


def test_sliding_stance_feet_fail_only_where_the_check_is_configured(tiangou_spec):
    from tiangou.retarget.config import ChecksConfig

    feet, q, root, contacts = _standing(tiangou_spec)
    feet[:, 1, 0] += 0.01 * np.arange(len(feet))  # one stance foot slides 1 cm a frame: 0.5 m/s at 50 Hz
    off = physical_checks(tiangou_spec, feet, q, root, 0.5, contacts=contacts, dt=0.02)
    assert off["stance_slip_speed_mps"] == pytest.approx(0.5 / 4)  # the mean over the four feet's stance
    assert off["passed"] and "stance_feet_planted" not in off  # off by default: CAR as printed slides
    on = physical_checks(tiangou_spec, feet, q, root, 0.5, ChecksConfig(max_stance_slip_speed=0.05), contacts, 0.02)
    assert failed_checks(on) == ["stance_feet_planted"] and not on["passed"]
    # the same motion in swing is not a slide
    contacts[:, 1] = False
    swing = physical_checks(tiangou_spec, feet, q, root, 0.5, ChecksConfig(max_stance_slip_speed=0.05), contacts, 0.02)
    assert swing["stance_slip_speed_mps"] == 0.0 and swing["stance_feet_planted"] and swing["passed"]
