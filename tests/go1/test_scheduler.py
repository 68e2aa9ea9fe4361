"""The gait programme: schedules follow their definition and whole cycles fill each gait."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.config import load_config
from tiangou.errors import ConfigError
from tiangou.go1.scheduler import GaitProgramme


def test_trot_pairs_and_duty():
    cfg = load_config().gaits
    prog = GaitProgramme(cfg, ["Trot"], 2.0)
    seg = prog.segments[-1]
    ts = np.arange(seg.start, seg.end, 0.001)
    stance = np.array([prog.leg_phase(t)[0] for t in ts])
    assert np.allclose(stance.mean(axis=0), 0.5, atol=0.01)
    assert np.array_equal(stance[:, 0], stance[:, 3]) and np.array_equal(stance[:, 1], stance[:, 2])
    assert not np.array_equal(stance[:, 0], stance[:, 1])
    assert (seg.end - seg.start) / cfg.gaits["Trot"].period == pytest.approx(round((seg.end - seg.start) / cfg.gaits["Trot"].period))


def test_command_ramps_between_gaits():
    cfg = load_config().gaits
    prog = GaitProgramme(cfg, ["Trot", "Backward Trot"], 1.0)
    start = prog.segments[-1].start
    assert prog.command(start - 0.01)[0] == pytest.approx(0.8)
    assert -0.6 < prog.command(start + 0.1)[0] < 0.8
    assert prog.command(start + cfg.physics.ramp_s + 0.01)[0] == pytest.approx(-0.6)


def test_unknown_gait():
    with pytest.raises(ConfigError, match="unknown gait 'Gallop'"):
        GaitProgramme(load_config().gaits, ["Gallop"])


def test_config_rejects_bad_offsets():
    with pytest.raises(ConfigError, match=r"gaits\.gaits\.Trot\.offsets"):
        _ = load_config(overrides=["gaits.gaits.Trot.offsets=[0, 0.5, 1.5, 0]"]).gaits


def test_gait_change_continues_the_contact_state():
    """Bound → Canter: the Canter starts at a phase where no leg mid-swing in the Bound is planned to land."""
    cfg = load_config().gaits
    prog = GaitProgramme(cfg, ["Bound", "Canter"], 1.0)
    bound, canter = prog.segments[-2:]
    assert bound.phase0 == 0.0 and canter.phase0 != 0.0
    s_old, p_old, _ = prog.leg_phase(canter.start - 1e-6)
    s_new, _, _ = prog.leg_phase(canter.start + 1e-6)
    assert not np.any(~s_old & s_new & (p_old < 0.5)), (s_old, p_old, s_new)
    # whole cycles from the matched phase: the schedule is still the Canter's own
    ts = np.arange(canter.start, canter.end, 0.001)
    stance = np.array([prog.leg_phase(t)[0] for t in ts])
    assert np.allclose(stance.mean(axis=0), cfg.gaits["Canter"].duty, atol=0.01)
