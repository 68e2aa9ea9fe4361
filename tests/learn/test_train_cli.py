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


def test_resume_from_a_missing_checkpoint_is_a_clear_error(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    missing = tmp_path / "model_5208.pt"
    out = subprocess.run([str(Path(sys.executable).parent / "tiangou"), "train", "--resume", str(missing), "--no-export",
                          "--set", "train.num_envs=2", "--set", "train.total_env_steps=32"], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 2, out.stdout[-2000:] + out.stderr[-2000:]
    assert f"--resume {missing}: no such checkpoint file" in out.stderr.replace("\n", "")
    assert "Traceback" not in out.stdout + out.stderr
