"""Tiny overrides that keep the whole transfer flow to seconds per stage in tests."""

from __future__ import annotations

#: the quick preset shrunk further: one gait of MPC source, 2 ablation cells, a 2-iteration training
TINY_TRANSFER = [
    "transfer.train_gaits=[Trot]",
    "retarget.ablation.gaits=[Trot]",
    "retarget.ablation.variants=[ik, car-jl]",
    "ppo.actor_hidden_dims=[32, 32]",
    "ppo.critic_hidden_dims=[32, 32]",
    "ppo.batch_size=8",
    "ppo.num_learning_epochs=1",
    "train.num_envs=2",
    "train.num_steps_per_env=8",
    "train.total_env_steps=32",
    "train.save_interval=1",
    "train.eval_episodes=2",
    "train.eval_max_steps=10",
    # the policy evaluation at its smallest: a 1 s start, two 0.5 s segments, no Go1, mobility, robustness or switch walks
    "evaluate.sequence=[{name: forward, seconds: 0.5, vx: 0.9}, {name: stand, seconds: 0.5}]",
    "evaluate.start_s=1.0",
    "evaluate.settle_s=0.2",
    "evaluate.go1=false",
    "evaluate.mobility.enabled=false",
    "evaluate.robustness.enabled=false",
    "evaluate.switches.enabled=false",
]


def tiny_cli_args() -> list[str]:
    """TINY_TRANSFER as repeated ``--set`` options."""
    return [a for s in TINY_TRANSFER for a in ("--set", s)]
