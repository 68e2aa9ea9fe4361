# The PPO settings that trained the committed command policy (data/policies/command/README.md): BO's h*
# (conf/ppo/command_hstar.yaml, found on the forward Trot clip) with gamma 0.99 in place of its 0.96. At the
# 50 Hz control rate gamma 0.96 looks about 0.5 s ahead, and on the five command clips its trots reached the
# commanded speed and collapsed about 2 s later; 0.99 looks about 2 s ahead (docs/training.md).
# Beyond the paper: Table II's gamma axis stops at 0.96 (conf/search_space.yaml).
# Train with it: `tiangou train --preset command --ppo-file conf/ppo/command_walk.yaml -c ...`.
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
