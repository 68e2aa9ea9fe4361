"""The safety limits have one source, the robot's YAML, and a bundle carries the limits it was trained under:
the env's clamp, the agent, the simulated robot and the CLI read the same numbers, and the agent refuses a
policy trained under others. The policy layout is a checked model."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest
import yaml

from tests.deploy.conftest import BUNDLE, KEY
from tiangou.config import canonical_json, load_config
from tiangou.deploy.bundle import bundle_info, policy_layout_of, read_bundle
from tiangou.deploy.layout import PolicyLayout
from tiangou.deploy.push import make_manifest
from tiangou.errors import BundleLayoutError, RobotSpecError, SafetyLimitsMismatch
from tiangou.paths import conf_dir
from tiangou.robots import load_robot
from tiangou.robots.safety import SafetyLimits


def _with_layout(data: bytes, change) -> tuple[bytes, dict]:
    """The bundle ``data`` with its deploy.json layout replaced by ``change(layout)``."""
    zin, out = zipfile.ZipFile(io.BytesIO(data)), io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for item in zin.infolist():
            payload = zin.read(item)
            if item.filename == "deploy.json":
                info = json.loads(payload)
                info["layout"] = layout = change(dict(info["layout"]))
                payload = canonical_json(info).encode()
            z.writestr(item, payload)
    return out.getvalue(), layout


def _push(pusher, data, layout, version=1):
    return pusher.push(make_manifest(data, KEY, "tiangou-policy", version, "", layout, 4096), data)


@pytest.fixture
def robot_file(tmp_path, monkeypatch):
    """A copy of the Tiangou YAML with peak torques of 40 N·m and a target rate limit of 20 rad/s (its URDF
    is written under a tmp state folder)."""
    monkeypatch.setenv("TIANGOU_HOME", str(tmp_path / "home"))
    data = yaml.safe_load((conf_dir() / "robots" / "tiangou.yaml").read_text())
    data["name"] = "tiangou_weak"
    data["torque_limits"] = [40.0, 40.0, 40.0]
    data["safety"]["max_target_rate"] = 20.0
    path = tmp_path / "tiangou_weak.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_limits_live_in_the_robot_file(tiangou_spec, tmp_path):
    lim = tiangou_spec.safety
    assert lim.torque_limit == pytest.approx(float(tiangou_spec.torque_limits.max()))  # null: the peak torque
    assert lim.max_target_rate == tiangou_spec.model.safety.max_target_rate
    cfg = load_config()
    assert cfg.env.safety_clamp.limits(tiangou_spec) == lim == cfg.deploy.agent.limits(tiangou_spec)
    assert (cfg.env.kp, cfg.env.kd, cfg.env.torque_limit) == (None, None, None)  # the robot's
    go1 = load_robot("go1")  # declares none: a clear error where they are needed
    with pytest.raises(RobotSpecError, match=r"go1\.yaml: safety"):
        _ = go1.safety


def test_a_bundle_trained_under_another_torque_window_is_refused(memq_agent, tiny_bundle, tiangou_spec):
    _, agent, pusher = memq_agent
    data, layout = tiny_bundle
    assert layout["safety"] == tiangou_spec.safety.model_dump()  # what it was trained under
    env = load_config(overrides=["env.safety_clamp.torque_limit=40"]).env
    assert policy_layout_of(env, tiangou_spec).safety.torque_limit == 40.0  # the bundle records the env's window
    other, other_layout = _with_layout(data, lambda lay: {**lay, "safety": {**lay["safety"], "torque_limit": 40.0}})
    with pytest.raises(SafetyLimitsMismatch, match=r"bundle trained under torque limit 40 N·m, this agent enforces "
                                                   r"57\.5 N·m"):
        agent.check_limits(PolicyLayout.parse(other_layout))
    r = _push(pusher, other, other_layout)
    assert not r.accepted and "torque limit 40 N·m" in r.reason and "57.5 N·m" in r.reason, r.reason
    slow, slow_layout = _with_layout(data, lambda lay: {**lay, "safety": {**lay["safety"], "max_target_rate": 10.0}})
    r = _push(pusher, slow, slow_layout)
    assert not r.accepted and "target rate limit 10 rad/s, this agent enforces 30 rad/s" in r.reason, r.reason
    assert _push(pusher, data, layout).accepted  # the same limits: accepted


def test_bundles_from_before_the_limits_are_judged_by_their_torque_clamp(memq_agent, tiny_bundle):
    _, agent, pusher = memq_agent
    data, _ = tiny_bundle
    old = lambda torque: lambda lay: {k: v for k, v in lay.items() if k != "safety"} | {"torque_limit": torque}  # noqa: E731
    refused, refused_layout = _with_layout(data, old(40.0))
    r = _push(pusher, refused, refused_layout)
    assert not r.accepted and "torque limit 40 N·m" in r.reason and "predates" in r.reason, r.reason
    fine, fine_layout = _with_layout(data, old(57.5))
    assert _push(pusher, fine, fine_layout).accepted
    committed = BUNDLE.read_bytes()  # the committed policy records its window, the robot's: it loads and passes
    assert bundle_info(committed)["layout"]["safety"] == {"torque_limit": 57.5, "max_target_rate": 30.0}
    assert read_bundle(committed).layout.safety is not None
    assert agent.check_layout(bundle_info(committed)["layout"]) is None


def test_an_agent_override_is_its_own_window(deploy_cfg, tiangou_spec, tiny_bundle):
    import lcm

    from tiangou.deploy.agent import RobotAgent

    cfg = deploy_cfg.model_copy(update={"agent": deploy_cfg.agent.model_copy(update={"torque_limit": 45.0})})
    agent = RobotAgent(lcm.LCM("memq://"), cfg, KEY, tiangou_spec)
    try:
        assert agent.limits == tiangou_spec.safety.overridden(torque_limit=45.0) and agent.safety.torque_limit == 45.0
        assert "bundle trained under torque limit 57.5 N·m, this agent enforces 45 N·m" in agent.check_layout(tiny_bundle[1])
    finally:
        agent.close()


def test_env_agent_sim_robot_and_cli_follow_the_robot_file(robot_file, deploy_cfg, tmp_path):
    import lcm
    from typer.testing import CliRunner

    from flows.cli import app
    from tiangou.deploy.agent import RobotAgent
    from tiangou.deploy.sim_robot import SimRobot
    from tiangou.sim.batch import ImitationBatch
    from tiangou.sim.reference import synthetic_trot_clip

    spec = load_robot(robot_file)
    want = SafetyLimits(torque_limit=40.0, max_target_rate=20.0)
    assert spec.safety == want
    env = load_config(overrides=[f"env.robot={robot_file}", "env.safety_clamp.enabled=true"]).env
    batch = ImitationBatch([synthetic_trot_clip(spec, seconds=1.0)], 1, env, spec, seed=0)
    try:
        assert batch.safety == want and np.allclose(batch.worlds.torque_limit, 40.0)
        assert policy_layout_of(env, spec).safety == want
    finally:
        batch.close()
    lc = lcm.LCM("memq://")
    agent = RobotAgent(lc, deploy_cfg, KEY, spec)
    try:
        assert agent.limits == want
        assert (agent.safety.torque_limit, agent.safety.max_step) == (40.0, pytest.approx(20.0 * agent.dt))
    finally:
        agent.close()
    sim = SimRobot(lc, spec)
    try:
        assert np.allclose(sim.torque_limit, 40.0) and np.allclose(sim.worlds.torque_limit, 40.0)
    finally:
        sim.close()
    key = tmp_path / "deploy.key"
    key.write_text(KEY.hex())
    where = [f"deploy.agent.robot={robot_file}"]
    ran = CliRunner().invoke(app, ["robot-agent", "--seconds", "0.05", "--lcm-url", "memq://", "--key-file", str(key),
                                   "--state-dir", str(tmp_path / "agent"), *[a for s in where for a in ("--set", s)]])
    assert ran.exit_code == 0, ran.output
    assert "limits (tiangou_weak): torque 40 N·m, target rate 20 rad/s" in " ".join(ran.output.split())
    ran = CliRunner().invoke(app, ["sim-robot", "--seconds", "0.01", "--lcm-url", "memq://",
                                   *[a for s in where for a in ("--set", s)]])
    assert ran.exit_code == 0, ran.output
    assert "torque clamp 40 N·m" in " ".join(ran.output.split())


def test_policy_layout_round_trip_and_bad_fields(tiny_bundle):
    _, layout = tiny_bundle
    parsed = PolicyLayout.parse(layout)
    assert parsed.to_json() == layout and PolicyLayout.parse(parsed.to_json()) == parsed
    old = bundle_info(BUNDLE.read_bytes())["layout"]  # from before history and safety: read as meant
    assert PolicyLayout.parse(old).to_json() == {**old, "history": 1}
    for bad, what in ((lambda lay: {**lay, "kp": "stiff"}, r"malformed layout: kp: .*'stiff'"),
                      (lambda lay: {k: v for k, v in lay.items() if k != "joints"}, r"incomplete layout: joints"),
                      (lambda lay: {**lay, "action_mode": "delta"}, r"malformed layout: action_mode"),
                      (lambda lay: {**lay, "safety": {"torque_limit": -1, "max_target_rate": 30}},
                       r"malformed layout: safety\.torque_limit"),
                      (lambda lay: {**lay, "gains": 1}, r"gains: unknown field")):
        with pytest.raises(BundleLayoutError, match=what):
            PolicyLayout.parse(bad(dict(layout)))
    data, _ = tiny_bundle
    broken, _ = _with_layout(data, lambda lay: {**lay, "obs_dim": "many"})
    with pytest.raises(BundleLayoutError, match=r"push x: deploy\.json layout: malformed layout: obs_dim"):
        read_bundle(broken, where="push x")


def test_a_policy_trained_on_the_geared_knee_reading_runs_only_on_that_reading(deploy_cfg, tiangou_spec):
    import lcm

    from tiangou.deploy.agent import RobotAgent

    geared = load_robot("tiangou_calf15")
    env = load_config(overrides=["env.robot=tiangou_calf15"]).env
    layout = policy_layout_of(env, geared).model_dump()
    assert layout["safety"]["torque_limit"] == pytest.approx(86.25) and layout["robot"] == "tiangou"
    # the committed policy of that reading (data/policies/command_calf15) records its window
    committed = bundle_info((BUNDLE.parents[1] / "command_calf15" / "deploy_bundle.zip").read_bytes())["layout"]
    assert committed["safety"] == layout["safety"] and committed["robot"] == "tiangou"
    direct = RobotAgent(lcm.LCM("memq://"), deploy_cfg, KEY, tiangou_spec)
    try:
        for lay in (layout, committed):
            reason = direct.check_layout(lay)
            assert reason and "torque limit 86.25 N·m, this agent enforces 57.5 N·m" in reason, reason
    finally:
        direct.close()
    cfg = deploy_cfg.model_copy(update={"agent": deploy_cfg.agent.model_copy(update={"robot": "tiangou_calf15"})})
    agent = RobotAgent(lcm.LCM("memq://"), cfg, KEY, geared)
    try:
        assert agent.check_layout(layout) is None and agent.check_layout(committed) is None
    finally:
        agent.close()
