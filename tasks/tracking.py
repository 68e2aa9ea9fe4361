"""MLflow helpers: a parent run per flow run, nested child runs per stage, all by explicit id.

MLflow's active-run stack is thread-local and Prefect runs tasks in worker threads (or on Dask
workers), so nothing here relies on ``mlflow.start_run``'s implicit stack: every call goes through
an :class:`mlflow.MlflowClient` with an explicit run id, and a child run names its parent with the
``mlflow.parentRunId`` tag (which the MLflow UI nests under the parent).

A run that raises is ended FAILED, with the error in the ``error`` tag; a run only ends FINISHED
when its body completed, so nothing half-done reads as a success.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from mlflow import MlflowClient
from mlflow.entities import Metric, Param, RunTag

from tasks.settings import artifact_root

PREFECT_FLOW_RUN_TAG = "prefect.flow_run_id"


def tracking_uri() -> str:
    from tasks.settings import default_tracking_uri

    return os.environ.get("MLFLOW_TRACKING_URI", default_tracking_uri())


def client() -> MlflowClient:
    return MlflowClient(tracking_uri=tracking_uri())


def experiment_id(name: str) -> str:
    """Id of experiment ``name``, created on first use (local artifacts when the store is local)."""
    c = client()
    exp = c.get_experiment_by_name(name)
    if exp is not None:
        return exp.experiment_id
    uri = tracking_uri()
    location = None
    if uri.startswith(("sqlite:", "file:")) or "://" not in uri:
        location = (artifact_root() / name).as_uri()
    try:
        return c.create_experiment(name, artifact_location=location)
    except Exception:  # created concurrently by another flow: look it up again
        exp = c.get_experiment_by_name(name)
        if exp is None:
            raise
        return exp.experiment_id


def current_flow_run_id() -> str | None:
    """The Prefect flow-run id when called inside a flow, else None."""
    try:
        from prefect.runtime import flow_run

        fid = flow_run.id
        return str(fid) if fid else None
    except Exception:
        return None


def flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, str]:
    """Nested mapping -> {"a.b.c": "value"} (lists as JSON), for MLflow params."""
    out: dict[str, str] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "."))
        else:
            out[name] = json.dumps(value) if isinstance(value, list | tuple) else str(value)
    return out


class TrackedRun:
    """One MLflow run addressed by id (safe to use from any thread or process)."""

    def __init__(self, run_id: str):
        self.run_id = run_id
        self.client = client()

    def log_params(self, params: Mapping[str, Any]) -> None:
        flat = flatten(params)
        items = [Param(k[:250], v[:6000]) for k, v in flat.items()]
        for i in range(0, len(items), 100):
            self.client.log_batch(self.run_id, params=items[i:i + 100])

    def log_metrics(self, metrics: Mapping[str, float], step: int = 0) -> None:
        import time

        now = int(time.time() * 1000)
        items = [Metric(k.lstrip("/"), float(v), now, step) for k, v in metrics.items()]
        for i in range(0, len(items), 500):
            self.client.log_batch(self.run_id, metrics=items[i:i + 500])

    def set_tags(self, tags: Mapping[str, Any]) -> None:
        self.client.log_batch(self.run_id, tags=[RunTag(k, str(v)) for k, v in tags.items()])

    def log_artifact(self, path: str | Path, artifact_path: str | None = None) -> None:
        path = Path(path)
        if path.is_dir():
            self.client.log_artifacts(self.run_id, str(path), artifact_path)
        else:
            self.client.log_artifact(self.run_id, str(path), artifact_path)

    def log_dict(self, data: Any, name: str) -> None:
        """Log ``data`` as a JSON or YAML artifact named ``name`` (by its extension)."""
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / Path(name).name
            if name.endswith((".yaml", ".yml")):
                import yaml

                path.write_text(yaml.safe_dump(data, sort_keys=False))
            else:
                path.write_text(json.dumps(data, indent=2, default=str))
            parent = str(Path(name).parent)
            self.log_artifact(path, None if parent == "." else parent)

    def log_text(self, text: str, name: str) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / Path(name).name
            path.write_text(text)
            parent = str(Path(name).parent)
            self.log_artifact(path, None if parent == "." else parent)

    def end(self, status: str = "FINISHED") -> None:
        self.client.set_terminated(self.run_id, status)


@contextmanager
def tracked_run(experiment: str, run_name: str, config: Mapping[str, Any] | None = None,
                parent_run_id: str | None = None, tags: Mapping[str, Any] | None = None) -> Iterator[TrackedRun]:
    """Open a run (a child of ``parent_run_id`` if given), log the resolved config, end it by outcome."""
    all_tags: dict[str, Any] = {"mlflow.runName": run_name, **(tags or {})}
    fid = current_flow_run_id()
    if fid:
        all_tags[PREFECT_FLOW_RUN_TAG] = fid
    if parent_run_id:
        all_tags["mlflow.parentRunId"] = parent_run_id
    c = client()
    run = c.create_run(experiment_id(experiment), tags={k: str(v) for k, v in all_tags.items()}, run_name=run_name)
    tracked = TrackedRun(run.info.run_id)
    try:
        if config is not None:
            tracked.log_params(config)
            tracked.log_dict(dict(config), "config.yaml")
        yield tracked
    except BaseException as exc:
        try:
            tracked.set_tags({"error": f"{type(exc).__name__}: {exc}"[:5000]})
            tracked.end("KILLED" if isinstance(exc, KeyboardInterrupt) else "FAILED")
        finally:
            raise
    tracked.end("FINISHED")


def flow_experiment(flow: str, prefix: str = "tiangou") -> str:
    """Experiment name of a flow kind: one experiment per flow kind."""
    return f"{prefix}-{flow}"
