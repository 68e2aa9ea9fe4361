"""Training throughput (env steps per second including PPO updates) against env-only throughput.

Both loops use the same :class:`tiangou.sim.TiangouVecEnv` (same envs, same clip, workers=1):

- env only: ``env.step`` with actions of the untrained actor (inference only, no storage, no update);
- training: :class:`tiangou.learn.PolicyTrainer` iterations (act, step, store, GAE, PPO update,
  normaliser update, NaN checks, rsl-rl's logger bookkeeping; no writer).

The ratio training / env-only is the share of time spent simulating (goal: ≥ 0.6). Rates are given
per CPU second of this process (``time.process_time``, all torch threads included), so other load
on a shared machine does not skew the ratio, and per wall second.

    .venv/bin/python bench/bench_train.py                     # quick preset sizes, ~1-2 min
    .venv/bin/python bench/bench_train.py --preset paper --iterations 2
    .venv/bin/python bench/bench_train.py --threads 2    # torch's default threads: see train.torch_threads
"""

from __future__ import annotations

import argparse
import time

import torch
from tensordict import TensorDict

from tiangou.config import load_config
from tiangou.learn import PolicyTrainer, make_env, reference_clips


def timed(fn) -> tuple[float, float]:
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--iterations", type=int, default=5)
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: train.torch_threads)")
    args = ap.parse_args()
    cfg = load_config(args.preset, args.overrides + ([f"train.torch_threads={args.threads}"]
                                                     if args.threads is not None else []))
    ppo, train, env_cfg = cfg.ppo, cfg.train.model_copy(update={"workers": 1}), cfg.env
    clips = reference_clips(train.clips, env_cfg.robot)
    env = make_env(env_cfg, clips, train.num_envs, seed=train.seed)
    trainer = PolicyTrainer(env, ppo, train)
    steps = args.iterations * train.batch_per_iteration
    trainer.learn(1)  # warm-up: first-call allocations, normaliser initialisation

    def env_only() -> None:
        actor = trainer.policy
        obs = env.get_observations()
        with torch.inference_mode():
            for _ in range(args.iterations * train.num_steps_per_env):
                obs, _, _, _ = env.step(actor(TensorDict({"policy": obs["policy"]}, batch_size=[env.num_envs])))

    env_wall, env_cpu = timed(env_only)
    tr_wall, tr_cpu = timed(lambda: trainer.learn(args.iterations))
    env.close()
    print(f"# bench_train: preset {args.preset}, {train.num_envs} envs x {train.num_steps_per_env} steps x "
          f"{args.iterations} iterations = {steps} env steps; actor {ppo.actor_hidden_dims}, critic "
          f"{ppo.critic_hidden_dims}, {ppo.num_learning_epochs} epochs, {trainer.plan.num_mini_batches} mini-batches "
          f"of {trainer.plan.mini_batch_size}; torch threads {torch.get_num_threads()}")
    print(f"{'loop':<12}{'steps/CPU-s':>14}{'steps/wall-s':>14}")
    print(f"{'env only':<12}{steps / env_cpu:>14.1f}{steps / env_wall:>14.1f}")
    print(f"{'training':<12}{steps / tr_cpu:>14.1f}{steps / tr_wall:>14.1f}")
    print(f"ratio training/env-only: {env_cpu / tr_cpu:.3f} (CPU time), {env_wall / tr_wall:.3f} (wall time); goal >= 0.6")


if __name__ == "__main__":
    main()
