"""The bo flow with the synthetic objective: trials as nested MLflow runs, artifacts, resumption."""

from __future__ import annotations

import json

import pytest

SYN = ["bo.objective=synthetic", "bo.gp.fit=false", "bo.study=flowtest"]


def _runs(parent_run_id):
    from tasks.tracking import client

    c = client()
    parent = c.get_run(parent_run_id)
    children = c.search_runs([parent.info.experiment_id],
                             filter_string=f"tags.mlflow.parentRunId = '{parent_run_id}'", max_results=200)
    return c, parent, children


def test_flow_runs_trials_logs_figures_and_resumes(tmp_path):
    from flows.bo import run_bo
    from tiangou.bo import Study

    first = run_bo(None, [*SYN, "bo.trials=5"])
    assert first["trials"] == 5 and first["complete"] + first["failed"] == 5
    c, parent, children = _runs(first["parent_run_id"])
    assert len(children) == 5
    assert {r.data.tags["stage"] for r in children} == {"bo-trial"}
    names = {a.path for a in c.list_artifacts(parent.info.run_id, "figures")}
    assert names == {"figures/fig7_convergence.png", "figures/fig8_sampling_heatmap.png"}
    assert [a.path for a in c.list_artifacts(parent.info.run_id, "tables")] == ["tables/posterior_table.csv"]
    note = parent.data.tags["mlflow.note.content"]  # the study's summary is the run's description
    assert note.startswith("### Study flowtest") and "| trials | complete | failed |" in note
    assert f"| 5 | {first['complete']} | {first['failed']} |" in note and "**Top 5 by posterior mean**" in note
    before = json.loads(open(first["study_path"]).read())["trials"]

    # the same command with a larger budget continues the same study: nothing rerun
    second = run_bo(None, [*SYN, "bo.trials=8"])
    assert second["study_path"] == first["study_path"] and second["trials"] == 8
    after = json.loads(open(second["study_path"]).read())["trials"]
    assert after[:5] == before
    assert len({t["index"] for t in after}) == 8
    assert len(_runs(second["parent_run_id"])[2]) == 3
    assert Study.load(second["study_path"]).best() == second["best"]


def test_flow_reruns_interrupted_trials_first():
    from flows.bo import run_bo, study_path, trial_settings
    from tiangou.bo import SearchSpace, Study
    from tiangou.config import load_config

    overrides = [*SYN, "bo.study=killed", "bo.trials=4"]
    cfg = load_config(None, overrides)
    space = SearchSpace.from_yaml()
    path = study_path(cfg, trial_settings(cfg, space))
    study = Study(space, cfg.bo.gp, seed=cfg.bo.seed, path=path)
    done, running = study.suggest(2)  # killed: one trial finished, one was still running
    study.observe(done, 1.0)
    out = run_bo(None, overrides)
    trials = json.loads(path.read_text())["trials"]
    assert out["trials"] == 4 and trials[0]["value"] == 1.0
    assert trials[1]["config"] == running and trials[1]["status"] != "pending"
    assert all(t["status"] != "pending" for t in trials)


@pytest.mark.slow
def test_flow_on_two_dask_workers():
    from flows.bo import run_bo

    out = run_bo(None, [*SYN, "bo.study=dask", "bo.trials=4", "bo.workers=2"])
    assert out["trials"] == 4
    _, _, children = _runs(out["parent_run_id"])
    assert len(children) == 4
    assert all(r.data.tags.get("mlflow.parentRunId") == out["parent_run_id"] for r in children)


def test_cli_bo_synthetic():
    from typer.testing import CliRunner

    from flows.cli import app

    res = CliRunner().invoke(app, ["bo", "--trials", "3", "--mode", "hierarchical", "--objective", "synthetic",
                                   "--set", "bo.gp.fit=false", "--set", "bo.study=cli",
                                   "--set", "bo.hierarchical.arch_trials=2", "--set", "bo.hierarchical.ppo_trials=1"])
    assert res.exit_code == 0, res.output
    assert "3 complete" in res.output or "failed" in res.output
    assert "h* (highest posterior mean)" in res.output


def test_retrain_overrides_load_back_as_h_star(paper_space):
    from flows.bo import retrain_overrides
    from tasks.bo import ppo_overrides
    from tiangou.config import load_config

    for i in (0, 1234, 64511):
        ppo = ppo_overrides(paper_space.config(i))
        loaded = load_config(None, retrain_overrides(ppo)).ppo.model_dump()
        assert {k: loaded[k] for k in ppo} == ppo


def test_flow_on_an_existing_dask_scheduler():
    from distributed import LocalCluster

    from flows.bo import run_bo

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1") as cluster:
        out = run_bo(None, [*SYN, "bo.study=address", "bo.trials=3", f"bo.dask_address={cluster.scheduler_address}"])
    assert out["trials"] == 3 and len(_runs(out["parent_run_id"])[2]) == 3
