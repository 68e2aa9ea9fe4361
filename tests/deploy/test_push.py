"""The policy push: accepted, resent when lost, and every rejection with its reason while the last good policy runs."""

from __future__ import annotations

import pytest

from tests.deploy.conftest import KEY
from tiangou.deploy.push import make_manifest


def _push(pusher, data, layout, version=1, key=KEY, rollback=False, drop=None, chunk_size=4096, **changes):
    m = make_manifest(data, key, "tiangou-policy", version, "candidate", layout, chunk_size, rollback)
    for k, v in changes.items():
        setattr(m, k, v)
    return pusher.push(m, data, drop=drop)


def test_push_is_accepted_and_swapped_in(memq_agent, tiny_bundle):
    _, agent, pusher = memq_agent
    data, layout = tiny_bundle
    r = _push(pusher, data, layout)
    assert r.accepted and r.status == "accepted" and r.reason == ""
    assert r.running_policy_id == "tiangou-policy/1" and r.attempts == 1 and r.resent_chunks == 0
    agent.tick(0.0)  # the swap happens between ticks
    assert agent.bundle is not None and agent.manifest.version == 1
    assert (agent.state_dir / "current.zip").read_bytes() == data


def test_lost_chunks_are_resent(memq_agent, tiny_bundle):
    _, _, pusher = memq_agent
    data, layout = tiny_bundle
    r = _push(pusher, data, layout, drop=lambda attempt, i: attempt == 0 and i % 3 == 0)
    assert r.accepted and r.attempts == 2 and r.resent_chunks == len(range(0, -(-len(data) // 4096), 3))


@pytest.mark.parametrize("case", ["corrupted chunk", "truncated push", "wrong signature", "older version",
                                  "layout mismatch", "not a bundle"])
def test_rejections_name_the_reason_and_keep_the_last_good_policy(memq_agent, tiny_bundle, case):
    _, agent, pusher = memq_agent
    data, layout = tiny_bundle
    assert _push(pusher, data, layout, version=3).accepted
    agent.tick(0.0)
    good = agent.bundle
    expected = {
        "corrupted chunk": "sha256 mismatch", "truncated push": "truncated push", "wrong signature": "signature",
        "older version": "older than the running tiangou-policy/3", "layout mismatch": "layout does not match",
        "not a bundle": "not a zip"}[case]
    if case == "corrupted chunk":
        bad = bytearray(data)
        bad[len(bad) // 2] ^= 0xFF
        m = make_manifest(data, KEY, "tiangou-policy", 4, "", layout, 4096)
        r = pusher.push(m, bytes(bad))
    elif case == "truncated push":
        r = _push(pusher, data, layout, version=4, drop=lambda attempt, i: i >= 2)
    elif case == "wrong signature":
        r = _push(pusher, data, layout, version=4, key=bytes(32))
    elif case == "older version":
        r = _push(pusher, data, layout, version=2)
    elif case == "layout mismatch":
        r = _push(pusher, data, {**layout, "joints": list(reversed(layout["joints"]))}, version=4)
    else:
        junk = b"x" * 10000
        r = _push(pusher, junk, layout, version=4)
    assert not r.accepted and r.status == "rejected"
    assert expected in r.reason, r.reason
    assert r.running_policy_id == "tiangou-policy/3"
    agent.tick(0.0)
    assert agent.bundle is good and agent.manifest.version == 3


def test_rollback_must_be_asked_for(memq_agent, tiny_bundle):
    _, agent, pusher = memq_agent
    data, layout = tiny_bundle
    assert _push(pusher, data, layout, version=5).accepted
    assert _push(pusher, data, layout, version=4, rollback=True).accepted
    agent.tick(0.0)
    assert agent.manifest.version == 4


def test_layout_checks_name_what_differs(memq_agent, tiny_bundle):
    _, agent, _ = memq_agent
    _, layout = tiny_bundle
    assert agent.check_layout(layout) is None
    assert "robot 'go1'" in agent.check_layout({**layout, "robot": "go1"})
    assert "observation layout" in agent.check_layout({**layout, "obs_dim": layout["obs_dim"] + 1})
    assert "control_dt" in agent.check_layout({**layout, "control_dt": 0.01})
    assert "incomplete layout" in agent.check_layout({"robot": "tiangou"})
    assert "observation history 0" in agent.check_layout({**layout, "history": 0})
    assert agent.check_layout({k: v for k, v in layout.items() if k != "history"}) is None  # bundles before it: 1


def test_agent_restores_the_last_good_policy(memq_agent, tiny_bundle, deploy_cfg, tiangou_spec):
    import lcm

    from tiangou.deploy.agent import RobotAgent

    _, agent, pusher = memq_agent
    data, layout = tiny_bundle
    assert _push(pusher, data, layout, version=7).accepted
    again = RobotAgent(lcm.LCM("memq://"), deploy_cfg, KEY, tiangou_spec, state_dir=agent.state_dir)
    assert again.manifest is not None and again.manifest.version == 7
    other = RobotAgent(lcm.LCM("memq://"), deploy_cfg, bytes(32), tiangou_spec, state_dir=agent.state_dir)
    assert other.manifest is None and "does not verify" in other.reason


def test_no_key_refuses_with_how_to_make_one(monkeypatch, tmp_path):
    from tiangou.deploy.signing import load_key, write_key
    from tiangou.errors import DeployError

    monkeypatch.delenv("TIANGOU_DEPLOY_KEY", raising=False)
    with pytest.raises(DeployError, match="tiangou keygen"):
        load_key()
    with pytest.raises(DeployError, match="does not exist"):
        load_key(key_file=tmp_path / "none.key")
    path = write_key(tmp_path / "k.key")
    assert oct(path.stat().st_mode & 0o777) == "0o600" and len(load_key(key_file=path)) == 32
    with pytest.raises(DeployError, match="refusing to overwrite"):
        write_key(path)
    monkeypatch.setenv("TIANGOU_DEPLOY_KEY", "not hex")
    with pytest.raises(DeployError, match="must be hex"):
        load_key()


def test_onnx_runtime_gives_the_torchscript_actions(tiny_bundle, tiangou_spec):
    import numpy as np

    from tiangou.deploy.bundle import read_bundle

    data, layout = tiny_bundle
    ts, ox = read_bundle(data, "torchscript"), read_bundle(data, "onnx")
    obs = np.random.default_rng(0).normal(size=layout["obs_dim"])
    assert np.allclose(ts.policy(obs), ox.policy(obs), atol=1e-5)
