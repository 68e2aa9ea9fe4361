"""``tiangou train``: help text, and --ppo-file turning a ppo YAML into overrides."""

from __future__ import annotations

from typer.testing import CliRunner

from flows.cli import app
from flows.commands.train import ppo_file_overrides
from tiangou.config import load_config
from tiangou.paths import conf_dir


def test_help_explains_the_command():
    out = CliRunner().invoke(app, ["train", "--help"])
    assert out.exit_code == 0
    for word in ("--clip", "--preset", "--set", "--ppo-file", "--resume", "tiangou-policy"):
        assert word in out.output


def test_ppo_file_loads_the_paper_optimum():
    cfg = load_config(overrides=ppo_file_overrides(conf_dir() / "ppo" / "paper_optimum.yaml") + ["ppo.lam=0.93"])
    assert cfg.ppo.actor_hidden_dims == [512, 256] and cfg.ppo.batch_size == 128 and cfg.ppo.clip_param == 0.1
    assert cfg.ppo.lam == 0.93  # --set after the file wins
