"""MLflow helpers: a parent run per flow run, nested child runs per stage, all by explicit id.

MLflow's active-run stack is thread-local and Prefect runs tasks in worker threads (or on Dask
workers), so nothing here relies on ``mlflow.start_run``'s implicit stack: every call goes through
an :class:`mlflow.MlflowClient` with an explicit run id, and a child run names its parent with the
``mlflow.parentRunId`` tag (which the MLflow UI nests under the parent).

Runs nest three deep at most: a flow's parent run → one run per stage (:func:`stage_run`) → the
stage's cells (one run per ablation cell, sweep point, BO trial...). Every experiment the platform
creates or writes to is marked as a model-training experiment (:data:`EXPERIMENT_KIND`), and links
into the UI (:func:`ui_link`) open its runs table in the UI's Model-training view, not its GenAI
trace onboarding page; a parent run's summary table is its description
(:meth:`TrackedRun.set_description`, Markdown).

A run that raises is ended FAILED, with the error in the ``error`` tag; a run only ends FINISHED
when its body completed, so nothing half-done reads as a success.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from mlflow import MlflowClient
from mlflow.entities import Metric, Param, RunTag

from tasks.settings import artifact_root
from tiangou.config import plain_data

PREFECT_FLOW_RUN_TAG = "prefect.flow_run_id"
PARENT_RUN_TAG = "mlflow.parentRunId"
#: a run's description in the MLflow UI (Markdown)
NOTE_TAG = "mlflow.note.content"
NOTE_LIMIT = 8000
#: MLflow 3's experiment kind: ``custom_model_development`` is a model-training experiment, whose page is
#: its runs table (``genai_development``: the GenAI pages, "Send your first trace" while it has no traces)
EXPERIMENT_KIND_TAG = "mlflow.experimentKind"
EXPERIMENT_KIND = "custom_model_development"
#: kinds the UI writes itself when it guesses (replaced by ours; a kind a user chose is left alone)
INFERRED_KINDS = ("genai_development_inferred", "custom_model_development_inferred", "no_inferred_type")
#: MLflow 3.18's UI takes every experiment's kind from its "GenAI | Model training" switch (kept per browser in
#: localStorage ``mlflow.workflowType_v1``, GenAI until changed) rather than from the tag; this query in a link
#: selects "Model training" for the page it opens
UI_QUERY = "workflowType=machine_learning"


def tracking_uri() -> str:
    from tasks.settings import default_tracking_uri

    return os.environ.get("MLFLOW_TRACKING_URI", default_tracking_uri())


@contextmanager
def fluent_tracking() -> Iterator[str]:
    """MLflow's fluent API (``mlflow.start_run``, ``mlflow.register_model``, ``log_model``) pointed at
    :func:`tracking_uri` for this block only; yields the URI.

    ``mlflow.set_tracking_uri`` sets a process-wide global (and the ``MLFLOW_TRACKING_URI`` variable) that
    outlives its caller: a stage run in-process under one store would leave every later fluent call and
    ``MlflowClient()`` of the process on it. The global and the variable are put back as they were.
    """
    import mlflow

    uri = tracking_uri()
    before, env_before = fluent_uri(), os.environ.get("MLFLOW_TRACKING_URI")
    mlflow.set_tracking_uri(uri)
    try:
        yield uri
    finally:
        restore_fluent_uri(before, env_before)


def fluent_uri() -> str | None:
    """MLflow's process-wide tracking URI as ``mlflow.set_tracking_uri`` left it (None: never set)."""
    from mlflow.tracking._tracking_service import utils as _mlflow_uri

    return getattr(_mlflow_uri, "_tracking_uri", None)


def restore_fluent_uri(uri: str | None, env: str | None) -> None:
    """Put MLflow's process-wide URI back to ``uri`` and ``MLFLOW_TRACKING_URI`` to ``env`` (None: left unset)."""
    import mlflow

    mlflow.set_tracking_uri(uri)  # type: ignore[arg-type]  # None (typed str | Path) clears it and the variable
    if env is not None:
        os.environ["MLFLOW_TRACKING_URI"] = env


def client() -> MlflowClient:
    from tasks.timings import timed_client

    return timed_client(MlflowClient(tracking_uri=tracking_uri()))


def registry_write(method: str, *args: Any, attempts: int = 4, c: MlflowClient | None = None) -> Any:
    """``client().<method>(*args)`` for an idempotent registry write (a model-version tag, an alias),
    retried when it fails on the server.

    Two flows tagging the same model version at once race on the server's insert-or-update: the loser gets
    a unique-constraint error, though rerunning the same write then succeeds as an update. The value
    written is the caller's either way, so the write is repeated (up to ``attempts`` times, short backoff);
    the last error is raised.
    """
    import time

    from mlflow.exceptions import MlflowException

    c = c or client()
    for i in range(attempts):
        try:
            return getattr(c, method)(*args)
        except MlflowException:
            if i == attempts - 1:
                raise
            time.sleep(0.2 * (i + 1))
    return None


