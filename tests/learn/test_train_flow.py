"""The train flow: train → evaluate (untrained, trained) → export → registered model with an alias."""

from __future__ import annotations

import numpy as np
import onnxruntime as ort

from tasks.tracking import client
from tests.learn.conftest import TINY_PPO, TINY_TRAIN


def _overrides() -> list[str]:
    import json

    sets = [f"ppo.{k}={json.dumps(v)}" for k, v in TINY_PPO.items()]
    return sets + [f"train.{k}={json.dumps(v)}" for k, v in TINY_TRAIN.items()] + ["train.register_alias=smoke"]


def test_train_flow_exports_and_registers():
    from flows.train import train_flow

    seen = []
    summary = train_flow(None, _overrides(), progress=lambda s: seen.append(s.iteration))
    assert seen == [0, 1]
    assert summary["train"]["env_steps"] == 32
    assert "average_return" in summary["evaluation"] and "average_return" in summary["evaluation_untrained"]
    ex = summary["export"]
    assert ex["max_abs_diff_onnx"] <= 1e-5 and ex["registered_name"] == "tiangou-policy" and ex["alias"] == "smoke"

    c = client()
    version = c.get_model_version_by_alias("tiangou-policy", "smoke")
    assert int(version.version) == ex["version"]
    # the registered model is the exported ONNX policy: load it back through MLflow and run it
    import mlflow.onnx

    model = mlflow.onnx.load_model("models:/tiangou-policy@smoke")
    session = ort.InferenceSession(model.SerializeToString())
    obs = np.zeros((3, ex["obs_dim"]), dtype=np.float32)
    assert session.run(["actions"], {"obs": obs})[0].shape == (3, 12)

    parent = c.get_run(summary["parent_run_id"])
    assert parent.info.status == "FINISHED" and "return_ratio" in parent.data.metrics
    children = c.search_runs([parent.info.experiment_id], f"tags.mlflow.parentRunId = '{parent.info.run_id}'")
    assert sorted(r.data.tags["mlflow.runName"] for r in children) == [
        "evaluate:trained", "evaluate:untrained", "export", "train"]
    assert all(r.info.status == "FINISHED" for r in children)


def test_train_flow_on_mujoco_records_the_backend():
    """The same flow, unchanged, on the MuJoCo backend: the run says which simulator trained it."""
    from flows.train import train_flow

    summary = train_flow(None, _overrides()[:-1] + ["train.register_alias=smoke-mujoco", "env.backend=mujoco"])
    assert summary["train"]["env_steps"] == 32 and np.isfinite(summary["evaluation"]["average_return"])
    c = client()
    parent = c.get_run(summary["parent_run_id"])
    assert parent.data.params["env.backend"] == "mujoco"
    assert int(c.get_model_version_by_alias("tiangou-policy", "smoke-mujoco").version) == summary["export"]["version"]
