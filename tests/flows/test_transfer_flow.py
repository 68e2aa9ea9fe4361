"""The transfer flow: cache hits on a second run, --refresh, one stage alone, two flows at once."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tasks.tracking import client
from tests.flows.conftest import TINY_TRANSFER, tiny_cli_args


def _stages(result):
    return {r["stage"]: r for r in result["stages"]}


def test_second_run_is_all_cache_hits_and_refresh_reruns():
    from flows.transfer import transfer_flow

    first = transfer_flow("quick", TINY_TRANSFER)
    assert [r["stage"] for r in first["stages"]] == ["robots", "source", "retarget", "ablation", "bo", "train",
                                                     "pick", "register", "evaluate", "deploy"]
    assert first["registered"]["alias"] == "candidate"
    c = client()
    parent = c.get_run(first["parent_run_id"])
    kids = c.search_runs([parent.info.experiment_id], f"tags.mlflow.parentRunId = '{first['parent_run_id']}'")
    # flow → stage → cell: the parent holds one run per stage that ran, never the retarget cells themselves
    assert {"retarget", "ablation", "evaluate"} <= {r.data.tags.get("stage") for r in kids}
    assert not [r for r in kids if "variant" in r.data.tags], "a cell hangs directly under the flow's run"
    assert "| stage |" in parent.data.tags["mlflow.note.content"]  # the stage table is the flow run's description
    evaluated = _stages(first)["evaluate"]["metrics"]
    assert "survival" in evaluated and "champion" in evaluated, evaluated  # the registered policy was walked
    stage = [r for r in kids if r.data.tags.get("stage") == "evaluate"][0]
    walked = c.search_runs([parent.info.experiment_id], f"tags.mlflow.parentRunId = '{stage.info.run_id}' "
                                                        "and tags.label = 'candidate'")
    assert walked, "the policy evaluation is not nested under the evaluate stage"
    figures = {f.path for f in c.list_artifacts(walked[0].info.run_id, "figures")}
    assert "figures/fig12_forward_tracking.png" in figures, figures
    if not _stages(first)["train"]["cached"]:  # (a train stage cached from another store has its curves there)
        # the training run's reward and loss curves, read from MLflow (Figs. 9-10), beside the walks' figures
        assert "figures/fig9_10_learning.png" in figures, figures
    again = transfer_flow("quick", TINY_TRANSFER)
    assert all(r["cached"] for r in again["stages"] if not r["skipped"]), again["stages"]
    # transfer.optimise is off in quick, and no robot agent is asked for
    assert [r["stage"] for r in again["stages"] if r["skipped"]] == ["bo", "pick", "deploy"]
    assert again["registered"]["version"] == first["registered"]["version"]  # no new registry version
    children = client().search_runs([client().get_run(again["parent_run_id"]).info.experiment_id],
                                    f"tags.mlflow.parentRunId = '{again['parent_run_id']}'")
    assert {r.data.tags["cached"] for r in children} == {"true"}  # cached stages still show under the parent
    refreshed = transfer_flow("quick", [*TINY_TRANSFER, "transfer.register_policy=false"], refresh=["robots"])
    assert not _stages(refreshed)["robots"]["cached"]


def test_pick_stage_walks_the_checkpoints_and_registers_the_best():
    from flows.transfer import transfer_flow
    from tiangou.evaluate.pick import rank_key

    picking = [*TINY_TRANSFER, "transfer.ablation=false", "transfer.pick.enabled=true", "transfer.pick.every=1",
               "transfer.pick.cross_check=[mujoco]"]
    first = transfer_flow("quick", picking, until="evaluate")
    rows = _stages(first)
    assert not rows["pick"]["skipped"] and not rows["pick"]["cached"]
    c = client()
    kids = c.search_runs([c.get_run(first["parent_run_id"]).info.experiment_id],
                         f"tags.mlflow.parentRunId = '{first['parent_run_id']}'")
    by_stage = {r.data.tags.get("stage"): r for r in kids}
    pick_run = by_stage["pick"]
    picked = pick_run.data.tags["pick.checkpoint"]
    run_dir = Path(picked).parent
    walked = sorted(int(p.stem[len("model_"):]) for p in run_dir.glob("model_*.pt") if p.stem[len("model_"):].isdigit())
    assert rows["pick"]["metrics"]["walked"] == len(walked) >= 2  # every checkpoint of the run, every=1
    # the table of every walk, in PyBullet and in MuJoCo, and the pick is its best by the all_sims rule
    table = c.download_artifacts(pick_run.info.run_id, "pick/checkpoints.csv")
    import pandas as pd

    df = pd.read_csv(table)
    assert list(df["iteration"]) == walked and {"survival", "tracking_error", "mujoco.survival",
                                                  "mujoco.tracking_error", "forward"} <= set(df.columns)
    best = max(df.to_dict("records"), key=rank_key("all_sims"))
    assert int(pick_run.data.tags["pick.iteration"]) == best["iteration"]
    assert picked == str(run_dir / f"model_{best['iteration']}.pt")
    history = c.get_metric_history(pick_run.info.run_id, "pick.mujoco.tracking_error")
    assert sorted(m.step for m in history) == walked
    # the register stage exported the picked checkpoint, and the evaluate stage evaluated it
    export = [r for r in kids if r.data.tags.get("stage") == "export"]
    assert export and export[0].data.tags["checkpoint"] == picked
    env_eval = [r for r in c.search_runs([pick_run.info.experiment_id],
                                         f"tags.stage = 'evaluate' and tags.checkpoint = '{picked}'")]
    assert env_eval, "the evaluate stage did not evaluate the picked checkpoint"
    # a second run reads the pick from the cache
    again = _stages(transfer_flow("quick", picking, until="pick"))
    assert again["pick"]["cached"] and again["pick"]["metrics"]["picked"] == rows["pick"]["metrics"]["picked"]


def test_unknown_stage_is_a_clear_error():
    from flows.transfer import transfer_flow
    from tiangou.errors import ConfigError

    with pytest.raises(ConfigError, match="unknown stage 'retarge'"):
        transfer_flow("quick", TINY_TRANSFER, refresh=["retarge"])


def test_two_flows_at_once_on_one_state_folder(tmp_path):
    """Two `tiangou run` processes share one state folder; both finish and keep their own runs."""
    env = dict(os.environ, TIANGOU_HOME=str(tmp_path / "state"), PREFECT_HOME=str(tmp_path / "state" / "prefect"),
               MLFLOW_TRACKING_URI=f"sqlite:///{tmp_path / 'state' / 'mlflow.db'}")
    env.pop("PREFECT_LOCAL_STORAGE_PATH", None)
    tiangou = str(Path(sys.executable).parent / "tiangou")
    procs = [subprocess.Popen([tiangou, "run", "transfer", "--set", f"run.seed={i}", *tiny_cli_args()], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True) for i in (1, 2)]
    outs = [p.communicate(timeout=600)[0] for p in procs]
    for p, out in zip(procs, outs, strict=True):
        assert p.returncode == 0, out[-3000:]
    from mlflow import MlflowClient

    c = MlflowClient(env["MLFLOW_TRACKING_URI"])
    exp = c.get_experiment_by_name("tiangou-transfer")
    parents = c.search_runs([exp.experiment_id], "tags.mlflow.runName = 'transfer:quick'")
    assert len(parents) == 2 and {r.info.status for r in parents} == {"FINISHED"}
    assert sorted(r.data.params["run.seed"] for r in parents) == ["1", "2"]
    for parent in parents:
        kids = c.search_runs([exp.experiment_id], f"tags.mlflow.parentRunId = '{parent.info.run_id}'")
        assert kids, f"parent {parent.info.run_id} lost its stage runs"
