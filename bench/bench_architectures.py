"""Per-env-step cost of each policy architecture, and the DDPM / MLP ratio (paper §IV-D: "15 times longer").

For each variant of ``compare`` (baseline MLP, BO MLP, DDPM actor, Transformer actor-critic) on the
same :class:`tiangou.sim.TiangouVecEnv` sizes, :class:`tiangou.learn.PolicyTrainer` runs one warm-up
iteration and then ``--iterations`` timed ones, without MLflow or Prefect. Reported per env step [µs]:

- ``rollout``: the iteration's collection (simulation + the actor's sampling + storage);
- ``update``: GAE and the PPO update (forward and backward of actor and critic over the rollout);
- ``actor``: the actor's deterministic inference alone on a batch of ``num_envs`` observations
  (what a rollout step spends in the network);
- ``total`` and the ratios to the baseline: total, update only, actor only.

The paper trains on a GPU simulator, where the networks are most of the cost; here the CPU
simulator is a fixed share of every variant's step, which is why the total ratio is far below the
network ratios. ``--set env.backend=mujoco`` makes the simulator's share smaller.

    .venv/bin/python bench/bench_architectures.py                       # quick preset sizes, ~2 min
    .venv/bin/python bench/bench_architectures.py --preset paper --iterations 2
    .venv/bin/python bench/bench_architectures.py --archs baseline,ddpm --set ppo.ddpm.steps=20
"""

from __future__ import annotations

import argparse
import time

import torch

from flows.sections import register_flow_sections
from tiangou.config import load_config
from tiangou.learn import PolicyTrainer, make_env, reference_clips
from tiangou.learn.compare import variant_ppo

register_flow_sections()  # the compare section


def measure(cfg, ppo, iterations: int, repeats: int = 50) -> dict:
    train, env_cfg = cfg.train.model_copy(update={"workers": 1}), cfg.env
    env = make_env(env_cfg, reference_clips(train.clips, env_cfg.robot), train.num_envs, seed=train.seed,
                   history=ppo.history)
    try:
        trainer = PolicyTrainer(env, ppo, train)
        trainer.learn(1)  # warm-up
        stats = trainer.learn(iterations)
        steps = sum(s.batch for s in stats)
        actor, obs = trainer.policy, env.get_observations()
        with torch.inference_mode():
            actor(obs)
            t0 = time.perf_counter()
            for _ in range(repeats):
                actor(obs)
            actor_s = (time.perf_counter() - t0) / repeats
        return {"rollout": 1e6 * sum(s.collect_s for s in stats) / steps,
                "update": 1e6 * sum(s.learn_s for s in stats) / steps,
                "actor": 1e6 * actor_s / env.num_envs,
                "params": sum(p.numel() for p in actor.parameters()), "steps": steps}
    finally:
        env.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--archs", default="baseline,bo,ddpm,transformer", help="compare variants")
    ap.add_argument("--iterations", type=int, default=4)
    args = ap.parse_args()
    cfg = load_config(args.preset, args.overrides)
    names = args.archs.split(",")
    rows = {}
    for name in names:
        ppo = variant_ppo(cfg.ppo, cfg.compare, name)
        rows[name] = r = measure(cfg, ppo, args.iterations)
        r["total"] = r["rollout"] + r["update"]
        r["arch"] = ppo.arch
    t = cfg.train
    print(f"# bench_architectures: preset {args.preset}, backend {cfg.env.backend}, {t.num_envs} envs x "
          f"{t.num_steps_per_env} steps x {args.iterations} iterations; ppo {cfg.ppo.actor_hidden_dims} actor, "
          f"{cfg.ppo.num_learning_epochs} epochs, batch {cfg.ppo.batch_size}; ddpm K={cfg.ppo.ddpm.steps}; "
          f"transformer H={cfg.ppo.transformer.history}, d={cfg.ppo.transformer.d_model}, "
          f"{cfg.ppo.transformer.layers} layers; torch threads {torch.get_num_threads()}")
    ref = rows[names[0]]
    head = (f"{'variant':<13}{'arch':<13}{'params':>9}{'rollout µs':>12}{'update µs':>11}{'actor µs':>10}"
            f"{'total µs':>10}{'total ×':>9}{'update ×':>10}{'actor ×':>9}")
    print(head)
    for name, r in rows.items():
        print(f"{name:<13}{r['arch']:<13}{r['params']:>9}{r['rollout']:>12.0f}{r['update']:>11.0f}{r['actor']:>10.1f}"
              f"{r['total']:>10.0f}{r['total'] / ref['total']:>9.2f}{r['update'] / ref['update']:>10.2f}"
              f"{r['actor'] / ref['actor']:>9.2f}")
    if "ddpm" in rows:
        d = rows["ddpm"]
        print(f"DDPM / {names[0]} per env step: {d['total'] / ref['total']:.2f}x in training, "
              f"{d['update'] / ref['update']:.2f}x in the update, {d['actor'] / ref['actor']:.2f}x in actor inference "
              f"(paper: training ~15x longer than the MLPs, on a GPU simulator)")


if __name__ == "__main__":
    main()
