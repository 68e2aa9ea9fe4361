"""The command preset's pipeline: BO on the training clips (trials on MuJoCo), then the final training with the
study's h*, its source recorded in MLflow; a finished study reused by name; resuming the study."""

from __future__ import annotations

import json

import pytest

from tasks.tracking import client
from tiangou.errors import ConfigError

STUDY = "pipeline-test"
#: the command preset at its smallest: one short gait, tiny networks and trainings, 2 BO trials of 128 env steps
#: on one worker, no retarget video; the final training as small as the transfer flow's tests make it. The study
#: as the preset runs it (docs/bo.md): its trials on the Trot clip alone (no starts from Stand there), h* among
#: the trials
TINY_COMMAND = [
    "transfer.train_gaits=[Stand, Trot]",   # the preset's Stand starts need a Stand clip
    "env.backend=pybullet",                  # the final training here, the trials on bo.env's MuJoCo
    "transfer.retarget_video.enabled=false",
    "gaits.seconds=1.5",
    "gaits.physics.log_hz=50",
    "retarget.ablation.seconds=1.5",
    "retarget.dynamics.closed_loop.starts=2",
    "retarget.dynamics.closed_loop.seconds=1.0",
    "env.episode_seconds=2.0",
    "env.loop.trim_start_s=0.0",
    "ppo.actor_hidden_dims=[32, 32]",
    "ppo.critic_hidden_dims=[32, 32]",
    "ppo.batch_size=8",
    "train.num_envs=2",
    "train.num_steps_per_env=8",
    "train.total_env_steps=32",
    "train.workers=1",
    "train.save_interval=1",
    "train.eval_episodes=2",
    "train.eval_max_steps=10",
    f"bo.study={STUDY}",
    "bo.trials=2",
    "bo.workers=1",
    "bo.train.num_envs=4",
    "bo.train.num_steps_per_env=8",
    "bo.train.total_env_steps=128",
    "bo.train.eval_episodes=1",
    "bo.train.eval_max_steps=20",
]


def _stages(result):
    return {r["stage"]: r for r in result["stages"]}


def _children(run_id, extra=""):
    c = client()
    exp = c.get_run(run_id).info.experiment_id
    return c.search_runs([exp], f"tags.mlflow.parentRunId = '{run_id}'{extra}", max_results=200)


def _train_run(parent_run_id):
    runs = [r for r in _children(parent_run_id) if r.data.tags.get("stage") == "train"]
    assert len(runs) == 1, [r.data.tags.get("mlflow.runName") for r in runs]
    return runs[0]


def _clips(run):
    """The clip paths a training run trained on (its clips param)."""
    return json.loads(run.data.params["clips"])


def _assert_trained_on(run, best):
    """The run's ppo params are h*'s (the config the training was given)."""
    params = run.data.params
    for field, value in best["ppo"].items():
        assert params[f"ppo.{field}"] == (json.dumps(value) if isinstance(value, list) else str(value)), field


