# Bayesian optimisation of PPO (section `bo`; paper §III-D, Algorithm 2, §IV-B).
space: search_space.yaml       # Tables I and II: 64,512 configurations
trials: 40                     # trials in all (hierarchical: over its three phases)
mode: full                     # full: Thompson sampling over all 64,512; hierarchical: the paper's phases
objective: train               # train: PPO training + evaluation (average return); synthetic: known test function
workers: 1                     # >1: trials on a Dask LocalCluster of this many single-threaded processes
dask_address: null             # tcp://host:8786: an existing Dask scheduler instead
seed: 0
study: ppo                     # state in <state>/bo/<study>-<hash>.json, rewritten after every trial
resume: true                   # rerunning the same command continues the study
retrain_best: false            # retrain h* with the train flow (its full budget) at the end
gp:
  prior: standardised          # paper: raw returns under N(prior_mean, signal_var) = N(0, 100) (Algorithm 2)
  prior_mean: 0.0
  signal_var: 100.0
  noise_var: 0.01              # σ_n² (latent units: standardised returns with prior=standardised)
  length_scale: 0.5            # encoded units; every factor's axes span [0, 1]
  fit: true                    # type-II maximum likelihood of length scales and noise (scipy)
  refit_every: 5
  min_fit_obs: 5
hierarchical:
  arch_trials: 10              # phase 1: the 21 networks, PPO knobs at the baseline
  ppo_trials: 20               # phase 2: the 3,072 PPO combinations with the best network
  pool_architectures: 4        # phase 3: 4 networks x 7 PPO combinations = the pool of 28
  pool_ppo: 7
synthetic:                     # objective=synthetic only (tests, benchmarks): a known function of the grid
  name: ppo_like
  seed: 0
  noise_sd: 0.05
  work_s: 0.0
  divergence: true
train: {}                      # overrides of the `train` section for every trial (a short budget)
