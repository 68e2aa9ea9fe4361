"""The simulation backends behind one seam: PyBullet and MuJoCo alike where they must be, MuJoCo Warp
equal to MuJoCo, threads equal to one thread, and clear errors where a backend cannot run."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.errors import ConfigError
from tiangou.sim.batch import ImitationBatch


def _open_loop(trot, cfg, spec, n=2, steps=40, action=0.0):
    batch = ImitationBatch([trot], n, cfg.model_copy(update={"rsi": False}), spec, seed=0)
    try:
        rewards, heights, states = [], [], []
        for _ in range(steps):
            batch.step(np.full((n, 12), action))
            rewards.append(batch.reward.copy())
            heights.append(batch.worlds.pos[:, 2].copy())
            states.append(batch.worlds.state.copy())
        return np.array(rewards), np.array(heights), np.array(states), batch.worlds.foot_contact.copy()
    finally:
        batch.close()


def test_pybullet_and_mujoco_track_an_open_loop_trot_alike(trot, cfg, tiangou_spec):
    """The reference's PD targets played open loop for 0.8 s: the Eq. 13 reward and the base height agree
    between the simulators (their contact models differ, so not to the digit: docs/simulators.md)."""
    out = {b: _open_loop(trot, cfg.model_copy(update={"backend": b}), tiangou_spec) for b in ("pybullet", "mujoco")}
    (rp, hp, _, _), (rm, hm, _, _) = out["pybullet"], out["mujoco"]
    assert abs(rp.mean() - rm.mean()) < 0.05, (rp.mean(), rm.mean())
    assert np.abs(hp - hm).max() < 0.03
    assert rm.mean() > 0.4  # it walks the trot, not lying on the ground


def test_mujoco_threads_give_the_same_worlds_as_one_thread(trot, cfg, tiangou_spec):
    base = cfg.model_copy(update={"backend": "mujoco"})
    one = _open_loop(trot, base, tiangou_spec, n=4, steps=10, action=0.3)
    two = _open_loop(trot, base.model_copy(update={"mujoco": base.mujoco.model_copy(update={"threads": 2})}),
                     tiangou_spec, n=4, steps=10, action=0.3)
    assert np.array_equal(one[2], two[2]) and np.array_equal(one[3], two[3])


def test_mujoco_vec_env_matches_across_worker_counts(trot, cfg, tiangou_spec):
    import torch

    from tiangou.sim.vec_env import TiangouVecEnv

    c = cfg.model_copy(update={"backend": "mujoco"})
    runs = []
    for workers in (1, 2):
        env = TiangouVecEnv([trot], 4, c, workers=workers, seed=3, spec=tiangou_spec)
        obs = [env.step(torch.full((4, 12), 0.2))[0]["critic"].clone() for _ in range(5)]
        env.close()
        runs.append(torch.stack(obs))
    assert torch.equal(runs[0], runs[1]) and torch.isfinite(runs[0]).all()


def test_the_simulated_robot_stands_and_publishes_on_mujoco(tiangou_spec):
    """The deploy path's simulated robot (motors, torques from the bridge's PD at 500 Hz) on MuJoCo."""
    import lcm

    from tiangou.deploy.sim_robot import SimRobot, SimRobotConfig

    lc = lcm.LCM("memq://")
    got = []
    lc.subscribe("leg_control_data", lambda _c, d: got.append(d))
    sim = SimRobot(lc, tiangou_spec, SimRobotConfig(backend="mujoco", record_every=50))
    sim.step(1000)  # 2 s holding the standing pose before any command
    while lc.handle_timeout(0) > 0:
        pass
    assert sim.worlds.backend == "mujoco" and sim.mode == "hold"
    assert not sim.fallen() and abs(sim.worlds.pos[0, 2] - 0.5) < 0.02
    assert np.abs(sim.worlds.tau).max() <= 57.5 + 1e-9 and len(got) == 1000
    sim.worlds.push_base(0, [0.0, 4000.0, 0.0], sim.worlds.pos[0])  # 4 kN for one step: it moves sideways
    sim.step(100)
    assert sim.worlds.lin_vel[0, 1] > 0.05 or sim.worlds.pos[0, 1] > 0.01


def test_bad_backend_names_the_field(cfg):
    from tiangou.config import load_config

    with pytest.raises(ConfigError, match="env.backend"):
        load_config(overrides=["env.backend=gazebo"])
    with pytest.raises(ConfigError, match="solref"):
        load_config(overrides=["env.mujoco.solref=[-0.02, 1.0]"])
    with pytest.raises(ConfigError, match=r"solref.*below 2 x sim_dt"):
        load_config(overrides=["env.mujoco.solref=[0.003, 1.0]"])


def _warp():
    try:
        import mujoco_warp  # noqa: F401
        import warp as wp
    except ImportError:
        return None
    wp.config.quiet = True
    wp.init()
    return wp


def test_mujoco_warp_without_what_it_needs_is_a_clear_error(trot, cfg, tiangou_spec):
    wp = _warp()
    if wp is not None and wp.is_cuda_available():
        pytest.skip("a CUDA device is present: the GPU backend can run here")
    c = cfg.model_copy(update={"backend": "mujoco_warp"})
    with pytest.raises(ConfigError, match="mujoco_warp") as err:
        ImitationBatch([trot], 2, c, tiangou_spec, seed=0)
    assert ("no CUDA device" in str(err.value)) if wp is not None else ("mujoco-warp" in str(err.value))


def test_mujoco_warp_matches_mujoco(trot, cfg, tiangou_spec):
    """The GPU backend's batch equals the CPU MuJoCo worlds (float32 against float64), per-world friction
    and mass included. On a machine without a GPU it runs on Warp's CPU device."""
    wp = _warp()
    if wp is None:
        pytest.skip("mujoco-warp is not installed (make setup EXTRAS=dev,warp): the GPU backend is not checked")
    device = "cuda" if wp.is_cuda_available() else "cpu"
    mc = cfg.mujoco.model_copy(update={"warp_device": device})
    runs = {}
    for b in ("mujoco", "mujoco_warp"):
        c = cfg.model_copy(update={"backend": b, "mujoco": mc, "rsi": False})
        batch = ImitationBatch([trot], 2, c, tiangou_spec, seed=0)
        batch.worlds.set_dynamics(1, 0.8, batch.worlds.base_mass0 + 20.0)
        assert batch.worlds.ground_friction(1) == pytest.approx(0.64, abs=1e-6)
        assert batch.worlds.simulated_base_mass(1) == pytest.approx(batch.worlds.base_mass0 + 20.0, abs=1e-4)
        states = []
        for _ in range(10):
            batch.step(np.full((2, 12), 0.3))
            states.append(batch.worlds.state.copy())
        runs[b] = (np.array(states), batch.worlds.foot_contact.copy(), batch.reward.copy())
        batch.set_reference_state(0, 0, 17)
        assert batch.compute_reward()[0][0] == pytest.approx(1.0, abs=1e-4)
        batch.close()
    (sm, cm, rm), (sw, cw, rw) = runs["mujoco"], runs["mujoco_warp"]
    assert np.abs(sm - sw).max() < 1e-3 and np.array_equal(cm, cw) and rm == pytest.approx(rw, abs=1e-3)
    assert not np.allclose(sm[-1, 0], sm[-1, 1])  # the two worlds differ (mass, friction): rows are not mixed up
