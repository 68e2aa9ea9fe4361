# `tiangou compare`: policy architectures trained side by side on the same clips, budget and seeds
# (paper §IV-B, Figs. 9-10, §IV-D). A variant is a set of `ppo` overrides on top of the resolved ppo section.
archs: [baseline, bo, ddpm, transformer]
variants:
  baseline: {}                                  # Tables I/II as configured
  bo:                                           # Table III's changes from the baseline (the rest is equal)
    actor_hidden_dims: [512, 256]
    critic_hidden_dims: [512, 256]
    clip_param: 0.1
    batch_size: 128
  ddpm: {arch: ddpm}                            # ppo.ddpm settings apply
  transformer: {arch: transformer}              # ppo.transformer settings apply
bo_config: null          # a study's best_config.json (tiangou bo) or a ppo YAML, replacing the bo variant
total_env_steps: null    # budget per variant; null: train.total_env_steps (--steps)
seeds: [0]               # every variant trains once per seed (train.seed)
reference: baseline      # cost ratios are relative to this variant
tail: 0.25               # the last 25 % of iterations give "final" return/loss and their fluctuation
export: true             # TorchScript + ONNX + deploy bundle, registered as <train.register_name>-<variant>
