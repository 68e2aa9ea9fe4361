"""The rsl-rl LogWriter for MLflow: metrics per iteration (no leading "/"), config and checkpoints."""

from __future__ import annotations

import torch

from tasks.mlflow_writer import MlflowLogWriter
from tasks.tracking import client, tracked_run


def test_writer_logs_metrics_config_and_checkpoints(tmp_path):
    with tracked_run("tiangou-test-writer", "writer") as run:
        writer = MlflowLogWriter(str(tmp_path), run.run_id)
        writer.store_config({"robot": "tiangou"}, {"algorithm": {"learning_rate": 1e-5}})
        for it in range(3):
            writer.add_scalar("Loss/value", torch.tensor(1.0 / (it + 1)), it)
            writer.add_scalar("/Episode_Reward/pose", 0.1 * it, it)
            writer.add_scalar("Train/mean_reward/time", 5.0, 123)  # wall-time series: skipped
        ckpt = tmp_path / "model_3.pt"
        torch.save({"x": 1}, ckpt)
        writer.save_model(str(ckpt), 3)
        writer.stop()
    c = client()
    history = c.get_metric_history(run.run_id, "Loss/value")
    assert [(m.step, round(m.value, 4)) for m in history] == [(0, 1.0), (1, 0.5), (2, 0.3333)]
    assert [m.step for m in c.get_metric_history(run.run_id, "Episode_Reward/pose")] == [0, 1, 2]
    assert not c.get_metric_history(run.run_id, "Train/mean_reward/time")
    files = {f.path for f in c.list_artifacts(run.run_id, "checkpoints")}
    assert files == {"checkpoints/model_3.pt"}
    assert {f.path for f in c.list_artifacts(run.run_id, "rsl_rl")} == {"rsl_rl/train_cfg.yaml", "rsl_rl/env_cfg.yaml"}
