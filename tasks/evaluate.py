"""Tasks of the ``evaluate`` stage: a registered policy walked through the paper's tests; the champion chosen.

- :func:`bundle_evaluation_task` (cached by the bundle's SHA-256 and the ``evaluate``, ``deploy`` and
  ``gaits`` sections): :func:`tiangou.evaluate.suite.evaluate_bundle` on a registry version's deploy
  bundle, in one MLflow run (``evaluate:<label> v<N>``) holding every table (parquet), figure (PNG),
  the HTML report and the key figures as metrics.
- :func:`evaluate_and_promote` (never cached: it reads and moves aliases): evaluates the chosen
  version and the current ``champion`` on the same evaluation, moves ``champion`` only when the
  candidate is better (survival over the sequence, then tracking error), and records the decision
  on the candidate's evaluation run (tags ``champion.*``, ``comparison.json``) and on the model version.
- :func:`learning_curves`: Figs. 9–10's series from MLflow: per training run, ``Train/mean_reward``
  and the total loss ``Loss/surrogate + value_loss_coef · Loss/value − entropy_coef · Loss/entropy``
  (coefficients from the run's params, defaults 1 and 0).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from tasks.stage_store import stage_task
from tasks.tracking import client, markdown_table, registry_write, tracked_run
from tiangou.config import section_of
from tiangou.deploy.config import DeployConfig
from tiangou.errors import ConfigError
from tiangou.evaluate.config import EvaluateConfig
from tiangou.go1.config import GaitsConfig

if TYPE_CHECKING:
    from tiangou.evaluate.suite import EvaluationSections


def learning_curves(runs: dict[str, str]) -> dict[str, pd.DataFrame]:
    """label → (step, metric, value) rows of ``reward`` and ``loss`` for each training run id in ``runs``."""
    c = client()
    out = {}
    for label, run_id in runs.items():
        run = c.get_run(run_id)
        params = run.data.params
        vc = float(params.get("ppo.value_loss_coef", 1.0))
        ec = float(params.get("ppo.entropy_coef", 0.0))
        hist = {k: {m.step: m.value for m in c.get_metric_history(run_id, k)}
                for k in ("Train/mean_reward", "Loss/surrogate", "Loss/value", "Loss/entropy")}
        rows = [(s, "reward", v) for s, v in sorted(hist["Train/mean_reward"].items())]
        for s in sorted(hist["Loss/surrogate"]):
            total = hist["Loss/surrogate"][s] + vc * hist["Loss/value"].get(s, 0.0) - ec * hist["Loss/entropy"].get(s, 0.0)
            rows.append((s, "loss", total))
        if rows:
            out[label] = pd.DataFrame(rows, columns=["step", "metric", "value"])
    return out


def training_runs_of(version: Any) -> dict[str, str]:
    """The training runs a registry version's curves come from: its own training run (``BO-chosen`` when
    the flow's bo stage ran, else ``baseline``) and, when the flow ran BO, the BO trial with the
    baseline PPO settings (``baseline``) if one exists. Found through the export run's parent."""
    c = client()
    try:
        export = c.get_run(version.run_id)
    except Exception:
        return {}
    parent = export.data.tags.get("mlflow.parentRunId")
    exp = export.info.experiment_id
    if not parent:
        return {}
    trains = c.search_runs([exp], f"tags.mlflow.parentRunId = '{parent}' and tags.stage = 'train'", max_results=5)
    ids = [r.info.run_id for r in trains if r.info.run_name == "train"]
    for r in trains:  # a cached train stage points at the run that trained (when this store has it)
        ids += [i for i in r.data.tags.get("cached_from", "").split(",") if i]
    for run_id in ids:
        try:
            c.get_run(run_id)
        except Exception:
            continue
        siblings = c.search_runs([exp], f"tags.mlflow.parentRunId = '{parent}' and tags.stage = 'bo'", max_results=5)
        return {"BO-chosen" if siblings else "baseline": run_id}
    return {}


def _bundle_of(name: str, version: str, sha256: str) -> bytes:
    import hashlib

    from tasks.deploy import fetch_bundle

    data = fetch_bundle(name, version)
    got = hashlib.sha256(data).hexdigest()
    if sha256 and got != sha256:
        raise ConfigError(f"{name} version {version}: its bundle's SHA-256 is {got}, the task was given {sha256}")
    return data