def test_command_pipeline_trains_the_studys_best_and_records_its_source():
    from flows.bo import find_study, study_best
    from flows.transfer import source_tags, transfer_flow
    from tiangou.bo import Study
    from tiangou.config import load_config

    cfg = load_config("command", TINY_COMMAND)
    assert cfg.transfer.ppo_source == "bo" and cfg.env.backend == "pybullet"
    assert cfg.bo.env == {"backend": "mujoco", "start": {"stand": 0.0}, "randomization": {"payload_kg": [0.0, 40.0]}}
    assert cfg.transfer.bo_gaits == ["Trot"]
    first = transfer_flow("command", [*TINY_COMMAND, "bo.resume=false"], until="train")
    rows = _stages(first)
    assert not rows["bo"]["skipped"], rows["bo"]
    path = find_study(STUDY)
    best = study_best(path, cfg.bo.hstar)  # h* among the configurations trials ran
    assert cfg.bo.hstar == "trials" and best["trial"] is not None
    assert best["complete"] >= 1 and best["trials"] == 2
    assert rows["bo"]["metrics"]["ppo.source"].startswith(f"bo: study {STUDY} ({path.name})")
    assert rows["train"]["metrics"]["ppo.source"] == rows["bo"]["metrics"]["ppo.source"]

    # the final training used the study's h*, on the env section (PyBullet); the trials ran on MuJoCo
    train = _train_run(first["parent_run_id"])
    _assert_trained_on(train, best)
    assert train.data.params["env.backend"] == "pybullet"
    study_run = [r for r in _children(first["parent_run_id"]) if r.data.tags.get("stage") == "bo"][0]
    trials = _children(study_run.info.run_id)
    assert len(trials) == 2 and {r.data.params["env.backend"] for r in trials} == {"mujoco"}
    # transfer.bo_gaits: the trials trained on the Trot clip alone, the final training on Stand and Trot
    assert {r.data.params["clips"] for r in trials} == {json.dumps([c for c in _clips(train) if "Trot" in c])}
    assert [c.rsplit("/", 1)[-1].split("_")[0] for c in _clips(train)] == ["Stand", "Trot"]
    assert study_run.data.tags["bo.gaits"] == "Trot" and study_run.data.tags["hstar.among"] == "trials"

    # MLflow says where the configuration came from: the train stage's run, the flow's run, the study's run
    parent = client().get_run(first["parent_run_id"])
    expected = source_tags("bo", best)
    assert {"ppo.source.trial", "ppo.source.return", "hstar.learning_rate", "hstar.actor_hidden_dims"} <= set(expected)
    for run in (train, parent, study_run):
        tags = run.data.tags
        assert tags["ppo.source"] == "bo" and tags["ppo.source.study"] == STUDY, run.info.run_id
        assert tags["ppo.source.file"] == str(path)
        assert tags["hstar.learning_rate"] == str(best["ppo"]["learning_rate"])
        assert {k: tags.get(k) for k in expected} == {k: str(v) for k, v in expected.items()}
    if best["trial"] is not None:  # h* was run: its trial is the study's, with that return
        trial = Study.load(path).trials[best["trial"]]
        assert trial.status == "complete" and trial.value == best["value"]

    # a finished study reused by name: no trial runs, the same h* trains (a cache hit, recorded as such)
    reused = transfer_flow("command", [*TINY_COMMAND, f"transfer.ppo_from=study:{STUDY}"], until="train")
    rows = _stages(reused)
    assert rows["bo"]["metrics"]["ran"] == "no trial (read the study file)"
    assert rows["bo"]["metrics"]["ppo.source"].startswith(f"study: study {STUDY}")
    assert len(Study.load(path).trials) == 2
    assert rows["train"]["cached"]
    train = _train_run(reused["parent_run_id"])
    assert train.data.tags["cached"] == "true" and train.data.tags["ppo.source"] == "study"
    assert train.data.tags["ppo.source.file"] == str(path)
    assert client().get_run(reused["parent_run_id"]).data.tags["ppo.source"] == "study"

    # one stage alone (`tiangou stage train`): the configured study is read, not run
    alone = _stages(transfer_flow("command", TINY_COMMAND, only="train"))
    assert alone["bo"]["metrics"]["ran"] == "no trial (read the study file)" and alone["train"]["cached"]
    assert alone["bo"]["metrics"]["ppo.source"].startswith(f"bo: study {STUDY} ({path.name})")

    # rerunning the pipeline resumes the study: the two trials stand, one more runs
    before = [(t.id, t.index, t.value) for t in Study.load(path).trials]
    again = transfer_flow("command", [*TINY_COMMAND, "bo.trials=3"], until="bo")
    assert find_study(STUDY) == path and _stages(again)["bo"]["metrics"]["trials"] == 3
    after = Study.load(path).trials
    assert len(after) == 3 and [(t.id, t.index, t.value) for t in after[:2]] == before


def test_a_study_that_is_missing_or_unfinished_is_a_clear_error():
    from flows.bo import find_study, study_best
    from flows.transfer_bo import bo_stage as _bo
    from flows.transfer_state import RetargetResult, StageMode, TransferState
    from tasks.tracking import tracked_run
    from tiangou.bo import SearchSpace, Study
    from tiangou.config import load_config
    from tiangou.paths import state_dir

    with pytest.raises(ConfigError, match=r"study 'no-such-study': no study file .*no-such-study-<hash>\.json; "
                                          r"study files found there: "):
        find_study("no-such-study")
    with pytest.raises(ConfigError, match=r"study '/nowhere/x\.json': no such study file"):
        find_study("/nowhere/x.json")
    path = state_dir() / "bo" / "unfinished-0123456789abcdef.json"
    study = Study(SearchSpace.from_yaml(), path=path)
    study.suggest_trials(1)  # one pending trial, none completed
    study.fail(study.trials[0].config, "diverged")
    assert find_study("unfinished") == path == find_study(str(path))
    with pytest.raises(ConfigError, match=r"study 'unfinished' \(.*\) has no completed trial \(1 trials: 1 failed"):
        study_best(path)
    # through the transfer flow's bo stage: the setting is named too
    cfg = load_config(None, ["transfer.ppo_from=study:unfinished"])
    with tracked_run("tiangou-test-pipeline", "parent") as parent:
        st = TransferState(experiment="tiangou-test-pipeline", parent_run_id=parent.run_id, preset=None, overrides=[],
                           retarget=RetargetResult(clips=[], rows=[]))
        mode = StageMode(refresh=False, require_cached=False)
        with pytest.raises(ConfigError, match=r"transfer.ppo_from=study:unfinished: study 'unfinished'.*run it first"):
            _bo(cfg, st, mode)
        with pytest.raises(ConfigError, match="study files found there: .*unfinished-0123456789abcdef.json"):
            _bo(load_config(None, ["transfer.ppo_from=study:other"]), st, mode)
        out = _bo(load_config(None, []), st, mode)
        assert out.skipped and out.result["overrides"] == [] and st.ppo_source == {"ppo.source": "baseline"}
        assert st.bo == {"overrides": [], "source": "baseline"}
    assert client().get_run(parent.run_id).data.tags["ppo.source"] == "baseline"


