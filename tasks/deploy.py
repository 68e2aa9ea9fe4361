"""Task ``deploy``: fetch a registered policy's bundle, push it to a robot agent over LCM, record it.

Not cached: a deployment is an action on a robot. The MLflow run (experiment ``<prefix>-deploy``)
holds the policy version, the target URL, the time and the acknowledgement; an accepted push moves
the registry alias ``deploy.deployed_alias`` (``deployed``) to the version and tags it. A rejected or
unanswered push ends its run FAILED with the reason, and the alias stays where it was.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from prefect import task
from prefect.cache_policies import NO_CACHE

from tasks.tracking import client, registry_write, tracked_run, tracking_uri
from tiangou.config import section_of
from tiangou.deploy.bundle import BUNDLE_NAME
from tiangou.deploy.config import DeployConfig
from tiangou.errors import DeployError


def resolve_version(name: str, alias: str | None = None, version: int | None = None, run_id: str | None = None):
    """The registry entry chosen by alias, version or source run (exactly one), or a DeployError naming it."""
    from mlflow.exceptions import MlflowException

    c = client()
    given = [x for x in (alias, version, run_id) if x not in (None, "")]
    if len(given) != 1:
        raise DeployError("choose the policy by exactly one of --alias, --version or --run")
    try:
        if version is not None:
            return c.get_model_version(name, str(version))
        if run_id:
            found = c.search_model_versions(f"name='{name}' and run_id='{run_id}'")
            if not found:
                raise DeployError(f"no version of {name} was registered from run {run_id}")
            return max(found, key=lambda v: int(v.version))
        assert alias is not None  # exactly one of the three was given
        return c.get_model_version_by_alias(name, alias)
    except MlflowException as exc:
        what = f"version {version}" if version is not None else f"alias {alias!r}" if alias else f"run {run_id}"
        hint = ("; `tiangou evaluate` makes the first evaluated policy the champion, or choose one with --alias "
                "candidate / --version N") if alias == "champion" else ""
        raise DeployError(f"registered model {name!r} has no {what} in {tracking_uri()} "
                          f"({exc.message.splitlines()[0]}){hint}") from None


def fetch_bundle(name: str, version: str) -> bytes:
    """The deploy bundle among version ``version``'s model files."""
    import tempfile

    import mlflow

    with tempfile.TemporaryDirectory(prefix="tiangou-deploy-") as tmp:
        local = Path(mlflow.artifacts.download_artifacts(f"models:/{name}/{version}", dst_path=tmp,
                                                         tracking_uri=tracking_uri()))
        found = sorted(local.rglob(BUNDLE_NAME))
        if not found:
            raise DeployError(f"{name} version {version} has no {BUNDLE_NAME} (registered before deployment "
                              f"existed?): export it again with `tiangou train` or `tiangou stage register`")
        return found[0].read_bytes()


def deploy_policy(deploy: DeployConfig, alias: str | None, version: int | None, run_id: str | None, lcm_url: str | None,
                  rollback: bool, experiment: str, parent_run_id: str | None, lc: Any = None,
                  pump: Callable[[float], None] | None = None) -> dict[str, Any]:
    """The deployment (module docstring); ``lc``/``pump``: an existing LCM instance and how to pump it
    (``memq://`` with the agent in this process), else ``lcm_url`` is opened."""
    import time

    from tiangou.deploy.bundle import bundle_info
    from tiangou.deploy.push import Pusher, make_manifest
    from tiangou.deploy.signing import load_key
    from tiangou.deploy.wire import open_lcm

    cfg = section_of(DeployConfig, deploy)
    key = load_key(cfg.agent.key_env, cfg.agent.key_file)
    name = cfg.registry_name
    if alias is None and version is None and not run_id:
        alias = cfg.alias
    from tasks import timings

    mv = resolve_version(name, alias, version, run_id)
    with timings.phase("fetch bundle"):
        data = fetch_bundle(name, mv.version)
    url = lcm_url or cfg.lcm_url
    layout = bundle_info(data, f"{name} version {mv.version}")["layout"]
    manifest = make_manifest(data, key, name, int(mv.version), alias or "", layout, cfg.chunk_size, rollback)
    tags = {"stage": "deploy", "policy": manifest.policy_id, "target": url, "push_id": manifest.push_id}
    with tracked_run(experiment, "deploy", parent_run_id=parent_run_id, tags=tags,
                     config={"deploy": cfg, "policy": {"name": name, "version": int(mv.version), "alias": alias,
                                                           "run_id": run_id, "rollback": rollback}}) as run:
        link = lc if lc is not None else open_lcm(url)
        pusher = Pusher(link, cfg.chunks_per_ms, cfg.ack_timeout_s, cfg.retries, pump)
        try:
            with timings.phase("push"):
                result = pusher.push(manifest, data)
        finally:
            pusher.close()
        record = {**result.to_dict(), "target": url, "sha256": manifest.sha256, "time": time.strftime(
            "%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "source_run": mv.run_id}
        run.log_dict(record, "deployment.json")
        run.log_metrics({"deploy.seconds": result.seconds, "deploy.bytes": result.bytes,
                         "deploy.attempts": result.attempts, "deploy.resent_chunks": result.resent_chunks,
                         "deploy.accepted": float(result.accepted)})
        run.set_tags({"ack": result.status, "ack_reason": result.reason})
        if not result.accepted:
            raise DeployError(f"{manifest.policy_id} rejected by the robot agent at {url}: {result.reason}")
        registry_write("set_registered_model_alias", name, cfg.deployed_alias, mv.version)
        registry_write("set_model_version_tag", name, mv.version, "deployed_to", url)
        registry_write("set_model_version_tag", name, mv.version, "deployed_at", record["time"])
        return {**record, "mlflow_run_id": run.run_id, "alias_moved": cfg.deployed_alias}


@task(name="deploy", cache_policy=NO_CACHE, persist_result=False)
def deploy_task(deploy: DeployConfig, alias: str | None = None, version: int | None = None, run_id: str | None = None,
                lcm_url: str | None = None, rollback: bool = False, _experiment: str = "tiangou-deploy",
                _parent_run_id: str | None = None) -> dict[str, Any]:
    """Push the chosen registered policy to the agent at ``lcm_url`` (default ``deploy.lcm_url``)."""
    return deploy_policy(deploy, alias, version, run_id, lcm_url, rollback, _experiment, _parent_run_id)
