"""Training end to end into MLflow, resume, and a diverged run as a clean failed trial."""

from __future__ import annotations

import pytest
import torch

from tasks.tracking import client
from tasks.train import train_and_evaluate
from tiangou.errors import TrainingDiverged
from tiangou.learn import EnvConfig, PolicyTrainer, PPOConfig, TrainConfig, make_env


def test_tiny_training_end_to_end_into_mlflow(tiny):
    ppo, train, env = tiny
    out = train_and_evaluate(ppo, train, env, [], _experiment="tiangou-test-train")
    assert out["status"] == "ok" and out["env_steps"] == 32  # 2 iterations of 2 envs x 8 steps
    assert isinstance(out["average_return"], float) and out["average_return"] > 0
    c = client()
    run = c.get_run(out["mlflow_run_id"])
    assert run.info.status == "FINISHED"
    metrics = run.data.metrics
    for key in ("average_return", "eval.average_return", "eval.survival_rate", "eval.joint_rmse_rad",
                "eval.root_position_error_m", "eval.root_orientation_error_rad", "eval.reward_pose",
                "eval.forward_velocity_mps", "eval.reference_forward_velocity_mps", "Loss/value",
                "Loss/learning_rate", "Perf/total_fps"):
        assert key in metrics, key
    assert [m.step for m in c.get_metric_history(run.info.run_id, "Loss/surrogate")] == [0, 1]
    assert run.data.params["ppo.learning_rate"] == "0.001"
    ckpts = {f.path for f in c.list_artifacts(run.info.run_id, "checkpoints")}
    assert {"checkpoints/model_0.pt", "checkpoints/model_2.pt"} <= ckpts
    assert {f.path for f in c.list_artifacts(run.info.run_id)} >= {"learning_curve.json", "eval.json", "config.yaml"}


def test_resume_keeps_learning_rate_and_step_counter(trot_clips, tmp_path):
    ppo = PPOConfig(actor_hidden_dims=[32, 32], critic_hidden_dims=[32, 32], learning_rate=1e-3,
                    schedule="adaptive", desired_kl=1e-6, batch_size=8)  # tiny KL target: the rate must fall
    train = TrainConfig(num_envs=2, num_steps_per_env=8, total_env_steps=48)
    env_cfg = EnvConfig()
    env = make_env(env_cfg, trot_clips, 2, seed=0)
    first = PolicyTrainer(env, ppo, train, log_dir=str(tmp_path))
    first.learn(2)
    lr_after = first.learning_rate
    assert lr_after < 1e-3  # the adaptive schedule moved it
    path = first.save(str(tmp_path / "model_2.pt"))
    env.close()

    env = make_env(env_cfg, trot_clips, 2, seed=1)
    resumed = PolicyTrainer(env, ppo, train, log_dir=str(tmp_path))
    assert resumed.learning_rate == 1e-3
    resumed.load(path)
    assert resumed.learning_rate == pytest.approx(lr_after)
    assert resumed.runner.alg.optimizer.param_groups[0]["lr"] == pytest.approx(lr_after)
    assert (resumed.iteration, resumed.env_steps) == (2, 32)
    for a, b in zip(first.policy.state_dict().values(), resumed.policy.state_dict().values(), strict=True):
        assert torch.equal(a, b)
    stats = resumed.learn(1)
    assert stats[0].iteration == 2 and stats[0].env_steps == 48 and resumed.iteration == 3
    env.close()


def test_nan_stops_training_with_training_diverged(trot_clips):
    env = make_env(EnvConfig(), trot_clips, 2, seed=0)
    try:
        trainer = PolicyTrainer(env, PPOConfig(actor_hidden_dims=[32, 32], critic_hidden_dims=[32, 32]),
                                TrainConfig(num_envs=2, num_steps_per_env=4))
        with torch.no_grad():
            trainer.policy.mlp[0].weight[0, 0] = float("nan")
        with pytest.raises(TrainingDiverged, match="NaN in actions at iteration 0"):
            trainer.learn(1)
    finally:
        env.close()


def test_diverged_trial_is_a_clean_failure(tiny):
    ppo, train, env = tiny
    ppo = {**ppo, "learning_rate": 1e30}  # Adam steps of ~1e30: actions overflow on the next rollout
    out = train_and_evaluate(ppo, train, env, [], _experiment="tiangou-test-train")
    assert out["status"] == "failed" and out["average_return"] is None
    assert "inf" in out["reason"] or "NaN" in out["reason"]
    run = client().get_run(out["mlflow_run_id"])
    assert run.info.status == "FAILED"
    assert run.data.tags["error"].startswith("TrainingDiverged")
