"""Training end to end into MLflow, resume, and a diverged run as a clean failed trial."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from tasks.tracking import client
from tasks.train import train_and_evaluate
from tiangou.errors import TrainingDiverged
from tiangou.learn import (
    EnvConfig,
    PolicyTrainer,
    PPOConfig,
    TrainConfig,
    evaluate_checkpoint,
    evaluate_policy,
    load_actor,
    make_env,
)


class RandomPolicy(torch.nn.Module):
    """N(0, 1) actions (0.25 rad offsets from the reference pose) from a seeded generator."""

    def __init__(self, seed: int = 0):
        super().__init__()
        self.gen = torch.Generator().manual_seed(seed)

    def forward(self, obs):
        return torch.randn(obs["policy"].shape[0], 12, generator=self.gen)


def test_tiny_training_end_to_end_into_mlflow(tiny, trot_clips):
    ppo, train, env = tiny
    out = train_and_evaluate(ppo, train, env, [], _experiment="tiangou-test-train")
    assert out["status"] == "ok" and out["env_steps"] == 32  # 2 iterations of 2 envs x 8 steps
    p, t, e = PPOConfig(**ppo), TrainConfig(**train), EnvConfig(**env)
    checkpoint = Path(out["checkpoint"])
    assert checkpoint.name == "model_2.pt"

    # the reported return is the deterministic evaluation of the final checkpoint: it reproduces
    final = evaluate_checkpoint(str(checkpoint), p, t, e, trot_clips)
    assert out["average_return"] == pytest.approx(float(np.mean(final.returns)), rel=1e-9)
    # Eq. 13 per step is Σ w_j kernel_j ≤ Σ w_j = 1: each episode's return is its length times the
    # weighted mean kernels, so at most its length (≤ eval_max_steps)
    w = e.reward
    weights = {"pose": w.w_pose, "velocity": w.w_velocity, "root_pose": w.w_root_pose,
               "root_velocity": w.w_root_velocity}
    assert sum(weights.values()) == pytest.approx(1.0)
    for i, (ret, length) in enumerate(zip(final.returns, final.lengths, strict=True)):
        assert 1 <= length <= t.eval_max_steps
        assert ret == pytest.approx(length * sum(wj * final.terms[k][i] for k, wj in weights.items()), rel=1e-6)
        assert ret < length
    # ... and well above a random policy's on the same starts (same seed), far from the ceiling
    rand = evaluate_policy(RandomPolicy(0), trot_clips, e, t.eval_episodes, seed=t.seed, max_steps=t.eval_max_steps)
    assert np.mean(rand.returns) + 0.5 < out["average_return"] < t.eval_max_steps

    # training moved every actor layer, and the evaluation used those weights, not the untrained ones
    untrained, trained = (load_actor(str(checkpoint.with_name(n)), p).state_dict() for n in ("model_0.pt", "model_2.pt"))
    for key in (k for k in trained if k.startswith("mlp.")):
        assert not torch.equal(untrained[key], trained[key]), key
        assert torch.isfinite(trained[key]).all(), key
    before = evaluate_checkpoint(str(checkpoint.with_name("model_0.pt")), p, t, e, trot_clips)
    assert abs(float(np.mean(before.returns)) - out["average_return"]) > 1e-6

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
    for key in ("Loss/surrogate", "Loss/value", "Loss/entropy"):
        history = c.get_metric_history(run.info.run_id, key)
        assert len(history) == 2 and all(math.isfinite(m.value) for m in history), (key, history)
    assert metrics["eval.average_return"] == pytest.approx(out["average_return"])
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


class ZeroPolicy(torch.nn.Module):
    """Zero actions: the reference pose plus the gravity offset, held under PD."""

    def forward(self, obs):
        return torch.zeros(obs["policy"].shape[0], 12)


def test_the_evaluation_reports_every_clip_against_its_command(tiangou_spec):
    from tiangou.sim.reference import synthetic_trot_clip

    stand = synthetic_trot_clip(tiangou_spec, seconds=1.5, fps=50.0, speed=0.0)
    trot = synthetic_trot_clip(tiangou_spec, seconds=1.5, fps=50.0, speed=0.6)
    env = EnvConfig(episode_seconds=0.6)
    result = evaluate_policy(ZeroPolicy(), [stand, trot], env, episodes=5, seed=0)
    assert result.clip == ["trot (0)", "trot (1)", "trot (0)", "trot (1)", "trot (0)"]  # round robin over clips
    per = result.per_clip()
    assert per["trot (0)"]["episodes"] == 3 and per["trot (1)"]["episodes"] == 2
    assert per["trot (0)"]["command_forward_mps"] == pytest.approx(0.0, abs=0.02)
    assert per["trot (1)"]["command_forward_mps"] == pytest.approx(0.6, abs=0.05)
    assert per["trot (1)"]["forward_mps"] > per["trot (0)"]["forward_mps"] + 0.2  # RSI at speed, then held
    metrics = result.metrics()
    assert metrics["clip.trot__1_.command_forward_mps"] == pytest.approx(per["trot (1)"]["command_forward_mps"])
    from tiangou.learn.evaluate import per_clip_from_metrics

    assert per_clip_from_metrics(metrics)["trot__1_"]["survival"] == per["trot (1)"]["survival"]
    # one average over clips is what the paired comparison (BO's y) still reads
    assert metrics["average_return"] == pytest.approx(float(np.mean(result.returns)))
