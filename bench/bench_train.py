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
    .venv/bin/python bench/bench_train.py --backends pybullet,mujoco   # both simulators side by side (default)

With several backends (``env.backend``) the same loops run on each, and the training rates are set
side by side (goal: MuJoCo's training env-steps/s ≥ 2.5× PyBullet's at the quick preset's sizes).

``--compare`` measures the training speed-up instead (issue goal: ≥ 2× at h*'s sizes): at the baseline's sizes
and at BO's h* (``bench_train_profile.SIZES``), on each backend, a trainer per variant (``--variant``; default:
``before`` = the update as it was, per-tensor Adam on one thread, rsl-rl's update; ``fused`` = Adam's fused kernel
alone, ``train.split_update=false``; ``after`` = as configured now: also the critic's half of the rollout's inference
and of the update on a second thread, ``train.split_update``), with ``train.workers`` processes (2) and 64 envs
× 24 steps on the synthetic trot clip. Their iterations are interleaved (A, B, C, A, B, C, ...), so load on a
shared machine slows them alike; the figure is env steps per wall second, medians over iterations.

    .venv/bin/python bench/bench_train.py --compare                    # both sizes, both backends, ~6 min
    .venv/bin/python bench/bench_train.py --compare --sizes hstar --backends mujoco --iterations 6
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from tiangou.config import load_config
from tiangou.learn import PolicyTrainer, make_env, reference_clips

#: the speed-up comparison's variants: the update before the speed work, the fused Adam alone, as configured
COMPARE_VARIANTS = ["before:train.fused_adam=false;train.update_threads=1;train.split_update=false",
                    "fused:train.split_update=false", "after"]


def timed(fn) -> tuple[float, float]:
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def measure(cfg, iterations: int) -> dict:
    """Env-only and training rates of one configuration (module docstring)."""
    ppo, train, env_cfg = cfg.ppo, cfg.train.model_copy(update={"workers": 1}), cfg.env
    clips = reference_clips(train.clips, env_cfg.robot)
    env = make_env(env_cfg, clips, train.num_envs, seed=train.seed, history=ppo.history)
    trainer = PolicyTrainer(env, ppo, train)
    steps = iterations * train.batch_per_iteration
    trainer.learn(1)  # warm-up: first-call allocations, normaliser initialisation

    def env_only() -> None:
        actor = trainer.policy
        obs = env.get_observations()
        with torch.inference_mode():
            for _ in range(iterations * train.num_steps_per_env):
                obs, _, _, _ = env.step(actor(obs))

    env_wall, env_cpu = timed(env_only)
    tr_wall, tr_cpu = timed(lambda: trainer.learn(iterations))
    env.close()
    return {"steps": steps, "env_wall": env_wall, "env_cpu": env_cpu, "tr_wall": tr_wall, "tr_cpu": tr_cpu,
            "plan": trainer.plan, "ppo": ppo, "train": train}


def compare(sizes: list[str], backends: list[str], variants: list[str], iterations: int, workers: int,
            num_envs: int, overrides: list[str]) -> dict[tuple[str, str, str], float]:
    """Env steps per wall second of each (backend, size, variant), iterations interleaved (module docstring)."""
    from bench_train_profile import SIZES, build_trainer, parse_variant

    parsed = [parse_variant(v) for v in variants]
    out: dict[tuple[str, str, str], float] = {}
    for backend in backends:
        for size in sizes:
            common = SIZES[size] + [f"env.backend={backend}", f"train.workers={workers}",
                                    f"train.num_envs={num_envs}"] + overrides
            runs = []
            try:
                for name, extra in parsed:
                    env, trainer = build_trainer(load_config(None, common + extra))
                    runs.append((name, env, trainer, []))
                for _, _, trainer, _ in runs:
                    trainer.learn(1)  # warm-up
                for _ in range(iterations):
                    for _, _, trainer, walls in runs:
                        t = time.perf_counter()
                        trainer.learn(1)
                        walls.append(time.perf_counter() - t)
            finally:
                for _, env, _, _ in runs:
                    env.close()
            plan, cfg = runs[0][2].plan, runs[0][2].train
            print(f"# bench_train --compare [{backend}, {size}]: {workers} workers, {num_envs} envs x "
                  f"{cfg.num_steps_per_env} steps, {plan.num_mini_batches} mini-batches of {plan.mini_batch_size}; "
                  f"medians of {iterations} iterations")
            print(f"{'variant':<16}{'s/iteration':>12}{'steps/wall-s':>14}{'vs first':>10}  update threads, split")
            first = plan.rollout / statistics.median(runs[0][3])
            for name, _, trainer, walls in runs:
                rate = out[(backend, size, name)] = plan.rollout / statistics.median(walls)
                print(f"{name:<16}{statistics.median(walls):>12.3f}{rate:>14.1f}{rate / first:>9.2f}x  "
                      f"{trainer.update_threads}, {'yes' if trainer.split is not None else 'no'}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--iterations", type=int, default=5)
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: train.torch_threads)")
    ap.add_argument("--backends", default="pybullet,mujoco", help="comma-separated env.backend values")
    ap.add_argument("--compare", action="store_true", help="the speed-up at the baseline's and h*'s sizes")
    ap.add_argument("--sizes", default="baseline,hstar", help="--compare: comma-separated, of bench_train_profile.SIZES")
    ap.add_argument("--variant", action="append", default=[],
                    help="--compare: name:section.key=value;... (repeatable; default: before, fused, after)")
    ap.add_argument("--workers", type=int, default=2, help="--compare: train.workers")
    ap.add_argument("--num-envs", type=int, default=64, help="--compare: train.num_envs")
    args = ap.parse_args()
    if args.compare:
        out = compare(args.sizes.split(","), args.backends.split(","), args.variant or COMPARE_VARIANTS,
                      args.iterations, args.workers, args.num_envs, args.overrides)
        names = list(dict.fromkeys(k[2] for k in out))
        print("# speed-up over the first variant, env steps per wall second")
        for backend, size in dict.fromkeys((k[0], k[1]) for k in out):
            base = out[(backend, size, names[0])]
            print(f"{backend:<10}{size:<10}" + "  ".join(f"{n} {out[(backend, size, n)] / base:.2f}x" for n in names[1:]))
        return
    out = {}
    for b in args.backends.split(","):
        cfg = load_config(args.preset, args.overrides + [f"env.backend={b}"]
                          + ([f"train.torch_threads={args.threads}"] if args.threads is not None else []))
        out[b] = r = measure(cfg, args.iterations)
        ppo, train, steps = r["ppo"], r["train"], r["steps"]
        print(f"# bench_train [{b}]: preset {args.preset}, {train.num_envs} envs x {train.num_steps_per_env} steps x "
              f"{args.iterations} iterations = {steps} env steps; actor {ppo.actor_hidden_dims}, critic "
              f"{ppo.critic_hidden_dims}, {ppo.num_learning_epochs} epochs, {r['plan'].num_mini_batches} mini-batches "
              f"of {r['plan'].mini_batch_size}; torch threads {torch.get_num_threads()}")
        print(f"{'loop':<12}{'steps/CPU-s':>14}{'steps/wall-s':>14}")
        print(f"{'env only':<12}{steps / r['env_cpu']:>14.1f}{steps / r['env_wall']:>14.1f}")
        print(f"{'training':<12}{steps / r['tr_cpu']:>14.1f}{steps / r['tr_wall']:>14.1f}")
        print(f"ratio training/env-only: {r['env_cpu'] / r['tr_cpu']:.3f} (CPU time), "
              f"{r['env_wall'] / r['tr_wall']:.3f} (wall time); goal >= 0.6")
    names = list(out)
    for b in names[1:]:
        a, r = out[names[0]], out[b]
        print(f"training env-steps/s, {b} / {names[0]}: {a['tr_cpu'] / r['tr_cpu'] * r['steps'] / a['steps']:.2f}x "
              f"per CPU second, {a['tr_wall'] / r['tr_wall'] * r['steps'] / a['steps']:.2f}x per wall second (goal: >= 2.5x)")


if __name__ == "__main__":
    main()
