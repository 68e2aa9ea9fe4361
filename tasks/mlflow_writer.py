"""An rsl-rl ``LogWriter`` that sends training metrics, the config and checkpoints to MLflow.

rsl-rl builds its writer from ``train_cfg["logger"] = {"class_name": "tasks.mlflow_writer:MlflowLogWriter",
"run_id": ...}``; everything goes to that run by id through :class:`tasks.tracking.TrackedRun`, so it is
safe from Prefect's worker threads. Scalars are buffered and sent once per iteration (one
``log_batch`` instead of ~15 requests), tags lose rsl-rl's leading "/" (MLflow rejects it).
"""

from __future__ import annotations

import os
import time
from typing import Any

from mlflow.entities import Metric
from rsl_rl.utils.log_writer import LogWriter

from tasks.tracking import TrackedRun


class MlflowLogWriter(LogWriter):
    """Metrics each iteration, the train config once, checkpoints as artifacts under ``checkpoints/``."""

    def __init__(self, log_dir: str, run_id: str, upload_checkpoints: bool = True):
        self.log_dir = log_dir
        self.run = TrackedRun(run_id)
        self.upload_checkpoints = upload_checkpoints
        self._pending: list[Metric] = []
        self._step: int | None = None

    def add_scalar(self, tag: str, scalar_value: float, global_step: int) -> None:
        # rsl-rl also logs "<name>/time" against wall seconds; the per-iteration series suffice
        if tag.endswith("/time"):
            return
        step = int(global_step)
        if self._step is not None and step != self._step:
            self.flush()
        self._step = step
        value = float(scalar_value.item() if hasattr(scalar_value, "item") else scalar_value)
        self._pending.append(Metric(tag.lstrip("/"), value, int(time.time() * 1000), step))

    def flush(self) -> None:
        """Send the buffered scalars (called when the iteration changes, on checkpoints and at stop)."""
        for i in range(0, len(self._pending), 500):
            self.run.client.log_batch(self.run.run_id, metrics=self._pending[i:i + 500])
        self._pending = []

    def store_config(self, env_cfg: Any, train_cfg: dict) -> None:
        self.run.log_dict(train_cfg, "rsl_rl/train_cfg.yaml")
        if isinstance(env_cfg, dict):
            self.run.log_dict(env_cfg, "rsl_rl/env_cfg.yaml")
        elif hasattr(env_cfg, "model_dump"):
            self.run.log_dict(env_cfg.model_dump(mode="json"), "rsl_rl/env_cfg.yaml")

    def save_model(self, model_path: str, it: int) -> None:
        self.flush()
        if self.upload_checkpoints:
            self.run.log_artifact(model_path, "checkpoints")

    def save_file(self, path: str) -> None:
        self.run.log_artifact(path, os.path.basename(os.path.dirname(path)) or None)

    def stop(self) -> None:
        self.flush()