def run_bundle_evaluation(bundle: bytes, cfg: EvaluationSections, label: str, name: str, version: str, experiment: str,
                          parent_run_id: str | None, learning: dict[str, pd.DataFrame] | None = None) -> dict[str, Any]:
    """Evaluate ``bundle`` under the sections ``cfg`` in one MLflow run."""
    import hashlib

    from tiangou.evaluate.suite import evaluate_bundle, write_outputs

    sha = hashlib.sha256(bundle).hexdigest()
    tags = {"stage": "evaluate", "policy": f"{name} v{version}", "label": label, "bundle_sha256": sha}
    with tracked_run(experiment, f"evaluate:{label} v{version}", parent_run_id=parent_run_id, tags=tags,
                     config={"evaluate": cfg.evaluate, "policy": {"name": name, "version": version}}) as run:
        ev = evaluate_bundle(bundle, cfg, learning=learning)
        ev.meta.update({"policy": f"{name} v{version}", "label": label, "bundle_sha256": sha[:16],
                        "transport": cfg.evaluate.transport})
        with tempfile.TemporaryDirectory(prefix="tiangou-eval-") as tmp:
            files = write_outputs(ev, cfg.evaluate, tmp, title=f"Evaluation of {name} v{version} ({label})")
            for key, path in files.items():
                sub = ("videos" if key.startswith("video:") else "figures" if path.suffix == ".png"
                       else "tables" if path.suffix == ".parquet" else None)
                run.log_artifact(path, sub)
        run.log_metrics({f"evaluate.{k}": v for k, v in ev.key.items()})
        summary = ev.tables["summary"]
        run.set_description(f"### Evaluation of {name} v{version}\n\n" + markdown_table(
            summary.to_dict("records"), ["measure", "unit", "measured", "paper", "goal", "verdict"], digits=3))
        return {"key": ev.key, "summary": summary.to_dict("records"), "mlflow_run_id": run.run_id,
                "version": str(version), "bundle_sha256": sha, "figures": sorted(k for k, p in files.items()
                                                                              if p.suffix == ".png" and not k.startswith("video:")),
                "videos": sorted(f"videos/{p.name}" for k, p in files.items() if k.startswith("video:")
                                 and p.suffix in (".webm", ".mp4")),
                "video_wall_s": ev.meta.get("video_wall_s", 0.0)}


def _config_of(evaluate: EvaluateConfig | dict, deploy: DeployConfig | dict, gaits: GaitsConfig | dict
               ) -> EvaluationSections:
    """The sections an evaluation reads (a model passes through; plain data is validated)."""
    from tiangou.evaluate.suite import EvaluationSections

    return EvaluationSections(evaluate=section_of(EvaluateConfig, evaluate), deploy=section_of(DeployConfig, deploy),
                              gaits=section_of(GaitsConfig, gaits))


@stage_task("evaluate-bundle", store_bound=True)
def bundle_evaluation_task(registry_name: str, version: str, bundle_sha256: str, evaluate: EvaluateConfig,
                           deploy: DeployConfig, gaits: GaitsConfig,
                           label: str = "candidate", learning_runs: dict | None = None, _experiment: str = "tiangou-evaluate",
                           _parent_run_id: str | None = None) -> dict[str, Any]:
    """The evaluation of registry version ``version`` of ``registry_name`` (module docstring), cached by its
    bundle's hash."""
    bundle = _bundle_of(registry_name, version, bundle_sha256)
    learning = learning_curves(learning_runs) if learning_runs else None
    return run_bundle_evaluation(bundle, _config_of(evaluate, deploy, gaits), label, registry_name, version,
                                 _experiment, _parent_run_id, learning)


def _sha_of(c: Any, name: str, mv: Any) -> str:
    """The bundle's SHA-256 from the version's tag (what ``export`` records); a version registered without it
    is hashed once and tagged, so it is not downloaded again for its hash."""
    sha = (mv.tags or {}).get("bundle_sha256", "")
    if not sha:
        import hashlib

        from tasks.deploy import fetch_bundle

        sha = hashlib.sha256(fetch_bundle(name, mv.version)).hexdigest()
        registry_write("set_model_version_tag", name, mv.version, "bundle_sha256", sha)
    return sha


