"""The ``bo`` configuration section (defaults in ``conf/bo.yaml``)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from tiangou.config import Section

#: where h* is looked for (BOConfig.hstar, :func:`tiangou.bo.answer.best_index`)
HStarAmong = Literal["grid", "trials"]


class GPConfig(Section):
    """Surrogate model: RBF product kernel, noise, prior (Algorithm 2 or standardised outputs)."""

    prior: Literal["paper", "standardised"] = Field(
        "standardised", description="paper: raw returns with prior N(prior_mean, signal_var); standardised: (y-ȳ)/sd(y)")
    prior_mean: float = Field(0.0, description="prior mean of the average return (paper prior)")
    signal_var: float = Field(100.0, gt=0, description="prior variance s² (Algorithm 2: 100; 1 when standardised)")
    noise_var: float = Field(0.01, gt=0, description="observation noise σ_n² of an average return, latent units")
    length_scale: float | dict[str, float] = Field(
        0.5, description="RBF length scale in encoded units (axes span [0, 1]); one value or one per factor")
    kernel: Literal["rbf", "matern52"] = Field(
        "matern52", description="per-factor kernel: rbf (the paper's) or matern52 (product of per-factor Matérn-5/2)")
    fit: bool = Field(True, description="fit length scales and noise by marginal likelihood (scipy)")
    hyperprior: Literal["none", "dim_scaled"] = Field(
        "none", description="none: maximum likelihood; dim_scaled: MAP under log-normal length scales "
        "(median ∝ √D) and noise (tiangou.bo.fit)")
    noise_floor: float = Field(1e-4, gt=0, description="smallest fitted noise variance (latent units)")
    refit_every: int = Field(5, ge=1, description="refit after every this many observations")
    refit_growth: float = Field(0.05, ge=0, description="and not before the data grew by this fraction "
                                "since the last refit (0: every refit_every; the default refits every 50 at n = 1000)")
    fit_restarts: int = Field(2, ge=0, description="random starts of each refit besides the last solution ...")
    fit_restarts_below: int = Field(100, ge=0, description="... while fewer observations than this (then warm starts only)")
    fit_max_obs: int = Field(300, ge=10, description="fit on a random subset of this many observations above it")
    min_fit_obs: int = Field(5, ge=2, description="no fitting below this many observations")
    acquisition: Literal["thompson", "thompson_tr", "logei"] = Field(
        "thompson_tr", description="thompson (the paper's), thompson_tr (Thompson in a Hamming trust region "
        "around the incumbent) or logei (log expected improvement); tiangou.bo.acquisition")
    init_trials: int = Field(6, ge=0, description="trials of the initial design before the acquisition takes over")
    init_design: Literal["thompson", "random", "latin"] = Field(
        "latin", description="the initial trials: thompson (prior draws, Algorithm 2), random, or latin "
        "(every factor's levels equally often)")
    tr_radius: int = Field(2, ge=1, description="thompson_tr: initial radius (factors that may differ from the incumbent)")
    tr_success: int = Field(3, ge=1, description="thompson_tr: improvements in a row that widen the radius")
    tr_failure: int = Field(3, ge=1, description="thompson_tr: trials without improvement that narrow it")
    ei_candidates: int = Field(1024, ge=1, description="logei: top points by posterior mean in the candidate set")
    ei_random: int = Field(1024, ge=0, description="logei: random points in the candidate set")


class HierarchicalConfig(Section):
    """The paper's hierarchical mode: architecture, then PPO knobs, then a narrowed pool."""

    arch_trials: int = Field(10, ge=1, description="phase 1: trials over the 21 networks, PPO knobs at baseline")
    ppo_trials: int = Field(20, ge=1, description="phase 2: trials over the PPO knobs with the best network")
    pool_architectures: int = Field(4, ge=1, description="pool: this many best networks ...")
    pool_ppo: int = Field(7, ge=1, description="... times this many best PPO combinations (4 × 7 = 28)")


class SyntheticConfig(Section):
    """The synthetic objective (a known function of the grid; for tests and benchmarks only)."""

    name: Literal["ppo_like", "gp_sample", "bumps", "branin", "hartmann6", "levy"] = "ppo_like"
    seed: int = 0
    noise_sd: float = Field(0.05, ge=0, description="sd of the Gaussian noise on each evaluation")
    work_s: float = Field(0.0, ge=0, description="CPU time each evaluation burns [s] (throughput benchmarks)")
    divergence: bool = Field(True, description="the most aggressive corner (lr 5e-4, clip 0.4) returns NaN")


class BOConfig(Section):
    """Bayesian optimisation of PPO (paper §III-D, Algorithm 2)."""

    space: str = Field("search_space.yaml", description="search-space file (relative to conf/)")
    trials: int = Field(40, ge=1, description="trials in all (hierarchical: over the three phases)")
    mode: Literal["full", "hierarchical"] = "full"
    objective: str = Field("train", description="'train' (PPO training + evaluation) or 'synthetic'")
    workers: int = Field(1, ge=1, description="parallel trials (>1: a Dask LocalCluster)")
    dask_address: str | None = Field(None, description="tcp://host:port of an existing Dask scheduler")
    seed: int = 0
    study: str = Field("ppo", description="study name; its state file is <state>/bo/<name>-<config hash>.json")
    resume: bool = Field(True, description="continue a study with the same name and configuration")
    retrain_best: bool = Field(False, description="retrain h* to convergence with the train flow at the end")
    gp: GPConfig = Field(default_factory=GPConfig)
    hierarchical: HierarchicalConfig = Field(default_factory=HierarchicalConfig)
    synthetic: SyntheticConfig = Field(default_factory=SyntheticConfig)
    train: dict[str, Any] = Field(default_factory=dict,
                                  description="overrides of the train section for every trial (e.g. a short budget)")
    env: dict[str, Any] = Field(default_factory=dict, description=(
        "overrides of the env section for every trial, merged key by key (e.g. {backend: mujoco}: trials on "
        "MuJoCo, the final training on the env section as it is)"))
    cost: Literal["none", "wall_budget", "per_second"] = Field("none", description=(
        "what a trial's cost does to the objective (objective train only). none: each trial trains "
        "train.total_env_steps (with bo.train) and its value is the average return; wall_budget: each trial "
        "trains for bo.wall_budget_s wall-clock seconds instead of an env-step count (the iteration under way "
        "finishes), then is evaluated; per_second: the value is the average return's gain over the untrained "
        "policy divided by the training's wall seconds (the untrained policy is evaluated too)"))
    wall_budget_s: float = Field(300.0, gt=0, description="cost wall_budget: training seconds per trial")
    hstar: HStarAmong = Field("grid", description=(
        "where h* (the configuration the final training takes: the highest posterior mean) is looked for. grid: "
        "every candidate, Algorithm 2 step 8 as printed, so h* may be a configuration no trial ran (the GP's "
        "extrapolation); trials: the configurations completed trials ran (beyond the paper). A reading of the "
        "finished study: it does not change the trials or the study's file"))
    clip_reduce: Literal["mean", "min"] = Field("mean", description=(
        "how a trial's evaluation over several clips becomes its value (objective train only). mean: the "
        "average return over all evaluation episodes, as the paper's y; min: the lowest of the clips' average "
        "returns, so a configuration scores by the command it learns worst (beyond the paper: with a Stand clip, "
        "whose episodes last, the mean favours configurations that learn to stand). Not with cost per_second"))
