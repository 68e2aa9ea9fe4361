"""Flow ``compare``: policy architectures trained side by side, as the paper's §IV-B compares them.

For each variant of ``compare.archs`` (:mod:`tiangou.learn.compare`: baseline MLP, BO-tuned MLP,
DDPM actor, Transformer actor-critic, or any named set of ``ppo`` overrides) and each seed of
``compare.seeds``: train (the cached ``train-policy`` stage, so a rerun with the same settings
reads the trained policies back), evaluate with the same deterministic episodes, and export +
register (``<train.register_name>-<variant>``, alias ``train.register_alias``) when ``compare.export``.

Runs: one parent ``compare:<preset>`` in experiment ``<prefix>-compare``; under it one run per
variant and seed (``arch:<variant>``, tag ``variant``), which holds the learning curve as step
metrics (``curve.mean_return``, ``curve.loss_total``… against env steps: the MLflow UI overlays
them when the children are selected) and the table's figures; its train, evaluate and export
stages are its children. The parent holds ``comparison.json``/``.csv``/``.md``, the Fig. 9 and
Fig. 10 analogues (``figures/fig9_returns.png``, ``figures/fig10_total_loss.png``), a metric per
variant and figure (``<variant>.cost_ratio``…), and the table as its description.

A cache hit gives the curve and wall times of the run that trained the policy (tag ``cached``). A
variant whose training diverges (NaN/inf) ends its run FAILED and appears in the table with
``status: diverged`` and the reason; the others go on.
"""

from __future__ import annotations

import csv
import io
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from prefect import flow

from flows.sections import run_of
from flows.stage_runner import run_stage
from tasks.tracking import flow_experiment, markdown_table, tracked_run
from tasks.train import evaluate_task, export_task, train_task
from tiangou.config import load_config
from tiangou.errors import ConfigError, TrainingDiverged
from tiangou.learn.compare import (
    COLUMNS,
    comparison_rows,
    curve_figure,
    run_figures,
    variant_ppo,
    with_total_loss,
)
from tiangou.learn.config import PPOConfig, TrainConfig
from tiangou.sim.config import EnvConfig

#: the learning-curve columns logged as step metrics of a variant's run
CURVE_KEYS = ("mean_return", "mean_step_reward", "mean_episode_length", "loss_total", "loss_surrogate", "loss_value",
              "loss_entropy")


def _run_variant(experiment: str, parent_id: str, name: str, label: str, ppo_cfg: PPOConfig, train: TrainConfig,
                 env: EnvConfig, clip_paths: list[str], cc: Any, refresh: bool,
                 hook: Callable | None) -> tuple[dict[str, Any], list[dict[str, Any]], dict[str, Any]]:
    """Train, evaluate and export one variant under its own child run: (table figures, curve, record).

    A diverged training ends the child run FAILED (its ``error`` tag says why) and raises
    :class:`~tiangou.errors.TrainingDiverged`.
    """
    ppo, t = ppo_cfg, train
    with tracked_run(experiment, f"arch:{label}", parent_run_id=parent_id, config={"ppo": ppo, "train": t},
                     tags={"stage": "compare-variant", "variant": name, "arch": ppo_cfg.arch,
                           "seed": train.seed}) as child:
        common: dict[str, Any] = {"_experiment": experiment, "_parent_run_id": child.run_id}
        stage = run_stage("train", train_task, refresh=refresh, ppo=ppo, train=t, env=env, clip_paths=clip_paths,
                          resume_from=None, _progress=hook, **common)
        trained = stage.result
        evaluation = evaluate_task(trained["checkpoint"], ppo, t, env, clip_paths, "trained", **common)
        curve = with_total_loss(trained["curve"], ppo_cfg)
        row = run_figures(curve, ppo_cfg, trained["seconds"], trained["env_steps"], evaluation, cc.tail,
                          trained.get("actor_parameters"))
        for r in curve:
            child.log_metrics({f"curve.{k}": r[k] for k in CURVE_KEYS if r.get(k) is not None},
                              step=int(r["env_steps"]))
        child.log_metrics({k: v for k, v in row.items() if isinstance(v, (int, float)) and v is not None
                           and not isinstance(v, bool)})
        child.log_dict(curve, "learning_curve.json")
        exported = None
        if cc.export:
            t_export = t.model_copy(update={"register_name": f"{train.register_name}-{name}"})
            exported = export_task(trained["checkpoint"], ppo, t_export, env, clip_paths, **common)
            child.set_tags({"registered": f"{exported['registered_name']} v{exported['version']}"})
        child.set_tags({"cached": stage.cached, "checkpoint": trained["checkpoint"],
                        "train_run_id": trained["mlflow_run_id"]})
    record = {"run_id": child.run_id, "cached": stage.cached, "checkpoint": trained["checkpoint"],
              "evaluation": evaluation, "figures": row, "export": exported}
    return row, curve, record


