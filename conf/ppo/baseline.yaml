# PPO imitation training: the baseline of the paper's Tables I and II (section `ppo`).
# Batch size is read as batch_reading says (tiangou/learn/rsl_config.py): samples (the default) makes it the
# mini-batch size, rsl-rl gets num_mini_batches = num_envs * num_steps_per_env / batch_size (rounded to the nearest
# integer); minibatches makes it the number of mini-batches per update.
activation: relu
actor_hidden_dims: [512, 512]
critic_hidden_dims: [512, 512]
learning_rate: 1.0e-5
schedule: fixed          # the paper tunes the rate; `adaptive` is rsl-rl's KL-driven schedule
desired_kl: 0.01         # used by the adaptive schedule only
clip_param: 0.2
num_learning_epochs: 1
batch_size: 64
batch_reading: samples   # samples: samples per mini-batch | minibatches: mini-batches per update (the paper does not say)
gamma: 0.95
lam: 0.95
# not in the paper's tables: rsl-rl settings held fixed
entropy_coef: 0.0
value_loss_coef: 1.0
max_grad_norm: 1.0
init_noise_std: 0.5      # initial action std, in units of env.action_scale radians
obs_normalization: true
# The actor-critic architecture (tiangou/learn/models.py; `tiangou compare` trains them side by side):
#   mlp          the paper's baseline and BO networks (actor_hidden_dims / critic_hidden_dims)
#   ddpm         a DDPM actor: K reverse steps of a denoiser MLP (actor_hidden_dims), Gaussian last step; MLP critic
#   transformer  Transformer actor and critic over the last `history` policy observations
arch: mlp
ddpm:
  steps: 10              # K denoising steps per action (K denoiser passes forward, K backward)
  schedule: cosine       # cosine | linear (Ho et al., rescaled to K steps)
  embedding_dim: 16      # sinusoidal step embedding
transformer:
  history: 8             # H observations attended over (0.16 s at 50 Hz); the robot agent keeps the same window
  d_model: 64
  heads: 4
  layers: 2
  ff_dim: 128
  pooling: last          # last: the newest observation's token; mean: all tokens
