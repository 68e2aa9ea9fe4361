# The command preset trained on a fixed PPO configuration instead of a BO study's h*:
# `tiangou run transfer --preset command_walk`. The ppo section below is conf/ppo/command_walk.yaml, the
# configuration of the committed policy (data/policies/command/): BO's h* found on the forward Trot clip by a study
# that is not in the repository (conf/ppo/command_hstar.yaml), with gamma 0.99 in place of its 0.96. The flow
# records it as ppo.source=baseline (the ppo section as it is). Everything else is the command preset's: its clips,
# reward, terminations, switches, starts, randomisation, budget (128 envs over 2 workers, 1.6M env steps, no
# payload) and pick (every 20th checkpoint from 200).
# Measured from a cold cache at seed 0 (docs/training.md, "The committed recipe in one training"): 59:21 with other
# work on the 2 cores; iteration 500 picked and promoted (through the agent: survival 1.00, tracking error 0.094 in
# PyBullet, 0.151 in MuJoCo; 40 kg not carried).
extends: command
transfer: {ppo_from: baseline}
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
