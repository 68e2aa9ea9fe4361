"""Log an exported policy as an MLflow model and register it (``tiangou-policy``) with an alias.

The ONNX file is the model (MLflow's onnx flavour, with a signature: float32 ``obs`` (B, obs_dim)
→ ``actions`` (B, num_actions)); the TorchScript file and the deploy bundle (policy, reference clips
and layout, :mod:`tiangou.deploy.bundle`) ride along as extra files. Deployment selects a policy by ``models:/tiangou-policy@<alias>``.
"""

from __future__ import annotations

from typing import Any

import mlflow
import numpy as np

from tasks.tracking import client, fluent_tracking, registry_write


def log_and_register(run_id: str, export: Any, name: str, alias: str, extra_files: list[str] | None = None,
                     tags: dict[str, str] | None = None) -> dict[str, Any]:
    """Log ``export`` (a :class:`tiangou.learn.export.ExportResult`) to run ``run_id``; register it.

    Returns ``{"model_uri", "registered_name", "version", "alias"}``.
    """
    import onnx
    from mlflow.models import infer_signature

    example = np.zeros((1, export.obs_dim), dtype=np.float32)
    signature = infer_signature(example, np.zeros((1, export.num_actions), dtype=np.float32))
    with fluent_tracking():
        # log_model needs an active run in this thread; resume the task's run by id (no nesting) and
        # leave its status to the task, which ends it by outcome
        with mlflow.start_run(run_id=run_id):
            info = mlflow.onnx.log_model(onnx.load(export.onnx), name="policy", signature=signature,
                                         input_example=example, save_as_external_data=False,
                                         extra_files=[export.torchscript, *(extra_files or [])])
        c = client()
        c.update_run(run_id, status="RUNNING")  # start_run's exit marked it FINISHED; the task decides
        version = mlflow.register_model(info.model_uri, name)
    registry_write("set_registered_model_alias", name, alias, version.version)
    registry_write("set_model_version_tag", name, version.version, "source_run", run_id)
    for k, v in (tags or {}).items():
        registry_write("set_model_version_tag", name, version.version, k, v)
    return {"model_uri": info.model_uri, "registered_name": name, "version": int(version.version),
            "alias": alias, "registered_uri": f"models:/{name}@{alias}"}
