"""Evaluation fixtures: the committed command-following policy, an untrained one with the same clips, tiny settings."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import pytest

from tests.deploy.conftest import BUNDLE, register_bundle  # noqa: F401  (shared with the deploy tests)

#: a short evaluation: 2.5 s start, forward 2 s, backward 2.5 s, turn 2 s, stand 0.5 s; small mobility, robustness and
#: switches (one forward-to-backward switch)
#: the backward segment is 2.5 s: a policy at speed forward takes about 1.5 s to reverse (the committed one does)
TINY_EVALUATE = [
    "evaluate.sequence=[{name: forward, seconds: 2.0, vx: 0.9}, {name: backward, seconds: 2.5, vx: -0.8}, "
    "{name: turn, seconds: 2.0, yaw_rate: 1.0}, {name: stand, seconds: 0.5}]",
    "evaluate.start_s=2.5", "evaluate.settle_s=0.5",
    "evaluate.mobility.seconds=1.5", "evaluate.mobility.load_at_s=0.7", "evaluate.mobility.turn_seconds=1.0",
    "evaluate.robustness.seconds=1.0", "evaluate.robustness.push_at_s=0.3", "evaluate.robustness.push_newtons=[200]",
    "evaluate.robustness.friction=[0.5]", "evaluate.robustness.mass_scale=[1.1]",
    "evaluate.switches.pairs=[[forward, backward]]", "evaluate.switches.count=1", "evaluate.switches.first_s=2.0",
    "evaluate.switches.after_s=2.5", "evaluate.switches.settle_s=1.5",
    "evaluate.video.fps=5", "evaluate.video.width=160", "evaluate.video.height=96",
]


def untrained_like(bundle: bytes, hidden: tuple[int, int] = (32, 32)) -> bytes:
    """``bundle`` with its policy replaced by a freshly initialised actor (same clips and layout)."""
    import tempfile

    from tiangou.config import load_config
    from tiangou.deploy.bundle import bundle_info
    from tiangou.learn.checkpoint import build_actor
    from tiangou.learn.export import export_policy

    z = zipfile.ZipFile(io.BytesIO(bundle))
    layout = bundle_info(bundle)["layout"]
    cfg = load_config(overrides=[f"ppo.actor_hidden_dims={list(hidden)}", f"ppo.critic_hidden_dims={list(hidden)}"])
    with tempfile.TemporaryDirectory() as tmp:
        ex = export_policy(build_actor(cfg.ppo, layout["obs_dim"], 12), Path(tmp))
        swap = {"policy.pt": Path(ex.torchscript).read_bytes(), "policy.onnx": Path(ex.onnx).read_bytes()}
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as w:
            for info in z.infolist():
                w.writestr(info, swap.get(info.filename, z.read(info)))
    return buf.getvalue()


@pytest.fixture(scope="session")
def trained_bundle() -> bytes:
    return BUNDLE.read_bytes()


@pytest.fixture(scope="session")
def untrained_bundle(trained_bundle) -> bytes:
    return untrained_like(trained_bundle)


@pytest.fixture(scope="session")
def tiny_cfg():
    from tiangou.config import load_config

    return load_config(overrides=TINY_EVALUATE)
