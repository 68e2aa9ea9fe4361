"""Running a stage task inside a flow: cache hits, forced refreshes and "upstream must be cached".

A stage's cache key is :func:`tasks.caching.stage_key` of its task name and parameters (config
sections by value, input files by content), and Prefect persists its result under that key in
``PREFECT_LOCAL_STORAGE_PATH``. So:

- ``refresh=True`` reruns the stage (Prefect's ``refresh_cache``) and overwrites its cached result;
  downstream stages rerun only if what they read changed (their keys hash the files' contents);
- :func:`is_cached` tells, without running anything, whether a stage's result is already stored —
  ``tiangou stage NAME`` uses it to refuse running on upstream results that do not exist yet.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from tasks.caching import task_key
from tasks.stage_store import LOCKS, check_record, storage_path
from tasks.tracking import markdown_table
from tiangou.errors import ConfigError


@dataclass
class StageOutcome:
    """What a stage gave: its result, whether it came from the cache, and its wall time [s]."""

    name: str
    result: Any
    cached: bool
    seconds: float
    metrics: dict[str, Any] = field(default_factory=dict)
    skipped: bool = False
    own_run: bool = False  #: the stage made its own stage run (no "(cached)" run is added for it)
    tags: dict[str, Any] = field(default_factory=dict)  #: tags of its "(cached)" run when it is a cache hit


def is_cached(task: Any, **params: Any) -> bool:
    """Whether ``task(**params)`` has a stored result (a cache hit would follow)."""
    return (storage_path() / task_key(task, params)).exists()


def run_stage(name: str, task: Any, refresh: bool = False, require_cached: bool = False, **params: Any) -> StageOutcome:
    """Run ``task(**params)`` as stage ``name``; raise if it failed.

    ``require_cached``: the stage must come from the cache (used for upstream stages of
    ``tiangou stage``); if it is not stored, raise :class:`ConfigError` naming the stage.
    """
    key = task_key(task, params)
    check_record(key)  # a record another serializer wrote stops the flow, named
    if require_cached and not is_cached(task, **params):
        raise ConfigError(
            f"stage {name!r} has no cached result for this configuration: run `tiangou run transfer` "
            f"(same --preset/--set) or `tiangou stage {name}` first")
    runnable = task.with_options(refresh_cache=True) if refresh else task
    start = time.perf_counter()
    try:
        state = runnable(**params, return_state=True)
    finally:  # the transaction is over: a lock Prefect left (a cache hit that failed after locking) goes too
        LOCKS.release_all(key)
    result = state.result()  # re-raises the task's exception if it failed
    return StageOutcome(name, result, cached=state.name == "Cached", seconds=time.perf_counter() - start)


def record_cached(outcome: StageOutcome, experiment: str, parent_run_id: str, source_run_ids: list[str]) -> None:
    """Give a cached stage a child run under this flow's parent too, pointing at the runs that made it.

    A cache hit runs no task body, so without this the parent run of a fully cached flow would
    show no stages at all. The run also carries ``outcome.tags`` (what this flow says of the stage).
    """
    from tasks.tracking import tracked_run

    with tracked_run(experiment, f"{outcome.name} (cached)", parent_run_id=parent_run_id,
                     tags={**outcome.tags, "stage": outcome.name, "cached": "true",
                           "cached_from": ",".join(source_run_ids)}) as run:
        run.log_dict({"stage": outcome.name, "cached_from": source_run_ids, "metrics": outcome.metrics}, "cached.json")


def close_stage(stage: Any, out: StageOutcome, description: str | None = None, record: Any = None,
                 record_name: str = "stage.json") -> StageOutcome:
    """Mark a stage that made its own run: cached when all its cells were; ``record`` (default: the stage's
    figures) as ``record_name``; ``description`` (default: its figures as a table) as the run's description."""
    stage.set_tags({"cached": str(out.cached).lower()})
    stage.log_dict(record if record is not None else
                   {"stage": out.name, "cached": out.cached, "seconds": out.seconds, "metrics": out.metrics}, record_name)
    stage.set_description(description or f"### {out.name}\n\n" + markdown_table(
        [{"figure": k, "value": v} for k, v in out.metrics.items()]))
    out.own_run = True
    return out
