# The command preset's walking recipe in one training (docs/training.md, "The committed recipe in one training"):
# `tiangou run transfer --preset command_walk`. The command preset (its clips, reward, terminations, switches,
# starts, randomisation, pick and evaluation) with four changes, each measured there:
# - the PPO configuration is the ppo section below, not a BO study's: BO's h* found on the forward Trot clip
#   (conf/ppo/command_hstar.yaml) with gamma 0.99 in place of its 0.96, i.e. conf/ppo/command_walk.yaml, the
#   configuration of the committed policy (data/policies/command/). The flow records it as ppo.source=baseline
#   (the ppo section as it is); the study that found h* is not in the repository, and the studies that are
#   (docs/bo-study-command-*.json) have h*s that did not walk;
# - 128 envs over 2 workers (3,072-sample rollouts), 1.6M env steps;
# - no payload (with the preset's 0-11.1 kg payload from the first step no checkpoint walked);
# - the pick walks every 20th checkpoint from 200 (walking checkpoints are isolated: 1 of 18 tracked every
#   segment, iteration 500).
# Measured from a cold cache at seed 0: 59:21 with other work on the 2 cores; iteration 500 picked and promoted
# (through the agent: survival 1.00, tracking error 0.094 in PyBullet, 0.151 in MuJoCo; 40 kg not carried).
extends: command
transfer:
  ppo_from: baseline
  pick: {every: 20, start: 200}
env:
  randomization: {payload_kg: [0.0, 0.0]}
ppo:                   # = conf/ppo/command_walk.yaml (tests/test_config.py holds them equal)
  activation: relu
  actor_hidden_dims: [1024, 1024]
  critic_hidden_dims: [1024, 1024]
  learning_rate: 5.0e-5
  schedule: fixed
  desired_kl: 0.01
  clip_param: 0.4
  num_learning_epochs: 3
  batch_size: 32
  gamma: 0.99
  lam: 0.94
  entropy_coef: 0.0
  value_loss_coef: 1.0
  max_grad_norm: 1.0
  init_noise_std: 0.5
train: {num_envs: 128, workers: 2, total_env_steps: 1600000}
