"""The payload curriculum (``env.randomization.payload_from_env_steps``): the trainer opens the env's payload
range by its env-step count, in the workers too, and a resumed run takes it up where its checkpoint left it."""

from __future__ import annotations

from tiangou.learn import EnvConfig, PolicyTrainer, PPOConfig, TrainConfig, make_env

PPO = PPOConfig(actor_hidden_dims=[32, 32], critic_hidden_dims=[32, 32], batch_size=8, num_learning_epochs=1)
ROLLOUT = 4 * 8  # num_envs × num_steps_per_env: the env steps of one iteration


def _env_cfg(**curriculum) -> EnvConfig:
    return EnvConfig.model_validate({"randomization": {"enabled": True, "payload_kg": [0.0, 20.0], **curriculum}})


def _trainer(trot_clips, cfg: EnvConfig, workers: int, log_dir) -> PolicyTrainer:
    env = make_env(cfg, trot_clips, 4, seed=0, workers=workers)
    return PolicyTrainer(env, PPO, TrainConfig(num_envs=4, num_steps_per_env=8, total_env_steps=10 * ROLLOUT,
                                               workers=workers), log_dir=str(log_dir))


def test_the_trainer_opens_the_payload_in_the_workers_at_its_step(trot_clips, tmp_path):
    trainer = _trainer(trot_clips, _env_cfg(payload_from_env_steps=ROLLOUT, payload_ramp_env_steps=2 * ROLLOUT),
                       2, tmp_path / "a")
    env = trainer.env
    try:
        assert env.payload_fraction == 0.0  # a new env starts at the curriculum's first step
        seen = []
        trainer.learn(4, on_iteration=lambda s: seen.append(env.payload_fraction))
        assert seen == [0.0, 0.0, 0.5, 1.0]  # set before each iteration's rollout, from the steps done before it
        assert env._pool is not None and env._pool.set_payload_fraction(env.payload_fraction) == [1.0, 1.0]
    finally:
        trainer.close()
        env.close()


def test_a_resumed_run_takes_the_curriculum_up_from_its_checkpoint(trot_clips, tmp_path):
    cfg = _env_cfg(payload_from_env_steps=2 * ROLLOUT)
    first = _trainer(trot_clips, cfg, 1, tmp_path / "a")
    first.learn(2)
    assert first.env.payload_fraction == 0.0
    path = first.save(str(tmp_path / "model_2.pt"))
    first.close()
    first.env.close()
    resumed = _trainer(trot_clips, cfg, 1, tmp_path / "b")
    try:
        resumed.load(path)
        assert resumed.env.payload_fraction == 0.0
        resumed.learn(1)
        assert resumed.env.payload_fraction == 1.0 and resumed.env._batch.payload_fraction == 1.0
    finally:
        resumed.close()
        resumed.env.close()


def test_without_a_curriculum_the_trainer_leaves_the_env_alone(trot_clips, tmp_path):
    trainer = _trainer(trot_clips, _env_cfg(), 1, tmp_path / "a")
    try:
        trainer.env.payload_fraction = 0.25  # someone else's setting (an experiment's), not the trainer's
        trainer.learn(1)
        assert trainer.env.payload_fraction == 0.25
    finally:
        trainer.close()
        trainer.env.close()


def test_the_curriculum_stage_is_in_the_episode_log(trot_clips):
    """rsl-rl's logger writes the env's episode log per iteration: the stage shows as a training metric."""
    import torch

    for curriculum, expected in (({"payload_from_env_steps": 100}, {"Curriculum/payload_fraction": 0.0}), ({}, {})):
        cfg = _env_cfg(**curriculum).model_copy(update={"episode_seconds": 0.1})  # 5 control steps: a time-out
        env = make_env(cfg, trot_clips, 2, seed=0)
        try:
            logs = [env.step(torch.zeros(2, 12))[3]["log"] for _ in range(6)]
            ended = [log for log in logs if log]
            assert ended, "no episode ended in 6 steps of 0.1 s episodes"
            assert all({k: v for k, v in log.items() if k.startswith("Curriculum/")} == expected for log in ended)
        finally:
            env.close()