def test_bo_gaits_picks_the_studys_clips_from_the_training_clips():
    """transfer.bo_gaits: the study's clips are the named training gaits' clips, in that order; anything else is an
    error that names the setting."""
    from flows.transfer_bo import study_clips
    from flows.transfer_state import RetargetResult
    from tiangou.config import load_config

    rows = [{"gait": g, "variant": "car-jl", "checks": {}, "clip": f"/c/{g}.parquet", "mlflow_run_id": ""}
            for g in ("Stand", "Trot", "Turn Left")]
    retarget = RetargetResult(clips=[r["clip"] for r in rows], rows=rows)  # type: ignore[typeddict-item]
    assert study_clips(retarget, None) == ["/c/Stand.parquet", "/c/Trot.parquet", "/c/Turn Left.parquet"]
    assert study_clips(retarget, ["Turn Left", "Trot"]) == ["/c/Turn Left.parquet", "/c/Trot.parquet"]
    with pytest.raises(ConfigError, match=r"transfer.bo_gaits: no retargeted clip of Walk \(the retarget stage made "
                                          r"Stand, Trot, Turn Left\)"):
        study_clips(retarget, ["Walk"])
    gaits = "transfer.train_gaits=[Stand, Trot]"
    assert load_config(None, [gaits, "transfer.bo_gaits=[Trot]"]).transfer.bo_gaits == ["Trot"]
    assert load_config(None, [gaits]).transfer.bo_gaits is None
    for value, message in (("[Walk]", r"bo_gaits: Walk not in train_gaits \(Stand, Trot\)"),
                           ("[]", r"bo_gaits: expected null .* or at least one gait"),
                           ("[Trot, Trot]", r"bo_gaits: a gait named twice")):
        with pytest.raises(ConfigError, match=r"transfer: .*" + message):
            load_config(None, [gaits, f"transfer.bo_gaits={value}"])


def test_ppo_keep_holds_named_fields_over_hstar_and_records_them():
    """transfer.ppo_keep: the final training takes h* but for the named fields, which keep the ppo section's values."""
    from flows.transfer_bo import bo_stage as _bo
    from flows.transfer_state import RetargetResult, StageMode, TransferState
    from tasks.tracking import tracked_run
    from tiangou.bo import SearchSpace, Study
    from tiangou.config import load_config
    from tiangou.paths import state_dir

    path = state_dir() / "bo" / "kept-0123456789abcdef.json"
    study = Study(SearchSpace.from_yaml(), path=path)
    (trial,) = study.suggest_trials(1)
    study.observe(trial.config, 10.0)
    study.save()
    base = ["transfer.ppo_from=study:kept", "ppo.gamma=0.99"]
    mode = StageMode(refresh=False, require_cached=False)
    with tracked_run("tiangou-test-pipeline", "parent") as parent:
        def stage(extra):
            st = TransferState(experiment="tiangou-test-pipeline", parent_run_id=parent.run_id, preset=None,
                               overrides=[], retarget=RetargetResult(clips=[], rows=[]))
            out = _bo(load_config(None, base + extra), st, mode)
            return out, st
        whole, st_whole = stage([])
        kept, st_kept = stage(["transfer.ppo_keep=[gamma]"])
    keys = lambda sets: {s.split("=", 1)[0] for s in sets}  # noqa: E731
    assert "ppo.gamma" in keys(whole.result["overrides"]) and "ppo.kept" not in st_whole.ppo_source
    assert keys(kept.result["overrides"]) == keys(whole.result["overrides"]) - {"ppo.gamma"}
    assert st_kept.ppo_source["ppo.kept"] == "gamma 0.99" and kept.metrics["kept over h*"] == "gamma 0.99"
    # the final training's configuration: h*'s values, and the ppo section's gamma
    tuned = load_config(None, base + ["transfer.ppo_keep=[gamma]", *kept.result["overrides"]])
    assert tuned.ppo.gamma == 0.99
    assert tuned.ppo.learning_rate == load_config(None, base + whole.result["overrides"]).ppo.learning_rate
    assert client().get_run(parent.run_id).data.tags["ppo.kept"] == "gamma 0.99"
    with pytest.raises(ConfigError, match=r"transfer.ppo_keep.*unknown PPO field\(s\) gama"):
        load_config(None, ["transfer.ppo_keep=[gama]"])
