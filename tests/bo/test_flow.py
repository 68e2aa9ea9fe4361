"""The bo flow with the synthetic objective: trials as nested MLflow runs, artifacts, resumption."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
import yaml

SYN = ["bo.objective=synthetic", "bo.gp.fit=false", "bo.study=flowtest"]
#: the CLI's summary line (flows.commands.bo.print_summary)
SUMMARY_LINE = re.compile(r"trials: (\d+) \((\d+) complete, (\d+) failed\)")


def _expected_outcomes(cfg, path):
    """The saved study's trials, checked against the synthetic objective of ``cfg``: a trial failed
    exactly where the objective diverges (NaN). Returns (trials, complete, failed)."""
    from tiangou.bo import SearchSpace, SyntheticObjective

    s = cfg.bo.synthetic
    space = SearchSpace.from_yaml(cfg.bo.space)
    obj = SyntheticObjective(space, s.name, s.seed, s.noise_sd, 0.0, s.divergence)
    trials = json.loads(Path(path).read_text())["trials"]
    for t in trials:
        assert t["status"] == ("failed" if obj.diverges[t["index"]] else "complete"), t
        assert (t["value"] is None) == (t["status"] == "failed"), t
    complete = [t for t in trials if t["status"] == "complete"]
    return trials, complete, [t for t in trials if t["status"] == "failed"]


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
    from tiangou.config import load_config

    first = run_bo(None, [*SYN, "bo.trials=5"])
    trials, complete, failed = _expected_outcomes(load_config(None, [*SYN, "bo.trials=5"]), first["study_path"])
    assert len(trials) == first["trials"] == 5
    assert (first["complete"], first["failed"]) == (len(complete), len(failed))
    assert first["best_observed"] == max(t["value"] for t in complete)
    c, parent, children = _runs(first["parent_run_id"])
    assert len(children) == 5
    assert {r.data.tags["stage"] for r in children} == {"bo-trial"}
    names = {a.path for a in c.list_artifacts(parent.info.run_id, "figures")}
    assert names == {"figures/fig7_convergence.png", "figures/fig8_sampling_heatmap.png"}
    assert [a.path for a in c.list_artifacts(parent.info.run_id, "tables")] == ["tables/posterior_table.csv"]
    note = parent.data.tags["mlflow.note.content"]  # the study's summary is the run's description
    assert note.startswith("### Study flowtest") and "| trials | complete | failed |" in note
    assert f"| 5 | {first['complete']} | {first['failed']} |" in note and "**Top 5 by posterior mean**" in note
    before = json.loads(Path(first["study_path"]).read_text())["trials"]

    # the same command with a larger budget continues the same study: nothing rerun
    second = run_bo(None, [*SYN, "bo.trials=8"])
    assert second["study_path"] == first["study_path"] and second["trials"] == 8
    after = json.loads(Path(second["study_path"]).read_text())["trials"]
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


def _cli_bo(trials, mode, sets):
    """``tiangou bo --objective synthetic --trials N --mode M --set ...``: (output, config, study path)."""
    from typer.testing import CliRunner

    from flows.bo import study_path, trial_settings
    from flows.cli import app
    from flows.commands.bo import bo_overrides
    from tiangou.bo import SearchSpace
    from tiangou.config import load_config

    res = CliRunner().invoke(app, ["bo", "--trials", str(trials), "--mode", mode, "--objective", "synthetic",
                                   *(a for s in sets for a in ("--set", s))])
    assert res.exit_code == 0, res.output
    # the study the command ran (rich may wrap the printed path): the same overrides give the same file
    cfg = load_config(None, [*bo_overrides(trials, mode, None, None, "synthetic", False), *sets])
    return res.output, cfg, study_path(cfg, trial_settings(cfg, SearchSpace.from_yaml(cfg.bo.space)))


def _printed_best_observed(out):
    found = re.search(r"best observed[\s│]+(-?\d+\.\d{4})\b", out)
    assert found, out
    return found.group(1)


def test_cli_bo_synthetic():
    from tiangou.bo import Study

    out, cfg, path = _cli_bo(3, "hierarchical", ["bo.gp.fit=false", "bo.study=cli", "bo.hierarchical.arch_trials=2",
                                                "bo.hierarchical.ppo_trials=1"])
    trials, complete, failed = _expected_outcomes(cfg, path)
    assert len(trials) == 3
    assert SUMMARY_LINE.findall(out) == [("3", str(len(complete)), str(len(failed)))], out
    assert "h* (highest posterior mean)" in out
    assert _printed_best_observed(out) == f"{max(t['value'] for t in complete):.4f}"
    for key, value in Study.load(path).best().items():  # the h* rows: the saved study's best configuration
        assert re.search(rf"\b{key}[\s│]+{re.escape(str(value))}\s", out), (key, value, out)


def test_cli_bo_counts_the_diverged_corner_as_failed(tmp_path):
    """A 2 x 2 grid where one corner (the largest learning rate with the largest clip) diverges: 4
    trials try every point once, so exactly 3 complete and 1 fails, whatever order Thompson sampling picks."""
    space = tmp_path / "space.yaml"
    space.write_text(yaml.safe_dump({"factors": [
        {"name": "learning_rate", "kind": "log", "values": [1.0e-5, 5.0e-4]},
        {"name": "clip", "kind": "ordinal", "values": [0.1, 0.4]},
        {"name": "batch_size", "kind": "log2", "values": [64]},  # Fig. 8's rows are (lr, clip, batch size)
    ]}))
    out, cfg, path = _cli_bo(4, "full", ["bo.gp.fit=false", "bo.study=corner", f"bo.space={space}"])
    assert cfg.bo.synthetic.divergence
    trials, complete, failed = _expected_outcomes(cfg, path)
    assert SUMMARY_LINE.findall(out) == [("4", "3", "1")], out
    assert sorted(t["index"] for t in trials) == [0, 1, 2, 3]
    assert [(t["config"]["learning_rate"], t["config"]["clip"]) for t in failed] == [(5.0e-4, 0.4)]
    assert all(math.isfinite(t["value"]) for t in complete)
    assert _printed_best_observed(out) == f"{max(t['value'] for t in complete):.4f}"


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


def test_hierarchical_mode_on_a_space_with_other_factor_names(tmp_path):
    """The space file marks the network factors under any names; a knob without a baseline is held at its
    middle level in phase 1 (and the summary says so); Fig. 8 picks its axes from the space."""
    from flows.bo import run_bo
    from tiangou.bo import Study

    space = {"factors": [
        {"name": "cell", "kind": "categorical", "values": ["gru", "lstm", "mlp"]},
        {"name": "depth", "kind": "ordinal", "values": [1, 2, 3, 4]},
        {"name": "step", "kind": "log", "values": [1e-3, 1e-2, 1e-1]},
        {"name": "momentum", "kind": "ordinal", "values": [0.8, 0.9, 0.95, 0.99]},
    ], "baseline": {"step": 1e-2}, "architecture": ["cell", "depth"]}
    path = tmp_path / "other_space.yaml"
    path.write_text(yaml.safe_dump(space))
    out = run_bo(None, [*SYN, f"bo.space={path}", "bo.mode=hierarchical", "bo.trials=7", "bo.study=otherspace",
                        "bo.hierarchical.arch_trials=3", "bo.hierarchical.ppo_trials=2", "bo.synthetic.divergence=false"])
    study = Study.load(out["study_path"])
    phases = [t.phase for t in study.trials]
    assert phases == ["arch"] * 3 + ["ppo"] * 2 + ["pool"] * 2
    for t in study.trials[:3]:  # phase 1: knobs at the baseline / the middle level
        assert (t.config["step"], t.config["momentum"]) == (1e-2, 0.95)
    arch_of_ppo = {(t.config["cell"], t.config["depth"]) for t in study.trials[3:5]}
    assert len(arch_of_ppo) == 1  # phase 2: one network, knobs free
    c, parent, _ = _runs(out["parent_run_id"])
    assert "momentum at the middle level" in parent.data.tags["mlflow.note.content"]
    assert {a.path for a in c.list_artifacts(parent.info.run_id, "figures")} == {
        "figures/fig7_convergence.png", "figures/fig8_sampling_heatmap.png"}


def test_hierarchical_mode_without_marked_factors_is_a_clear_error(tmp_path):
    from tiangou.bo import SearchSpace, Study
    from tiangou.errors import ConfigError

    space = SearchSpace.from_dict({"factors": [{"name": "a", "values": [1, 2]}, {"name": "b", "values": [1, 2]}]})
    with pytest.raises(ConfigError, match="architecture: \\[a\\]"):
        Study(space, mode="hierarchical")
    marked_all = SearchSpace.from_dict({"factors": [{"name": "a", "values": [1, 2]}], "architecture": ["a"]})
    with pytest.raises(ConfigError, match="at least one other factor"):
        Study(marked_all, mode="hierarchical")


def test_heatmap_axes_follow_the_space():
    from tiangou.bo import SearchSpace, Study
    from tiangou.bo.report import heatmap_axes

    paper = Study(SearchSpace.from_yaml())
    assert heatmap_axes(paper) == ("activation", ["learning_rate", "clip", "batch_size"])
    other = Study(SearchSpace.from_dict({"factors": [{"name": n, "values": [1, 2]} for n in "wxyz"],
                                         "architecture": ["x"]}))
    assert heatmap_axes(other) == ("x", ["w", "y", "z"])
