"""BO with the real train objective: two tiny trials, then h* retrained by the train flow."""

from __future__ import annotations

from tasks.tracking import client

TINY = ["bo.trials=2", "bo.retrain_best=true", "bo.objective=train", "bo.study=retrain-test", "bo.resume=false",
        "bo.train.total_env_steps=32", "bo.train.num_envs=2", "bo.train.eval_episodes=2", "bo.train.eval_max_steps=10",
        "train.num_envs=2", "train.num_steps_per_env=8", "train.total_env_steps=32", "train.eval_episodes=2",
        "train.eval_max_steps=10", "train.save_interval=1"]


def test_best_config_is_retrained():
    from flows.bo import run_bo

    summary = run_bo("quick", TINY)
    assert summary["complete"] == 2 and summary["failed"] == 0
    best = summary["best"]
    retrain = client().get_run(summary["retrain"]["parent_run_id"])
    assert retrain.info.status == "FINISHED"
    assert retrain.data.params["ppo.activation"] == best["activation"]
    assert retrain.data.params["ppo.actor_hidden_dims"] == str(list(best["actor_hidden"]))
    assert "average_return" in retrain.data.metrics
