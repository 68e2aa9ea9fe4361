# h*: the best configuration a BO study found on the command preset's forward Trot clip (2e5 env steps per
# trial; return 406.9 against 41.3 for the baseline, survival 1.00, 0.80 m/s of a 0.79 m/s reference).
# Per env step it moves the parameters about 30x more than the baseline (lr 5e-5 x 3 epochs x 48 mini-batches).
# Train with it: `tiangou train --preset command --ppo-file conf/ppo/command_hstar.yaml`; the transfer flow's
# bo stage finds (or reuses) its own study's best instead (README, "The paper's pipeline").
activation: relu
actor_hidden_dims: [1024, 1024]
critic_hidden_dims: [1024, 1024]
learning_rate: 5.0e-5
schedule: fixed
desired_kl: 0.01
clip_param: 0.4
num_learning_epochs: 3
batch_size: 32
gamma: 0.96
lam: 0.94
entropy_coef: 0.0
value_loss_coef: 1.0
max_grad_norm: 1.0
init_noise_std: 0.5
