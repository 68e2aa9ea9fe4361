"""The gymnasium env: checker, seeding, variants, Eq. 13 at the reference, termination, payload, PD clamp.

The tests that pin the physics-facing behaviour run on every CPU backend (``backend`` fixture):
the same task code must hold on PyBullet and on MuJoCo.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tiangou.sim  # noqa: F401  (registers the gymnasium ids)
from tiangou.sim.batch import ImitationBatch
from tiangou.sim.env import TiangouImitationEnv
from tiangou.sim.registration import VARIANTS


def rollout(env, seed, steps=15):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(0)
    trace = [obs]
    for _ in range(steps):
        obs, reward, term, trunc, _ = env.step(rng.uniform(-0.5, 0.5, 12).astype(np.float32))
        trace.append(np.append(obs, reward))
        if term or trunc:
            break
    return trace


def test_env_checker_passes(trot, cfg, tiangou_spec, backend):
    env = TiangouImitationEnv([trot], cfg.model_copy(update={"backend": backend}), tiangou_spec, seed=0)
    with pytest.warns(UserWarning):  # only the checker's advice about unbounded/unnormalised boxes
        check_env(env, skip_render_check=True)
    env.close()


def test_same_seed_same_trajectory_other_seed_differs(trot, turn, cfg, tiangou_spec, backend):
    env = TiangouImitationEnv([trot, turn], cfg.model_copy(update={"backend": backend}), tiangou_spec)
    a, b, c = rollout(env, 7), rollout(env, 7), rollout(env, 8)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])
    env.close()


@pytest.mark.parametrize("env_id", sorted(VARIANTS))
def test_registered_variant_resets_and_steps(env_id, backend):
    env = gym.make(env_id, overrides=["env.episode_seconds=0.2", f"env.backend={backend}"], seed=1)
    obs, info = env.reset(seed=1)
    assert obs.shape == env.observation_space.shape == (77,) and obs.dtype == np.float32
    assert info["critic"].shape == (85,)
    ended = False
    for _ in range(12):
        obs, reward, term, trunc, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.isfinite(reward) and 0.0 <= reward <= 1.0
        assert {"reward_pose", "reward_velocity", "reward_root_pose", "reward_root_velocity"} <= set(info)
        if term or trunc:
            ended = True
            obs, info = env.reset()
    assert ended  # the 0.2 s limit (10 steps) was reached at the latest
    if env_id.endswith("Payload-v0"):
        b = env.unwrapped.batch
        assert b.worlds.base_mass[0] == pytest.approx(b.worlds.base_mass0 + 20.0)
        assert b.worlds.simulated_base_mass(0) == pytest.approx(b.worlds.base_mass0 + 20.0)
    assert env.unwrapped.batch.worlds.backend == backend
    env.close()


def test_reward_is_one_at_the_reference_and_lower_off_it(trot, cfg, tiangou_spec, backend):
    batch = ImitationBatch([trot], 1, cfg.model_copy(update={"backend": backend}), tiangou_spec, seed=0)
    for frame in (0, 17, 60):
        batch.set_reference_state(0, 0, frame)
        reward, terms = batch.compute_reward()
        assert reward[0] == pytest.approx(1.0, abs=1e-6) and np.allclose(terms[:, :4], 1.0, atol=1e-6)
    w, t = batch.worlds, batch.table
    w.set_base_state(0, t.root_pos[60] + [0.1, 0, 0], t.root_quat[60], t.lin_vel[60], t.ang_vel[60])
    reward, terms = batch.compute_reward()
    assert terms[0, 2] < 0.99 and np.allclose(terms[0, [0, 1, 3]], 1.0, atol=1e-6)
    # size normalisation: the same 0.1 m error costs (0.3762 / 1.1)² as much as without it
    err_norm = -np.log(terms[0, 2])
    batch.cfg = cfg.model_copy(update={"reward": cfg.reward.model_copy(update={"normalize_size": False})})
    from tiangou.sim.reward import size_scale

    assert size_scale(batch.cfg.reward, 1.1) == 1.0
    assert err_norm == pytest.approx(20 * 0.01 * (0.3762 / 1.1) ** 2, rel=1e-3)
    batch.close()


def _step_after(batch, move, reason, steps=6):
    """Reset, ``move`` the robot, then step until termination ``reason`` fires (at most ``steps`` control
    steps: a trunk dropped onto the plane may bounce off it for a step before it rests there)."""
    batch.reset()
    move(batch.worlds)
    for _ in range(steps):
        term, trunc = batch.step(np.zeros((1, 12)))
        if batch.reasons[0, reason]:
            break
    return term, trunc


def test_termination_conditions_fire(trot, cfg, tiangou_spec, backend):
    batch = ImitationBatch([trot], 1, cfg.model_copy(update={"backend": backend}), tiangou_spec, seed=0)
    term, trunc = batch.step(np.zeros((1, 12)))
    assert not term[0] and not trunc[0] and not batch.reasons.any()

    def far(w):  # 1 m to the side of the reference
        p, o = w.pos[0], w.quat[0]
        w.set_base_state(0, [p[0], p[1] + 1.0, p[2]], o)

    def rolled(w):  # on its side, high enough not to touch
        w.set_base_state(0, [w.pos[0, 0], w.pos[0, 1], 1.0], [np.sin(0.75), 0, 0, np.cos(0.75)])

    def on_its_back(w):  # upside down, the trunk resting on the plane, legs in the air
        w.set_base_state(0, [w.pos[0, 0], w.pos[0, 1], 0.124], [1.0, 0.0, 0.0, 0.0])

    for move, reason in ((far, 0), (rolled, 1), (on_its_back, 2)):
        term, _ = _step_after(batch, move, reason)
        assert term[0] and batch.reasons[0, reason], (move.__name__, batch.reasons)
    batch.close()


def test_clip_end_and_time_limit_truncate(trot, cfg, tiangou_spec):
    short = cfg.model_copy(update={"rsi": False, "episode_seconds": 0.1})
    batch = ImitationBatch([trot], 1, short, tiangou_spec, seed=0)
    batch.reset()
    flags = [batch.step(np.zeros((1, 12))) for _ in range(5)]
    assert [bool(tr[0]) for _, tr in flags] == [False] * 4 + [True]
    batch.close()


def test_payload_changes_the_base_mass_and_the_gravity_offset(trot, cfg, tiangou_spec, backend):
    cfg = cfg.model_copy(update={"backend": backend})
    light = ImitationBatch([trot], 1, cfg, tiangou_spec, seed=0)
    heavy = ImitationBatch([trot], 1, cfg.model_copy(update={"payload_kg": 40.0}), tiangou_spec, seed=0)
    light.reset()
    heavy.reset()
    w = heavy.worlds
    assert w.simulated_base_mass(0) == pytest.approx(light.worlds.base_mass0 + 40.0)
    assert light.worlds.simulated_base_mass(0) == pytest.approx(light.worlds.base_mass0)
    assert w.total_mass(0) == pytest.approx(light.worlds.total_mass(0) + 40.0)
    assert np.abs(heavy.offset).sum() == pytest.approx(np.abs(light.offset).sum() * w.total_mass(0) / light.worlds.total_mass(0))
    light.close()
    heavy.close()


def test_pd_torques_never_exceed_the_clamp(trot, cfg, tiangou_spec, backend):
    batch = ImitationBatch([trot], 2, cfg.model_copy(update={"backend": backend}), tiangou_spec, seed=0)
    batch.reset()
    rng = np.random.default_rng(1)
    peak = 0.0
    for _ in range(10):
        # bang-bang actions far beyond the joint range ask for huge torques
        batch.step(rng.choice([-4.0, 4.0], size=(2, 12)))
        peak = max(peak, float(np.abs(batch.worlds.tau).max()))
        assert np.all(np.abs(batch.worlds.tau) <= 57.5 + 1e-9)
    assert peak == pytest.approx(57.5)  # the clamp was reached, so the check above had teeth
    batch.close()


def test_domain_randomisation_draws_friction_mass_and_latency(trot, cfg, tiangou_spec, backend):
    dr = cfg.randomization.model_copy(update={"enabled": True, "latency": (0.004, 0.01)})
    batch = ImitationBatch([trot], 3, cfg.model_copy(update={"randomization": dr, "backend": backend}), tiangou_spec, seed=0)
    batch.reset()
    w = batch.worlds
    frictions = w.friction
    assert len(set(np.round(frictions, 6))) == 3 and all(0.5 <= f <= 1.25 for f in frictions)
    # what the simulator itself has: Bullet's product of ground and foot friction, so friction² on both backends
    assert [w.ground_friction(i) for i in range(3)] == pytest.approx(np.square(frictions))
    assert [w.simulated_base_mass(i) for i in range(3)] == pytest.approx(w.base_mass)
    assert np.all((w.base_mass >= 0.9 * w.base_mass0) & (w.base_mass <= 1.1 * w.base_mass0))
    assert np.all((batch.latency >= 2) & (batch.latency <= 5))
    batch.step(np.zeros((3, 12)))
    assert np.all(np.isfinite(batch.obs))
    batch.close()


def test_observation_layout_matches_the_state_and_reference(trot, cfg, tiangou_spec, backend):
    batch = ImitationBatch([trot], 1, cfg.model_copy(update={"backend": backend}), tiangou_spec, seed=0)
    batch.set_reference_state(0, 0, 20)
    batch.worlds.read_state()
    batch._observe(batch.row)
    o, t, w = batch.obs[0].astype(float), batch.table, batch.worlds
    assert np.allclose(o[:12], t.q[20], atol=1e-5) and np.allclose(o[12:24], 0.1 * t.dq[20], atol=1e-5)
    assert np.allclose(o[24:27], [0, 0, -1], atol=1e-5)  # upright: gravity straight down the base z
    assert np.allclose(o[44:47], [0.5, 0.0, 0.0], atol=1e-5)  # command = the trot's root velocity
    assert np.allclose(o[47:59], t.q[21], atol=1e-5) and np.allclose(o[59:71], t.q[22], atol=1e-5)
    assert np.allclose(o[71:74], t.root_pos[21] - t.root_pos[20], atol=1e-5)  # one step ahead, base frame
    assert np.allclose(o[77:80], [0.5, 0.0, 0.0], atol=1e-4)  # critic: base linear velocity
    assert o[84] == pytest.approx(w.pos[0, 2], abs=1e-6)
    batch.close()
