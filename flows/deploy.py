"""Flow ``deploy``: push a registered policy to a robot agent over LCM (one task, one MLflow run)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from prefect import flow

from flows.sections import run_of
from tasks.deploy import deploy_policy, deploy_task
from tasks.tracking import flow_experiment
from tiangou.config import load_config


@flow(name="deploy", log_prints=False, validate_parameters=False)
def deploy_flow(preset: str | None = None, overrides: Sequence[str] = (), alias: str | None = None,
                version: int | None = None, run_id: str | None = None, lcm_url: str | None = None,
                rollback: bool = False) -> dict[str, Any]:
    cfg = load_config(preset, overrides)
    return deploy_task(cfg.deploy, alias, version, run_id, lcm_url, rollback,
                       _experiment=flow_experiment("deploy", run_of(cfg).experiment_prefix))


def deploy_in_process(lc: Any, pump: Callable[[float], None], preset: str | None = None, overrides: Sequence[str] = (),
                      alias: str | None = None, version: int | None = None, rollback: bool = False) -> dict[str, Any]:
    """The same deployment on an existing LCM instance (``memq://``: agent and robot in this process)."""
    cfg = load_config(preset, overrides)
    return deploy_policy(cfg.deploy, alias, version, None, "memq://", rollback,
                   flow_experiment("deploy", run_of(cfg).experiment_prefix), None, lc=lc, pump=pump)