def evaluate_and_promote(evaluate: EvaluateConfig, deploy: DeployConfig, gaits: GaitsConfig, alias: str | None = None, version: int | None = None,
                         run_id: str | None = None, experiment: str = "tiangou-evaluate", parent_run_id: str | None = None,
                         report: str | None = None, *, evaluate_fn: Any) -> dict[str, Any]:
    """Evaluate the chosen version (default: alias ``candidate``), compare it with ``evaluate.compare_with``
    and move ``evaluate.promote_alias`` when it wins (module docstring). ``report``: also copy the
    candidate's HTML report there. ``evaluate_fn``: how to run :func:`bundle_evaluation_task` (the flow's
    cached stage call)."""
    from mlflow.exceptions import MlflowException

    from tasks.deploy import resolve_version
    from tiangou.evaluate.metrics import better

    sections = _config_of(evaluate, deploy, gaits)
    ev = sections.evaluate
    name = sections.deploy.registry_name
    if alias is None and version is None and not run_id:
        alias = "candidate"
    mv = resolve_version(name, alias, version, run_id)
    c = client()
    fn = evaluate_fn
    learning_runs = dict(ev.learning_runs or {}) or training_runs_of(mv)
    common = {"evaluate": ev, "deploy": sections.deploy, "gaits": sections.gaits, "_experiment": experiment,
              "_parent_run_id": parent_run_id}
    cand = fn(registry_name=name, version=str(mv.version), bundle_sha256=_sha_of(c, name, mv), label="candidate",
              learning_runs=learning_runs, **common)
    if report:
        _download_report(cand["mlflow_run_id"], report)
    compare_with, promote = ev.compare_with, ev.promote_alias
    champion = None
    if compare_with:
        try:
            champion = c.get_model_version_by_alias(name, compare_with)
        except MlflowException:
            champion = None
    if champion is not None and str(champion.version) == str(mv.version):
        decision, reason, champ = "already", f"v{mv.version} is already '{compare_with}'", None
    elif champion is None:
        decision, reason, champ = "promoted", f"no '{compare_with}' yet", None
    else:
        champ = fn(registry_name=name, version=str(champion.version), bundle_sha256=_sha_of(c, name, champion), label=compare_with,
                   learning_runs=None, **common)
        won, reason = better(cand["key"], champ["key"])
        decision = "promoted" if won else "kept"
    if decision == "promoted":
        registry_write("set_registered_model_alias", name, promote, mv.version)
    comparison = {"candidate": f"v{mv.version}", "compared_with": compare_with or "",
                  "champion_before": f"v{champion.version}" if champion is not None else "",
                  "decision": decision, "reason": reason, "candidate_survival": cand["key"]["survival"],
                  "candidate_tracking_error": cand["key"]["tracking_error"],
                  "champion_survival": champ["key"]["survival"] if champ else None,
                  "champion_tracking_error": champ["key"]["tracking_error"] if champ else None,
                  "champion_after": f"v{mv.version}" if decision in ("promoted", "already") else
                  f"v{champion.version}" if champion is not None else ""}
    from tasks.tracking import TrackedRun

    run = TrackedRun(cand["mlflow_run_id"])
    run.set_tags({f"champion.{k}": v for k, v in comparison.items() if v is not None})
    run.log_dict(comparison, "comparison.json")
    for k in ("survival", "tracking_error"):
        registry_write("set_model_version_tag", name, mv.version, f"evaluate.{k}", f"{cand['key'][k]:.4f}")
    registry_write("set_model_version_tag", name, mv.version, "evaluate.run_id", cand["mlflow_run_id"])
    return {"candidate": cand, "champion": champ, "comparison": comparison, "name": name}


def _download_report(run_id: str, dest: str) -> None:
    import mlflow

    from tasks.tracking import tracking_uri

    with tempfile.TemporaryDirectory(prefix="tiangou-report-") as tmp:
        local = mlflow.artifacts.download_artifacts(run_id=run_id, artifact_path="report.html", dst_path=tmp,
                                                    tracking_uri=tracking_uri())
        from tiangou.paths import atomic_write

        with atomic_write(dest) as part:
            part.write_bytes(Path(local).read_bytes())
