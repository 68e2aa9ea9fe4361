# Bayesian optimisation of PPO (section `bo`; paper §III-D, Algorithm 2, §IV-B).
space: search_space.yaml       # Tables I and II: 64,512 configurations
trials: 40                     # trials in all (hierarchical: over its three phases)
mode: full                     # full: all 64,512 candidates; hierarchical: the paper's phases
objective: train               # train: PPO training + evaluation (average return); synthetic: known test function
workers: 1                     # >1: trials on a Dask LocalCluster of this many single-threaded processes
dask_address: null             # tcp://host:8786: an existing Dask scheduler instead
seed: 0
study: ppo                     # state in <state>/bo/<study>-<hash>.json, rewritten after every trial
resume: true                   # rerunning the same command continues the study
retrain_best: false            # retrain h* with the train flow (its full budget) at the end
gp:                            # the defaults won bench/bench_bo.py (README "Bayesian optimisation"); the paper's:
                               #   kernel: rbf, acquisition: thompson, init_design: thompson
  prior: standardised          # paper: raw returns under N(prior_mean, signal_var) = N(0, 100) (Algorithm 2)
  prior_mean: 0.0
  signal_var: 100.0
  noise_var: 0.01              # σ_n² (latent units: standardised returns with prior=standardised)
  length_scale: 0.5            # encoded units; every factor's axes span [0, 1]
  kernel: matern52             # rbf (the paper's) | matern52: product of per-factor Matérn-5/2
  fit: true                    # type-II maximum likelihood (or MAP) of length scales and noise (scipy)
  hyperprior: none             # none: maximum likelihood | dim_scaled: log-normal length scales, median ∝ √D
  noise_floor: 1.0e-4          # smallest fitted noise variance (latent units)
  refit_every: 5
  refit_growth: 0.05           # and only once the data grew 5 % since the last refit (every 50 at n = 1000)
  fit_restarts: 2              # random starts of a refit besides the last solution, below fit_restarts_below obs.
  fit_restarts_below: 100
  fit_max_obs: 300             # fit on a random subset of this many above it
  min_fit_obs: 5
  acquisition: thompson_tr     # thompson (paper: argmax of a draw over all) | thompson_tr: in a Hamming trust
                               # region around the incumbent | logei: log expected improvement
  init_trials: 6               # the initial design's trials before the acquisition takes over
  init_design: latin           # thompson (prior draws) | random | latin (every factor's levels equally often)
  tr_radius: 2                 # thompson_tr: factors that may differ from the incumbent (starting value)
  tr_success: 3                # improvements in a row that widen it by one
  tr_failure: 3                # trials without improvement that narrow it by one (at 1: back to tr_radius)
  ei_candidates: 1024          # logei: candidate set = top points by posterior mean + neighbours + random
  ei_random: 1024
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
env: {}                        # overrides of the `env` section for every trial, merged key by key (e.g. {backend: mujoco});
                               #   the final training keeps the env section as it is
cost: none                     # none: a trial trains train.total_env_steps, its value is the average return
                               # wall_budget: a trial trains for wall_budget_s wall-clock seconds instead, then is evaluated
                               # per_second: value = (average return - the untrained policy's) / the PPO loop's wall seconds
wall_budget_s: 300.0           # cost wall_budget only: training seconds per trial
hstar: grid                    # where h* is looked for: grid (every candidate, Algorithm 2 step 8) | trials (only the
                               # configurations completed trials ran; beyond the paper). Not part of the study's file
clip_reduce: mean              # mean: a trial's value is the average return over its evaluation episodes (the paper's y)
                               # min: the lowest of the clips' average returns (beyond the paper; not with per_second)
# At their defaults env, cost, wall_budget_s and clip_reduce leave the study's file name as it was before they existed.
