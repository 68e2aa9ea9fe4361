"""The compare flow and ``tiangou compare``: variants, the table, MLflow parent + children, the cache."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flows.cli import app
from tasks.tracking import client
from tests.learn.conftest import TINY_PPO, TINY_TRAIN
from tiangou.config import load_config
from tiangou.errors import ConfigError
from tiangou.learn.compare import CompareConfig, bo_overrides, comparison_rows, run_figures, variant_ppo
from tiangou.learn.config import PPOConfig

SMALL = ["ppo.ddpm.steps=3", "ppo.transformer.history=3", "ppo.transformer.d_model=16", "ppo.transformer.heads=2",
         "ppo.transformer.layers=1", "compare.variants.bo.actor_hidden_dims=[32,16]",
         "compare.variants.bo.critic_hidden_dims=[32,16]", "compare.variants.bo.batch_size=16"]


def _overrides() -> list[str]:
    sets = [f"ppo.{k}={json.dumps(v)}" for k, v in TINY_PPO.items()]
    return sets + [f"train.{k}={json.dumps(v)}" for k, v in TINY_TRAIN.items()] + SMALL


def test_variants_are_the_base_section_with_their_overrides(tmp_path):
    base = load_config(overrides=["ppo.learning_rate=3e-4"]).ppo
    cc = CompareConfig()
    bo = variant_ppo(base, cc, "bo")
    assert (bo.actor_hidden_dims, bo.clip_param, bo.batch_size) == ([512, 256], 0.1, 128)
    assert bo.learning_rate == 3e-4 and bo.arch == "mlp"  # Table III changes only what BO changed
    assert variant_ppo(base, cc, "baseline") == base
    assert variant_ppo(base, cc, "ddpm").arch == "ddpm"
    # a sub-section override merges into the base's sub-section
    cc2 = CompareConfig(variants={"t4": {"arch": "transformer", "transformer": {"history": 4}}})
    t4 = variant_ppo(base, cc2, "t4")
    assert t4.transformer.history == 4 and t4.transformer.d_model == base.transformer.d_model
    with pytest.raises(ConfigError, match="unknown variant 'lstm'"):
        variant_ppo(base, cc, "lstm")
    with pytest.raises(ConfigError, match=r"compare.variants.bad: ppo.clip_param"):
        variant_ppo(base, CompareConfig(variants={"bad": {"clip_param": -1}}), "bad")

    # a BO study's best configuration (factor names) or a ppo YAML replaces the bo variant
    best = tmp_path / "best_config.json"
    best.write_text(json.dumps({"activation": "tanh", "actor_hidden": [256, 256], "clip": 0.3, "learning_rate": 1e-4}))
    got = variant_ppo(base, CompareConfig(bo_config=str(best)), "bo")
    assert (got.activation, got.actor_hidden_dims, got.clip_param, got.learning_rate) == ("tanh", [256, 256], 0.3, 1e-4)
    yaml_file = tmp_path / "ppo.yaml"
    yaml_file.write_text("clip_param: 0.05\nbatch_size: 32\n")
    assert bo_overrides(yaml_file) == {"clip_param": 0.05, "batch_size": 32}
    best.write_text(json.dumps({"dropout": 0.1}))
    with pytest.raises(ConfigError, match="dropout set no ppo field"):
        bo_overrides(best)
    with pytest.raises(ConfigError, match="no such file"):
        bo_overrides(tmp_path / "missing.json")


def test_table_figures_from_curves():
    ppo = PPOConfig(value_loss_coef=0.5, entropy_coef=0.01)
    curve = [{"env_steps": 10 * (i + 1), "mean_return": r, "collect_s": 0.01, "learn_s": 0.03,
              "loss_surrogate": 0.1, "loss_value": 2.0, "loss_entropy": 1.0} for i, r in enumerate([None, 1, 3, 2])]
    row = run_figures(curve, ppo, train_seconds=9.0, env_steps=40, evaluation={"average_return": 5.0}, tail=0.5)
    assert row["us_per_env_step"] == pytest.approx(1e6 * 0.16 / 40)  # the iterations, not the set-up
    assert row["update_us_per_env_step"] == pytest.approx(1e6 * 0.12 / 40)
    assert row["final_total_loss"] == pytest.approx(0.1 + 0.5 * 2.0 - 0.01 * 1.0)
    assert row["final_return"] == pytest.approx(2.5) and row["return_fluctuation"] == pytest.approx(1.0)
    slow = {**row, "arch": "ddpm", "us_per_env_step": 3 * row["us_per_env_step"],
            "update_us_per_env_step": 10 * row["update_us_per_env_step"]}
    rows = comparison_rows({"baseline": [row], "ddpm": [slow, slow]}, "baseline")
    assert rows[0]["cost_ratio"] == 1.0 and rows[1]["cost_ratio"] == pytest.approx(3.0)
    assert rows[1]["update_cost_ratio"] == pytest.approx(10.0) and rows[1]["seeds"] == 2
    assert rows[1]["us_per_env_step_sd"] == 0.0


def test_compare_flow_one_parent_a_child_per_variant_and_the_cache():
    from flows.compare import compare_flow

    seen: list[str] = []
    boom = ['compare.variants.boom={"learning_rate": 1.0e30}']  # Adam steps of ~1e30: it diverges at once
    out = compare_flow(None, _overrides() + boom, ["baseline", "bo", "ddpm", "transformer", "boom"],
                       progress=lambda label, stats: seen.append(label))
    assert seen == ["baseline", "baseline", "bo", "bo", "ddpm", "ddpm", "transformer", "transformer"]  # boom: none
    rows = {r["variant"]: r for r in out["rows"]}
    assert list(rows) == ["baseline", "bo", "ddpm", "transformer", "boom"] and out["env_steps"] == 32
    # a diverged variant is a row of the table, not the end of the comparison
    assert rows["boom"]["status"] == "diverged" and rows["boom"]["seeds"] == 0 and "cost_ratio" not in rows["boom"]
    assert "NaN" in rows["boom"]["reason"] or "inf" in rows["boom"]["reason"]
    assert all(rows[n]["status"] == "ok" for n in ("baseline", "bo", "ddpm", "transformer"))
    assert rows["baseline"]["cost_ratio"] == 1.0
    assert rows["ddpm"]["arch"] == "ddpm" and rows["ddpm"]["update_cost_ratio"] > 0
    assert rows["bo"]["actor_parameters"] != rows["baseline"]["actor_parameters"]
    assert all(r["us_per_env_step"] > 0 and "average_return" in r for n, r in rows.items() if n != "boom")

    c = client()
    parent = c.get_run(out["parent_run_id"])
    assert parent.info.status == "FINISHED" and "ddpm.cost_ratio" in parent.data.metrics
    assert "| variant |" in parent.data.tags["mlflow.note.content"]
    artifacts = {a.path for a in c.list_artifacts(parent.info.run_id)} | {
        a.path for a in c.list_artifacts(parent.info.run_id, "figures")}
    assert {"comparison.json", "comparison.csv", "comparison.md", "figures/fig9_returns.png",
            "figures/fig10_total_loss.png"} <= artifacts
    children = c.search_runs([parent.info.experiment_id], f"tags.mlflow.parentRunId = '{parent.info.run_id}'")
    assert sorted(r.data.tags["variant"] for r in children) == ["baseline", "bo", "boom", "ddpm", "transformer"]
    failed = [r for r in children if r.data.tags["variant"] == "boom"]
    assert failed[0].info.status == "FAILED" and failed[0].data.tags["error"].startswith("TrainingDiverged")
    for child in (r for r in children if r.data.tags["variant"] != "boom"):
        history = c.get_metric_history(child.info.run_id, "curve.loss_total")
        assert [m.step for m in history] == [16, 32]  # one point per iteration, against env steps
        stages = c.search_runs([parent.info.experiment_id], f"tags.mlflow.parentRunId = '{child.info.run_id}'")
        assert sorted(r.data.tags["mlflow.runName"] for r in stages) == ["evaluate:trained", "export", "train"]
    # each variant is registered under its own name, with its observation window
    for name, window in (("baseline", 1), ("transformer", 3)):
        version = c.get_model_version_by_alias(f"tiangou-policy-{name}", "candidate")
        assert version is not None
        run = next(r for r in out["runs"] if r["variant"] == name)
        assert run["export"]["history"] == window

    # the same comparison again: every policy comes from the cache, the table is the same
    again = compare_flow(None, _overrides(), ["baseline", "ddpm"])
    assert all(r["cached"] for r in again["runs"])
    assert [r["us_per_env_step"] for r in again["rows"]] == [rows["baseline"]["us_per_env_step"],
                                                               rows["ddpm"]["us_per_env_step"]]


def test_cli_help_and_a_bad_variant_is_a_clear_error():
    out = CliRunner().invoke(app, ["compare", "--help"])
    assert out.exit_code == 0
    for word in ("--archs", "--steps", "--clip", "--preset", "--set", "DDPM", "Transformer"):
        assert word in out.output
    tiangou = str(Path(sys.executable).parent / "tiangou")
    run = subprocess.run([tiangou, "compare", "--archs", "baseline,lstm", "--steps", "16"], capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 2, run.stdout[-2000:] + run.stderr[-2000:]
    assert "unknown variant 'lstm'" in run.stderr and "Traceback" not in run.stdout + run.stderr
