"""The convex MPC alone: it holds the weight, respects friction cones and leaves swing feet unloaded."""

from __future__ import annotations

import numpy as np

from tiangou.config import load_config
from tiangou.go1.mpc import ConvexMPC
from tiangou.go1.scheduler import GaitProgramme

FEET = np.array([[0.19, -0.13, -0.28], [0.19, 0.13, -0.28], [-0.19, -0.13, -0.28], [-0.19, 0.13, -0.28]])


def _state(z=0.28, vx=0.0):
    x = np.zeros(13)
    x[5], x[9], x[12] = z, vx, 9.81
    return x


def test_stand_holds_weight_and_corrects_height():
    cfg = load_config().gaits.mpc
    mpc = ConvexMPC(cfg, 13.0, np.diag([0.15, 0.4, 0.45]))
    ref = np.tile(_state(), (cfg.horizon, 1))
    f = mpc.solve(_state(), ref, FEET, np.ones((cfg.horizon, 4)))
    assert abs(f[:, 2].sum() - 13.0 * 9.81) < 1.0
    low = mpc.solve(_state(z=0.25), ref, FEET, np.ones((cfg.horizon, 4)))
    assert low[:, 2].sum() > f[:, 2].sum() + 5  # too low: push harder


def test_trot_forces_in_cone_and_zero_in_swing():
    cfg = load_config().gaits
    mpc = ConvexMPC(cfg.mpc, 13.0, np.diag([0.15, 0.4, 0.45]))
    prog = GaitProgramme(cfg, ["Trot"], 1.0)
    table = prog.contact_table(0.6, cfg.mpc.horizon, cfg.mpc.dt)
    ref = np.tile(_state(vx=0.8), (cfg.mpc.horizon, 1))
    f = mpc.solve(_state(vx=0.0), ref, FEET, table)
    swing = ~table[0]
    assert swing.sum() == 2 and np.allclose(f[swing], 0.0, atol=1e-3)
    st = f[~swing]
    assert np.all(np.abs(st[:, :2]) <= cfg.mpc.mu * st[:, 2:3] + 1e-3)
    assert f[:, 0].sum() > 1.0  # accelerate forwards
    assert mpc.failures == 0 and len(mpc.solve_times) == 1
