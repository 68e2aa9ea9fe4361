# The optimum found by Bayesian optimisation, the paper's Table III (use with --set or as a BO result).
# Train with it: `tiangou train --ppo-file conf/ppo/paper_optimum.yaml`, or pass the differing keys:
#   tiangou train --set ppo.actor_hidden_dims=[512,256] --set ppo.critic_hidden_dims=[512,256] \
#                 --set ppo.clip_param=0.1 --set ppo.batch_size=128

activation: relu
actor_hidden_dims: [512, 256]
critic_hidden_dims: [512, 256]
learning_rate: 1.0e-5
schedule: fixed
desired_kl: 0.01
clip_param: 0.1
num_learning_epochs: 1
batch_size: 128
gamma: 0.95
lam: 0.95
entropy_coef: 0.0
value_loss_coef: 1.0
max_grad_norm: 1.0
init_noise_std: 0.5
obs_normalization: true
