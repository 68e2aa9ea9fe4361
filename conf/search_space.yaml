# Search space of the Bayesian optimisation (paper Tables I and II).
# 3 activations x 7 layer sizes (actor and critic alike) = 21 network configurations,
# x 4 learning rates x 4 clips x 3 epochs x 4 batch sizes x 4 gammas x 4 lambdas = 3,072 PPO combinations,
# = 64,512 configurations in all.
#
# kind (how a factor is encoded for the GP kernel, every encoded axis normalised to [0, 1]):
#   categorical  one-hot (every pair of distinct values is equally far apart)
#   ordinal      the value itself
#   log          log10 of the value (learning rates)
#   log2         log2 of the value (batch sizes)
#   widths       log2 of each layer's width (hidden layer sizes)
# fields: the training-config keys that take this factor's value (default: the factor's name).
factors:
  - name: activation
    kind: categorical
    values: [tanh, relu, elu]
  - name: hidden
    kind: widths
    values: [[256, 256], [512, 256], [256, 512], [512, 512], [1024, 512], [512, 1024], [1024, 1024]]
    fields: [actor_hidden, critic_hidden]
  - name: learning_rate
    kind: log
    values: [5.0e-4, 1.0e-5, 5.0e-5, 1.0e-4]
  - name: clip
    kind: ordinal
    values: [0.1, 0.2, 0.3, 0.4]
  - name: epochs
    kind: ordinal
    values: [1, 2, 3]
  - name: batch_size
    kind: log2
    values: [32, 64, 128, 256]
  - name: gamma
    kind: ordinal
    values: [0.93, 0.94, 0.95, 0.96]
  - name: lam
    kind: ordinal
    values: [0.93, 0.94, 0.95, 0.96]
# Baseline column of Tables I and II (the fixed PPO knobs of the hierarchical mode's first phase).
baseline:
  activation: relu
  hidden: [512, 512]
  learning_rate: 1.0e-5
  clip: 0.2
  epochs: 1
  batch_size: 64
  gamma: 0.95
  lam: 0.95
# The network factors (searched first in the hierarchical mode); the rest are the PPO knobs.
architecture: [activation, hidden]