def experiment_id(name: str) -> str:
    """Id of experiment ``name``, created on first use (local artifacts when the store is local).

    The experiment is marked as a model-training experiment (:func:`mark_experiment`), also when it
    already existed without the mark (a store written before the mark existed).
    """
    c = client()
    exp = c.get_experiment_by_name(name)
    if exp is None:
        uri = tracking_uri()
        location = None
        if uri.startswith(("sqlite:", "file:")) or "://" not in uri:
            location = (artifact_root() / name).as_uri()
        try:
            return c.create_experiment(name, artifact_location=location, tags={EXPERIMENT_KIND_TAG: EXPERIMENT_KIND})
        except Exception:  # created concurrently by another flow: look it up again
            exp = c.get_experiment_by_name(name)
            if exp is None:
                raise
    mark_experiment(exp, c)
    return exp.experiment_id


def mark_experiment(exp: Any, c: MlflowClient | None = None) -> bool:
    """Tag experiment ``exp`` with :data:`EXPERIMENT_KIND` unless a kind was chosen for it; whether it tagged."""
    if exp.tags.get(EXPERIMENT_KIND_TAG) not in (None, *INFERRED_KINDS):
        return False
    (c or client()).set_experiment_tag(exp.experiment_id, EXPERIMENT_KIND_TAG, EXPERIMENT_KIND)
    return True


def mark_experiments(prefix: str = "tiangou-") -> list[str]:
    """Mark every active experiment whose name starts with ``prefix`` (e.g. before serving the UI); their names."""
    c = client()
    marked = []
    for exp in c.search_experiments(filter_string=f"name LIKE '{prefix}%'", max_results=1000):
        if mark_experiment(exp, c):
            marked.append(exp.name)
    return marked


def ui_base() -> str | None:
    """The UI of the tracking server when the store is one (``http…``), else None (``tiangou ui`` serves it)."""
    uri = tracking_uri()
    return uri.rstrip("/") if uri.startswith(("http://", "https://")) else None


def ui_link(experiment_id: str, run_id: str | None = None, base: str | None = None,
            tab: str | None = None) -> str:
    """A link into the MLflow UI: an experiment's runs table, or a run's page (``tab``: e.g. ``artifacts``).

    ``base``: the UI's address; by default the tracking server's, or ``tiangou ui``'s 127.0.0.1:5000."""
    base = base or ui_base() or "http://127.0.0.1:5000"
    path = f"{base.rstrip('/')}/#/experiments/{experiment_id}/runs"
    if run_id:
        path += f"/{run_id}" + (f"/{tab}" if tab else "")
    return f"{path}?{UI_QUERY}"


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

    def set_description(self, markdown: str) -> None:
        """The run's description in the MLflow UI (the ``mlflow.note.content`` tag), in Markdown.

        Cut at MLflow's tag limit (8000 characters) on a line boundary, saying so.
        """
        if len(markdown) > NOTE_LIMIT:
            cut = markdown.rfind("\n", 0, NOTE_LIMIT - 100)
            markdown = markdown[:cut if cut > 0 else NOTE_LIMIT - 100] + "\n\n*(cut: the full table is an artifact)*"
        self.client.set_tag(self.run_id, NOTE_TAG, markdown)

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
        all_tags[PARENT_RUN_TAG] = parent_run_id
    c = client()
    run = c.create_run(experiment_id(experiment), tags={k: str(v) for k, v in all_tags.items()}, run_name=run_name)
    tracked = TrackedRun(run.info.run_id)
    try:
        if config is not None:
            plain = plain_data(config)
            tracked.log_params(plain)
            tracked.log_dict(plain, "config.yaml")
        yield tracked
    except BaseException as exc:
        try:
            tracked.set_tags({"error": f"{type(exc).__name__}: {exc}"[:5000]})
            tracked.end("KILLED" if isinstance(exc, KeyboardInterrupt) else "FAILED")
        finally:
            raise
    tracked.end("FINISHED")


@contextmanager
def stage_run(experiment: str, stage: str, parent_run_id: str, tags: Mapping[str, Any] | None = None,
              run_name: str | None = None) -> Iterator[TrackedRun]:
    """A stage's run under a flow's parent run: the parent to pass to the stage's cells (tag ``stage``)."""
    with tracked_run(experiment, run_name or stage, parent_run_id=parent_run_id,
                     tags={"stage": stage, **(tags or {})}) as run:
        yield run


def _cell(value: Any, digits: int) -> str:
    if isinstance(value, bool) or value is None:
        return "" if value is None else str(value).lower()
    if isinstance(value, float):
        return "" if value != value else f"{value:.{digits}g}"
    if isinstance(value, list | tuple):
        return ", ".join(_cell(v, digits) for v in value)
    if isinstance(value, Mapping):
        return "; ".join(f"{k}: {_cell(v, digits)}" for k, v in value.items())
    return str(value)


def _escape(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def markdown_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None, digits: int = 4) -> str:
    """``rows`` as a Markdown table (floats to ``digits`` significant digits; lists and dicts inline)."""
    columns = columns or list(dict.fromkeys(k for r in rows for k in r))
    lines = ["| " + " | ".join(_escape(str(c)) for c in columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_escape(_cell(r.get(c), digits)) for c in columns) + " |" for r in rows]
    return "\n".join(lines)


def stage_summary_markdown(rows: Sequence[Mapping[str, Any]], title: str = "Stages") -> str:
    """A flow's stage rows (``stage``, ``cached``, ``skipped``, ``seconds``, ``metrics``) as a run description."""
    return f"### {title}\n\n" + markdown_table(rows, ["stage", "cached", "skipped", "seconds", "metrics"])


def flow_experiment(flow: str, prefix: str = "tiangou") -> str:
    """Experiment name of a flow kind: one experiment per flow kind."""
    return f"{prefix}-{flow}"
