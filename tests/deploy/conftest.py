"""Deploy fixtures: a tiny (untrained) policy bundle, a key, agents over memq://."""

from __future__ import annotations

from pathlib import Path

import pytest

from tiangou.paths import data_dir

KEY = bytes(range(32))
#: the committed command-following policy (data/policies/command/README.md)
BUNDLE = data_dir() / "policies" / "command" / "deploy_bundle.zip"


def register_bundle(data: bytes, where: Path, experiment: str = "tiangou-test-evaluate") -> dict:
    """Register ``data`` as a new version of tiangou-policy (alias candidate), as `train` does."""
    import io
    import zipfile

    from tasks.policy_registry import log_and_register
    from tasks.tracking import tracked_run
    from tiangou.deploy.bundle import bundle_info
    from tiangou.learn.export import ExportResult

    where.mkdir(parents=True, exist_ok=True)
    z = zipfile.ZipFile(io.BytesIO(data))
    layout = bundle_info(data)["layout"]
    for name in ("policy.pt", "policy.onnx"):
        (where / name).write_bytes(z.read(name))
    (where / "deploy_bundle.zip").write_bytes(data)
    export = ExportResult(str(where / "policy.pt"), str(where / "policy.onnx"), layout["obs_dim"], 12, 0.0, 0.0, 0)
    with tracked_run(experiment, "export", tags={"stage": "export"}) as run:
        return log_and_register(run.run_id, export, "tiangou-policy", "candidate",
                                extra_files=[str(where / "deploy_bundle.zip")])


@pytest.fixture(scope="session")
def deploy_cfg():
    from tiangou.config import load_config

    return load_config().deploy


@pytest.fixture(scope="session")
def tiny_bundle(tmp_path_factory, tiangou_spec):
    """(bytes, layout) of a bundle with an untrained [32, 32] actor and the synthetic trot clip."""
    from tiangou.config import load_config
    from tiangou.deploy.bundle import build_bundle
    from tiangou.learn.checkpoint import build_actor
    from tiangou.learn.export import export_policy
    from tiangou.learn.setup import reference_clips
    from tiangou.sim.observations import policy_size

    cfg = load_config(overrides=["ppo.actor_hidden_dims=[32,32]", "ppo.critic_hidden_dims=[32,32]"])
    out = tmp_path_factory.mktemp("bundle")
    ex = export_policy(build_actor(cfg.ppo, policy_size(len(cfg.env.ref_horizon)), 12), out)
    b = build_bundle(out / "bundle.zip", ex.torchscript, reference_clips([], "tiangou"), cfg.env, tiangou_spec,
                     onnx=ex.onnx)
    return (out / "bundle.zip").read_bytes(), b["layout"]


@pytest.fixture
def memq_agent(deploy_cfg, tiangou_spec, tmp_path):
    """(lc, agent, pusher) on one memq:// instance; the pusher's pump runs the agent."""
    import lcm

    from tiangou.deploy.agent import RobotAgent
    from tiangou.deploy.push import Pusher
    from tiangou.deploy.wire import drain

    lc = lcm.LCM("memq://")
    t = {"now": 0.0}
    agent = RobotAgent(lc, deploy_cfg, KEY, tiangou_spec, clock=lambda: t["now"], state_dir=tmp_path / "agent")

    def pump(_timeout: float) -> None:
        drain(lc)
        agent.poll()

    pusher = Pusher(lc, chunks_per_ms=1000.0, ack_timeout_s=0.3, retries=2, pump=pump)
    yield lc, agent, pusher
    pusher.close()
    agent.close()
