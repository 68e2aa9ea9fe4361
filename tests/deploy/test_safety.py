"""The agent's safety layer under hostile inputs: random, huge and NaN policy outputs, stale or missing state."""

from __future__ import annotations

import lcm
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.deploy.conftest import KEY
from tiangou.deploy.agent import RobotAgent
from tiangou.deploy.lcm_types import leg_control_data_lcmt, state_estimator_lcmt
from tiangou.deploy.push import Pusher, make_manifest
from tiangou.deploy.safety import SafetyLayer
from tiangou.deploy.wire import LEG_CONTROL, STATE_ESTIMATOR, drain

DT = 0.002  # the wire's 500 Hz

outputs = st.one_of(
    st.floats(-5, 5), st.floats(-1e9, 1e9), st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e300]))


class Feed:
    """An agent on memq:// with a pushed policy whose outputs the test chooses, and a state it publishes."""

    def __init__(self, cfg, spec, bundle, policy):
        self.lc = lcm.LCM("memq://")
        self.now = 0.0
        self.agent = RobotAgent(self.lc, cfg, KEY, spec, clock=lambda: self.now)
        data, layout = bundle
        pusher = Pusher(self.lc, 1000.0, 0.3, 1, pump=lambda _t: self.pump())
        assert pusher.push(make_manifest(data, KEY, "tiangou-policy", 1, "", layout, 8192), data).accepted
        pusher.close()
        self.agent.tick(self.now)
        self.agent.bundle.policy = policy
        self.sent = []  # (time, command, q, qd, last state arrival)
        self.agent.on_command = lambda cmd, t: self.sent.append(
            (t, cmd, self.agent.state.q.copy(), self.agent.state.dq.copy(), self.agent.state.last_arrival()))

    def pump(self):
        drain(self.lc)
        self.agent.poll(self.now)

    def publish_state(self, q, dq, quat=(1.0, 0.0, 0.0, 0.0)):
        leg = leg_control_data_lcmt()
        leg.q, leg.qd = list(q), list(dq)
        se = state_estimator_lcmt()
        se.quat = list(quat)
        se.p = [0.0, 0.0, 0.5]
        self.lc.publish(LEG_CONTROL, leg.encode())
        self.lc.publish(STATE_ESTIMATOR, se.encode())


@pytest.fixture(scope="module")
def fast_cfg():
    from tiangou.config import load_config

    return load_config(overrides=["deploy.agent.ramp_s=0.1"]).deploy


def _check_all(feed, safety: SafetyLayer, watchdog_limit=0.1):
    prev = None
    for t, cmd, q, qd, last in feed.sent:
        bad = safety.check(cmd, q, qd, prev)
        assert not bad, f"t={t:.3f} {cmd.mode}: {bad}"
        if last is not None and t - last > watchdog_limit:
            assert cmd.mode == "damping", f"t={t:.3f}: state {t - last:.3f} s old but the command is {cmd.mode}"
        prev = cmd.q_des if cmd.mode == "active" else None


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=st.lists(outputs, min_size=12, max_size=240), gaps=st.lists(st.integers(0, 120), min_size=1, max_size=4),
       seed=st.integers(0, 2**16))
def test_no_command_breaks_the_limits(fast_cfg, tiangou_spec, tiny_bundle, values, gaps, seed):
    rng = np.random.default_rng(seed)
    it = iter(range(10**9))

    def policy(_obs):
        k = next(it)
        return np.array([values[(k * 12 + j) % len(values)] for j in range(12)], dtype=float)

    feed = Feed(fast_cfg, tiangou_spec, tiny_bundle, policy)
    lo, hi = tiangou_spec.q_lower, tiangou_spec.q_upper
    q = np.clip(tiangou_spec.default_q, lo, hi)
    gap_at = sorted(rng.integers(50, 500, size=len(gaps)).tolist())
    silent_until = -1
    for step in range(600):  # 1.2 s of wire time
        feed.now = step * DT
        if gap_at and step == gap_at[0]:
            silent_until = step + gaps[len(gaps) - len(gap_at)]
            gap_at.pop(0)
        if step >= silent_until:
            q = np.clip(q + rng.normal(0, 0.01, 12), lo - 0.05, hi + 0.05)  # a little outside the limits too
            dq = rng.normal(0, 3.0, 12)
            if rng.random() < 0.01:
                dq[rng.integers(12)] = np.nan  # a corrupt reading
            feed.publish_state(q, dq)
        feed.pump()
    safety = feed.agent.safety
    _check_all(feed, safety)
    assert feed.sent, "the agent sent nothing"


def test_watchdog_damps_within_100_ms_and_recovers(fast_cfg, tiangou_spec, tiny_bundle):
    feed = Feed(fast_cfg, tiangou_spec, tiny_bundle, lambda _o: np.zeros(12))
    q = tiangou_spec.default_q
    for step in range(400):
        feed.now = step * DT
        if step < 200 or step >= 300:  # state stops for 200 ms
            feed.publish_state(q, np.zeros(12))
        feed.pump()
    _check_all(feed, feed.agent.safety)
    last_state = 199 * DT
    damping = [t for t, cmd, *_ in feed.sent if cmd.mode == "damping" and t > last_state]
    assert damping and damping[0] - last_state <= 0.1 + 1e-9, damping[:3]
    assert any(cmd.mode == "active" for t, cmd, *_ in feed.sent if t < last_state)
    assert feed.sent[-1][1].mode == "active", "the agent did not resume after the state came back"
    link = feed.agent.link.to_dict()  # what the agent's report says of the link
    assert link["max_state_gap_s"] == pytest.approx(0.2 + DT, abs=1e-6) and link["state_messages"] == 300, link
    assert [d["reason"][:12] for d in link["damping"]] == ["no state for"], link  # one trip, not one per tick


