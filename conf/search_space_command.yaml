# Search space of the command preset's study: the paper's Tables I and II with one change, beyond the paper.
# gamma is held at 0.99 instead of searched over Table II's 0.93-0.96. At the 50 Hz control rate, 0.93-0.96 look
# 0.3-0.5 s ahead; a policy under the joystick must look past the 2-5 s between command switches, and h* with
# gamma 0.96 trots to the commanded speed and collapses about 2 s later (docs/training.md). A study of 1e5 env
# steps per trial would still prefer the short horizon, which learns the first steps fastest, so the factor is
# fixed rather than widened. 3 x 7 x 4 x 4 x 3 x 4 x 1 x 4 = 16,128 configurations.
# Kinds and fields as in search_space.yaml.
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
    values: [0.99]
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
  gamma: 0.99
  lam: 0.95
# The network factors (searched first in the hierarchical mode); the rest are the PPO knobs.
architecture: [activation, hidden]
