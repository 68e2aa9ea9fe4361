"""The env section, the synthetic trot reference and its resampling at the control rate."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.config import load_config
from tiangou.errors import ConfigError, DataError
from tiangou.sim.config import EnvConfig
from tiangou.sim.motion_table import MotionTable


def test_env_section_loads_with_paper_defaults():
    cfg = load_config().env
    assert isinstance(cfg, EnvConfig)
    assert (cfg.kp, cfg.kd, cfg.torque_limit, cfg.sim_dt, cfg.control_dt) == (None, None, None, 0.002, 0.02)  # the robot's
    r = cfg.reward
    assert (r.w_pose, r.w_velocity, r.w_root_pose, r.w_root_velocity) == (0.6, 0.1, 0.15, 0.15)
    assert cfg.substeps == 10 and cfg.max_episode_length == 500
    assert not cfg.randomization.enabled and cfg.payload_kg == 0.0


@pytest.mark.parametrize("override, field", [("env.control_dt=0.003", "whole multiple"),
                                             ("env.payload_kg=41", "payload_kg"),
                                             ("env.randomization.friction=[1.0,0.5]", "friction")])
def test_bad_env_values_name_the_field(override, field):
    with pytest.raises(ConfigError, match=field):
        load_config(overrides=[override])  # sections named by overrides validate at once


def test_synthetic_trot_moves_forward_with_diagonal_contacts(trot, tiangou_spec):
    assert trot.robot == "tiangou" and len(trot) == 101 and trot.meta["source"] == "synthetic"
    speed = (trot.root_pos[-1, 0] - trot.root_pos[0, 0]) / trot.duration
    assert speed == pytest.approx(0.5, rel=1e-6)
    # diagonal pairs FR+RL and FL+RR alternate; each foot is in stance half the time
    assert np.array_equal(trot.contacts[:, 0], trot.contacts[:, 3])
    assert np.array_equal(trot.contacts[:, 1], trot.contacts[:, 2])
    assert not np.any(trot.contacts[:, 0] & trot.contacts[:, 1])
    assert trot.contacts.mean() == pytest.approx(0.5, abs=0.03)
    assert np.all(trot.q >= tiangou_spec.q_lower) and np.all(trot.q <= tiangou_spec.q_upper)
    # stance feet near the ground, swing feet lifted
    z = trot.foot_pos[..., 2]
    assert z[trot.contacts].max() < 0.06 and z[~trot.contacts].max() > 0.1


def test_motion_table_resamples_with_velocities_and_command(trot, turn):
    table = MotionTable([trot, turn], 0.02, robot="tiangou")
    assert table.num_clips == 2 and table.lengths[0] == 101 and table.lengths[1] == 76
    t1 = table.offsets[1]
    # a 60 fps clip resampled at 50 Hz: yaw rate and forward speed survive
    assert np.allclose(table.command[t1 + 2:t1 + 70, 0], 0.3, atol=2e-3)
    assert np.allclose(table.command[t1 + 2:t1 + 70, 2], 0.4, atol=2e-3)
    assert np.allclose(table.command[5:95], [0.5, 0.0, 0.0], atol=1e-6)
    # joint velocities agree with finite differences of the resampled angles (thighs are smooth;
    # calves have a kink where swing starts)
    fd = np.diff(table.q[:101, 1::3], axis=0) / 0.02
    mid = 0.5 * (table.dq[:100, 1::3] + table.dq[1:101, 1::3])
    assert np.abs(fd - mid)[5:95].max() < 0.1 and np.abs(table.dq[:101, 1::3]).max() > 0.5
    assert np.allclose(np.linalg.norm(table.root_quat, axis=1), 1.0)
    assert list(table.row(np.array([0, 1]), np.array([500, 3]))) == [100, t1 + 3]


def test_motion_table_rejects_a_clip_of_another_robot(trot):
    go1_clip = trot.slice(0, 10)
    go1_clip.robot = "go1"
    with pytest.raises(DataError, match="go1"):
        MotionTable([go1_clip], 0.02, robot="tiangou")