def _csv(rows: list[dict[str, Any]]) -> str:
    cols = list(dict.fromkeys(c for r in rows for c in r))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, cols)
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


@flow(name="compare", log_prints=False, validate_parameters=False)
def compare_flow(preset: str | None = None, overrides: Sequence[str] = (), archs: Sequence[str] | None = None,
                 steps: int | None = None, clips: Sequence[str] = (), refresh: bool = False,
                 progress: Callable[[str, Any], None] | None = None) -> dict[str, Any]:
    """Train, evaluate and export every variant; the comparison table and where it is recorded.

    progress: called as ``progress(label, stats)`` after every PPO iteration (``label`` is
    ``variant`` or ``variant/seed``).
    """
    cfg = load_config(preset, list(overrides))
    cc = cfg.compare
    names = list(archs or cc.archs)
    if not names:
        raise ConfigError("compare: no variants to train (compare.archs or --archs is empty)")
    if len(set(names)) != len(names):
        raise ConfigError(f"compare: variant named twice in {names}")
    variants = {n: variant_ppo(cfg.ppo, cc, n) for n in names}  # every variant checked before anything trains
    budget = steps or cc.total_env_steps or cfg.train.total_env_steps
    train_base = cfg.train.model_copy(update={"total_env_steps": budget})
    env = cfg.env
    clip_paths = [str(c) for c in (clips or cfg.train.clips)]
    experiment = flow_experiment("compare", run_of(cfg).experiment_prefix)
    settings = {"compare": cc.model_dump(mode="json") | {"archs": names, "total_env_steps": budget},
                "train": train_base.model_dump(mode="json"), "env": env.model_dump(mode="json"),
                "variants": {n: p.model_dump(mode="json") for n, p in variants.items()}}
    figures: dict[str, list[dict[str, Any]]] = {n: [] for n in names}
    curves: dict[str, list[list[dict[str, Any]]]] = {n: [] for n in names}
    failed: dict[str, list[str]] = {n: [] for n in names}
    per_run: list[dict[str, Any]] = []
    with tracked_run(experiment, f"compare:{preset or 'default'}", config=settings,
                     tags={"stage": "compare", "variants": ",".join(names),
                           "clips": ",".join(clip_paths) or "synthetic-trot"}) as parent:
        for seed in cc.seeds:
            train = train_base.model_copy(update={"seed": seed})
            for name in names:
                ppo_cfg = variants[name]
                label = name if len(cc.seeds) == 1 else f"{name}/{seed}"
                hook = (lambda stats, _label=label: progress(_label, stats)) if progress else None
                try:
                    row, curve, record = _run_variant(experiment, parent.run_id, name, label, ppo_cfg, train, env,
                                                      clip_paths, cc, refresh, hook)
                except TrainingDiverged as exc:  # a failed variant is a finding, not the end of the comparison
                    failed[name].append(f"seed {seed}: {exc}")
                    per_run.append({"variant": name, "seed": seed, "status": "diverged", "reason": str(exc)})
                    continue
                figures[name].append(row)
                curves[name].append(curve)
                per_run.append({"variant": name, "seed": seed, "status": "ok", **record})
        rows = comparison_rows(figures, cc.reference, {n: variants[n].arch for n in names}, failed)
        columns = [c for c in COLUMNS if any(c in r for r in rows)]
        table_md = markdown_table(rows, columns, digits=3)
        parent.log_dict({"rows": rows, "runs": per_run, "settings": settings}, "comparison.json")
        parent.log_text(_csv(rows), "comparison.csv")
        parent.log_text(table_md + "\n", "comparison.md")
        with tempfile.TemporaryDirectory() as tmp:
            tmp_path = Path(tmp)
            fig9 = curve_figure(curves, "mean_return", "mean episode return", "Episode return (cf. paper Fig. 9)",
                                tmp_path / "fig9_returns.png")
            fig10 = curve_figure(curves, "loss_total", "total PPO loss", "Total loss (cf. paper Fig. 10)",
                                 tmp_path / "fig10_total_loss.png", log=True)
            parent.log_artifact(fig9, "figures")
            parent.log_artifact(fig10, "figures")
        parent.log_metrics({f"{r['variant']}.{k}": r[k] for r in rows for k in columns
                            if isinstance(r.get(k), float)})
        parent.set_description(f"### Architectures compared ({budget} env steps each, seeds {cc.seeds})\n\n"
                               + table_md)
    return {"parent_run_id": parent.run_id, "experiment": experiment, "rows": rows, "runs": per_run,
            "env_steps": budget}
