"""How runs meet a user in the MLflow UI: model-training experiments, flow → stage → cell runs, descriptions."""

from __future__ import annotations

from tiangou.paths import PROJECT_ROOT

SAMPLE = PROJECT_ROOT / "data" / "sample_go1_log.parquet"
KIND = ("mlflow.experimentKind", "custom_model_development")


def test_experiments_are_marked_as_model_training():
    from tasks.tracking import client, experiment_id, mark_experiments

    c = client()
    assert c.get_experiment(experiment_id("tiangou-kind-new")).tags[KIND[0]] == KIND[1]
    # an experiment written before the mark, one whose kind the UI guessed, and one a user chose
    old = c.create_experiment("tiangou-kind-old")
    guessed = c.create_experiment("tiangou-kind-guessed", tags={KIND[0]: "no_inferred_type"})
    chosen = c.create_experiment("tiangou-kind-chosen", tags={KIND[0]: "genai_development"})
    assert experiment_id("tiangou-kind-old") == old
    assert c.get_experiment(old).tags[KIND[0]] == KIND[1]
    assert "tiangou-kind-guessed" in mark_experiments("tiangou-kind-")
    assert c.get_experiment(guessed).tags[KIND[0]] == KIND[1]
    assert c.get_experiment(chosen).tags[KIND[0]] == "genai_development"
    assert mark_experiments("tiangou-kind-") == []


def test_sweep_cells_nest_under_their_stage_and_the_table_is_the_description():
    from flows.sweep import sweep_flow
    from tasks.tracking import client

    one_value = [f"sweep.grids.{k}=[{v}]" for k, v in (("contact_eps", 0.04), ("alpha", 0.3), ("beta", 0.4), ("eta", 0.3))]
    # soft_clip_margin: a baseline of this test's own, so no cell comes from another test's cache (a cached cell
    # keeps the run of the flow that computed it)
    res = sweep_flow("quick", [f"retarget.ablation.source={SAMPLE}", "retarget.soft_clip_margin=0.051", "sweep.gaits=[Trot]",
                               *one_value])
    c = client()
    parent = c.get_run(res["parent_run_id"])
    assert c.get_experiment(parent.info.experiment_id).tags[KIND[0]] == KIND[1]
    exp = [parent.info.experiment_id]
    stages = c.search_runs(exp, f"tags.mlflow.parentRunId = '{res['parent_run_id']}'")
    assert [(r.info.run_id, r.data.tags["stage"]) for r in stages] == [(res["stage_run_id"], "retarget")]
    cells = c.search_runs(exp, f"tags.mlflow.parentRunId = '{res['stage_run_id']}'")
    assert len(cells) == res["rows"] == 5 and {r.data.tags["gait"] for r in cells} == {"Trot"}
    note = parent.data.tags["mlflow.note.content"]
    assert note.startswith("### Sweep (car, 5 cells)")
    assert "| parameter | value | gait |" in note and "| baseline |" in note and "| eta | 0.3 | Trot |" in note


def test_markdown_tables_of_summaries():
    from tasks.tracking import NOTE_LIMIT, TrackedRun, markdown_table, stage_summary_markdown, tracked_run

    rows = [{"stage": "robots", "cached": True, "skipped": False, "seconds": 1.23456, "metrics": {"go1": "12.0 kg"}},
            {"stage": "bo", "cached": False, "skipped": True, "seconds": 0.0, "metrics": {"skipped": "a|b"}}]
    assert stage_summary_markdown(rows).splitlines() == [
        "### Stages", "", "| stage | cached | skipped | seconds | metrics |", "|---|---|---|---|---|",
        "| robots | true | false | 1.235 | go1: 12.0 kg |", "| bo | false | true | 0 | skipped: a\\|b |"]
    assert markdown_table([{"a": float("nan"), "b": None, "c": [1, 2]}]).splitlines()[-1] == "|  |  | 1, 2 |"
    with tracked_run("tiangou-notes", "long") as run:
        run.set_description("\n".join(f"line {i}" for i in range(2000)))
    note = TrackedRun(run.run_id).client.get_run(run.run_id).data.tags["mlflow.note.content"]
    assert len(note) <= NOTE_LIMIT and note.endswith("*(cut: the full table is an artifact)*")