def test_a_late_turn_of_the_agents_loop_is_not_a_silent_robot(fast_cfg, tiangou_spec, tiny_bundle):
    """The loop was 300 ms late (a policy being loaded, a busy machine) while the robot kept publishing: the
    turn after handles everything queued and ticks on the newest state; a robot that stops still trips it."""
    feed = Feed(fast_cfg, tiangou_spec, tiny_bundle, lambda _o: np.zeros(12))
    q = tiangou_spec.default_q
    for step in range(200):
        feed.now = step * DT
        feed.publish_state(q, np.zeros(12))
        feed.pump()
    assert feed.sent[-1][1].mode == "active"
    feed.agent.wake(0)  # a turn of the loop at 199 DT; the next one comes 151 DT later
    for step in range(200, 350):  # queued on the socket, not yet handled
        feed.now = step * DT
        feed.publish_state(q + 0.001 * (step - 199), np.zeros(12))
    feed.now = 350 * DT
    cmd = feed.agent.wake(0)
    assert cmd is not None and cmd.mode == "active", (feed.agent.mode, feed.agent.reason)
    np.testing.assert_allclose(feed.agent.state.q, q + 0.15)  # the newest state, not the first one queued
    link = feed.agent.link.to_dict()  # the report tells the agent's own late turn from a silent robot
    assert link["max_loop_turn_s"] == pytest.approx(151 * DT) and link["max_state_gap_s"] <= link["max_loop_turn_s"]
    assert link["damping"] == [], link
    feed.now += fast_cfg.agent.watchdog_s + 2 * DT  # now the robot is silent
    assert feed.agent.wake(0).mode == "damping" and feed.agent.reason.startswith("no state for")


def test_nan_policy_output_damps_and_sane_output_is_active(fast_cfg, tiangou_spec, tiny_bundle):
    out = {"a": np.zeros(12)}
    feed = Feed(fast_cfg, tiangou_spec, tiny_bundle, lambda _o: out["a"])
    q = tiangou_spec.default_q
    for step in range(200):
        feed.now = step * DT
        if step == 150:
            out["a"] = np.full(12, np.nan)
        feed.publish_state(q, np.zeros(12))
        feed.pump()
    modes = [(round(t, 3), c.mode) for t, c, *_ in feed.sent]
    assert "active" in {m for t, m in modes if 0.12 < t < 0.3}
    assert {m for t, m in modes if t >= 0.3} == {"damping"}  # latched: no re-ramp into a broken policy
    assert "policy fault" in feed.agent.reason


def test_stop_switch_damps(fast_cfg, tiangou_spec, tiny_bundle):
    from tiangou.deploy.wire import RC_COMMAND, rc_message

    feed = Feed(fast_cfg, tiangou_spec, tiny_bundle, lambda _o: np.zeros(12))
    for step in range(150):
        feed.now = step * DT
        feed.publish_state(tiangou_spec.default_q, np.zeros(12))
        if step == 100:
            feed.lc.publish(RC_COMMAND, rc_message(stop=True).encode())
        feed.pump()
    assert feed.sent[-1][1].mode == "damping" and feed.agent.reason == "stop switch"


def test_safety_layer_windows():
    s = SafetyLayer(np.full(12, -1.0), np.full(12, 1.0), 300.0, 10.0, 57.5, 8.0, 0.02, 2.0)
    q, qd = np.zeros(12), np.zeros(12)
    cmd = s.command(np.full(12, 5.0), q, qd)
    assert cmd.mode == "active" and np.allclose(cmd.q_des, 57.5 / 300.0)  # torque bound is the tightest
    cmd2 = s.command(np.full(12, -5.0), q, qd)
    assert np.allclose(cmd2.q_des, 57.5 / 300.0 - 8.0 * 0.02)  # then the rate limit
    far = s.command(np.zeros(12), np.full(12, 1.5), qd)  # measured 0.5 rad past the limit: nothing is safe
    assert far.mode == "damping" and np.all(far.kp == 0) and np.all(far.q_des <= 1.0)


def test_env_can_train_under_the_agents_limits(tiangou_spec):
    """env.safety_clamp applies the agent's window (one function) to every PD target in training."""
    from tiangou.config import load_config
    from tiangou.learn.setup import reference_clips
    from tiangou.sim.batch import ImitationBatch

    cfg = load_config(overrides=["env.safety_clamp.enabled=true"]).env
    batch = ImitationBatch(reference_clips([], "tiangou"), 2, cfg, tiangou_spec, seed=0)
    rng = np.random.default_rng(0)
    try:
        for _ in range(10):
            q, prev = batch.worlds.q.copy(), batch.target.copy()
            batch.step(rng.choice([-4.0, 4.0], size=(2, 12)))
            assert np.all(np.abs(batch.target - q) <= 57.5 / 300.0 + 1e-9)
            assert np.all(np.abs(batch.target - prev) <= 30.0 * 0.02 + 1e-9)
    finally:
        batch.close()
