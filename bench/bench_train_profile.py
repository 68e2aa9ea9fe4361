"""Where a PPO iteration goes: rollout (workers' env steps vs the main process's inference), update, other.

For the baseline's sizes (``conf/ppo/baseline.yaml``: actor/critic [512, 512], 1 epoch, mini-batches of 64)
and BO's h* (relu, [1024, 1024], lr 5e-5, clip 0.4, 3 epochs, mini-batches of 32, gamma 0.96, lam 0.94),
:class:`tiangou.learn.PolicyTrainer` trains on a :class:`tiangou.sim.TiangouVecEnv` (MuJoCo, 2 worker
processes, 64 envs x 24 steps by default) over the platform's synthetic trot clip (``train.clips`` empty,
as in ``bench_train.py`` and the tests; ``--set train.clips=[PATH]`` for a retargeted one). One warm-up
iteration, then ``--iterations`` timed ones; each phase is timed by wrapping the call that does it:

- rollout: ``env.step``, split into the wait on the workers (``WorkerPool.step``: their simulation and the
  pipe) and the main process's share of it (concatenation, tensors); ``alg.act`` (actor and critic
  inference, sampling); ``alg.process_env_step`` (storage); the rest (NaN checks, episode bookkeeping);
- update: GAE (``compute_returns``), then ``alg.update`` split into the mini-batch gather, forward and loss,
  ``backward``, ``zero_grad`` with the gradient clipping, the Adam step and the normaliser update;
- other: the rest of the iteration (rsl-rl's logger).

Figures are medians over iterations, as seconds per iteration and shares of it, and env steps per wall
second; the workers' CPU seconds per iteration (summed) show how busy they were. With ``--variant``
several configurations run side by side, their iterations interleaved (A, B, A, B, ...), so a loaded
machine slows them alike.

    .venv/bin/python bench/bench_train_profile.py                       # baseline and h*, ~3 min on 2 cores
    .venv/bin/python bench/bench_train_profile.py --sizes hstar --iterations 6
    .venv/bin/python bench/bench_train_profile.py --variant threads1:train.update_threads=1 --variant threads2:train.update_threads=2
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import torch

from tiangou.config import load_config
from tiangou.learn import PolicyTrainer, make_env, reference_clips

SIZES: dict[str, list[str]] = {
    "baseline": [],  # conf/ppo/baseline.yaml as it is
    "hstar": ["ppo.activation=relu", "ppo.actor_hidden_dims=[1024,1024]", "ppo.critic_hidden_dims=[1024,1024]",
              "ppo.learning_rate=5e-5", "ppo.clip_param=0.4", "ppo.num_learning_epochs=3", "ppo.batch_size=32",
              "ppo.gamma=0.96", "ppo.lam=0.94"],
}

#: (key, label, parent): rows of the table; a parent's time includes its children's
ROWS = [
    ("rollout", "rollout", None),
    ("workers", "  env step: wait on workers", "rollout"),
    ("env_main", "  env step: main process", "rollout"),
    ("act", "  inference (act)", "rollout"),
    ("storage", "  storage", "rollout"),
    ("rollout_other", "  rest of rollout", "rollout"),
    ("update", "update", None),
    ("gae", "  GAE", "update"),
    ("minibatch", "  mini-batch gather", "update"),
    ("forward", "  forward + loss", "update"),
    ("backward", "  backward", "update"),
    ("clip", "  zero_grad + gradient clip", "update"),
    ("adam", "  Adam step", "update"),
    ("normaliser", "  normaliser update", "update"),
    ("other", "other", None),
    ("iteration", "iteration", None),
]


class Clock:
    """Accumulates wall seconds per key into ``self.acc`` (the driver points it at the running trainer's)."""

    def __init__(self) -> None:
        self.acc: dict[str, float] = defaultdict(float)

    def wrap(self, obj: Any, name: str, key: str) -> None:
        f = getattr(obj, name)

        def timed(*a, **k):
            t = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                self.acc[key] += time.perf_counter() - t

        setattr(obj, name, timed)

    def wrap_generator(self, obj: Any, name: str, key: str) -> None:
        f = getattr(obj, name)
        clock = self

        def timed(*a, **k):
            it = f(*a, **k)
            while True:
                t = time.perf_counter()
                try:
                    item = next(it)
                except StopIteration:
                    return
                finally:
                    clock.acc[key] += time.perf_counter() - t
                yield item

        setattr(obj, name, timed)


CLOCK = Clock()


def _patch_globals() -> None:
    """backward and gradient clipping are reached through torch's globals: time them for every trainer."""
    backward = torch.Tensor.backward

    def timed_backward(self, *a, **k):
        t = time.perf_counter()
        try:
            return backward(self, *a, **k)
        finally:
            CLOCK.acc["backward"] += time.perf_counter() - t

    torch.Tensor.backward = timed_backward
    CLOCK.wrap(torch.nn.utils, "clip_grad_norm_", "clip")


def build_trainer(cfg) -> tuple[Any, PolicyTrainer]:
    """The env (``train.workers`` processes) and the trainer of one configuration, as the benches run them."""
    ppo, train, env_cfg = cfg.ppo, cfg.train, cfg.env
    env = make_env(env_cfg, reference_clips(train.clips, env_cfg.robot), train.num_envs, train.seed,
                   train.workers, train.device, ppo.history)
    return env, PolicyTrainer(env, ppo, train)


class Profiled:
    """One trainer (own env and workers) with its calls wrapped; ``iterate`` runs and splits one iteration."""

    def __init__(self, name: str, cfg) -> None:
        self.name, self.cfg = name, cfg
        self.env, self.trainer = build_trainer(cfg)
        self.acc: dict[str, float] = defaultdict(float)
        self.rows: list[dict[str, float]] = []
        alg = self.trainer.runner.alg
        CLOCK.wrap(self.env, "step", "env_step")
        if self.env._pool is not None:
            CLOCK.wrap(self.env._pool, "step", "workers")
        CLOCK.wrap(alg, "act", "act")
        CLOCK.wrap(alg, "process_env_step", "storage")
        CLOCK.wrap(alg, "compute_returns", "gae")
        CLOCK.wrap(alg, "update", "update_call")
        CLOCK.wrap_generator(alg.storage, "mini_batch_generator", "minibatch")
        CLOCK.wrap(alg.optimizer, "zero_grad", "clip")
        CLOCK.wrap(alg.optimizer, "step", "adam")
        for model in (alg.actor, alg.critic):
            CLOCK.wrap(model, "update_normalization", "normaliser")
        self.split = self.trainer.split is not None
        if self.split:  # train.split_update: its own act and update, the critic's half on a second thread
            CLOCK.wrap(self.trainer.split, "act", "act")
            CLOCK.wrap(self.trainer.split, "update", "update_call")

    def iterate(self, record: bool = True) -> None:
        CLOCK.acc = self.acc = defaultdict(float)
        cpu0 = self.env.worker_cpu_seconds()
        t = time.perf_counter()
        (stats,) = self.trainer.learn(1)
        wall = time.perf_counter() - t
        cpu = self.env.worker_cpu_seconds() - cpu0
        if not record:
            return
        a = self.acc
        in_update = a["minibatch"] + a["backward"] + a["clip"] + a["adam"] + a["normaliser"]
        row = {
            "iteration": wall, "rollout": stats.collect_s, "update": stats.learn_s,
            "other": wall - stats.collect_s - stats.learn_s,
            "workers": a["workers"], "env_main": a["env_step"] - a["workers"], "act": a["act"],
            "storage": a["storage"], "rollout_other": stats.collect_s - a["env_step"] - a["act"] - a["storage"],
            "gae": a["gae"], "minibatch": a["minibatch"], "forward": a["update_call"] - in_update,
            "backward": a["backward"], "clip": a["clip"], "adam": a["adam"], "normaliser": a["normaliser"],
            "worker_cpu": cpu, "steps_per_s": stats.batch / wall,
        }
        if self.env._pool is None:  # stepping in-process: all of env.step is the main process's
            row["workers"], row["env_main"] = 0.0, a["env_step"]
        self.rows.append(row)

    def median(self, key: str) -> float:
        return statistics.median(r[key] for r in self.rows)

    def close(self) -> None:
        self.env.close()


def report(runs: list[Profiled]) -> None:
    width = 32
    head = "".join(f"{r.name:>22}" for r in runs)
    print(f"{'phase [s per iteration, share]':<{width}}{head}")
    for key, label, _parent in ROWS:
        cells = []
        for r in runs:
            s, total = r.median(key), r.median("iteration")
            cells.append(f"{s:>12.4f} {100 * s / total:>6.1f} %  ")
        print(f"{label:<{width}}{''.join(cells)}")
    print(f"{'workers CPU s / iteration':<{width}}" + "".join(f"{r.median('worker_cpu'):>12.4f}{'':>10}" for r in runs))
    print(f"{'env steps / wall s':<{width}}" + "".join(f"{r.median('steps_per_s'):>12.1f}{'':>10}" for r in runs))
    split = [r.name for r in runs if r.split]
    if split:
        print(f"# {', '.join(split)}: the split update (train.split_update); its forward, backward, clip and Adam rows "
              f"add up the two threads' times, which overlap, so only the rollout, update and iteration rows compare")
    base = runs[0]
    for r in runs[1:]:
        print(f"{r.name} / {base.name}: env steps/s x{r.median('steps_per_s') / base.median('steps_per_s'):.2f}, "
              f"update x{base.median('update') / r.median('update'):.2f} faster, "
              f"rollout x{base.median('rollout') / r.median('rollout'):.2f} faster")


def parse_variant(text: str) -> tuple[str, list[str]]:
    """``name:key=value;key=value`` (or ``name`` alone: no overrides)."""
    name, _, rest = text.partition(":")
    return name, [s for s in rest.split(";") if s]


def main(argv: list[str] | None = None, setup: Callable[[], None] = _patch_globals) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="baseline,hstar", help=f"comma-separated, of {', '.join(SIZES)}")
    ap.add_argument("--iterations", type=int, default=4, help="timed iterations per run (after one warm-up)")
    ap.add_argument("--backend", default="mujoco", help="env.backend")
    ap.add_argument("--workers", type=int, default=2, help="train.workers")
    ap.add_argument("--num-envs", type=int, default=64, help="train.num_envs")
    ap.add_argument("--set", dest="overrides", action="append", default=[], help="section.key=value (all runs)")
    ap.add_argument("--variant", action="append", default=[],
                    help="name:section.key=value;... (repeatable): configurations compared side by side")
    args = ap.parse_args(argv)
    setup()
    variants = [parse_variant(v) for v in args.variant] or [("current", [])]
    common = [f"env.backend={args.backend}", f"train.workers={args.workers}", f"train.num_envs={args.num_envs}"]
    for size in args.sizes.split(","):
        runs = [Profiled(name, load_config(None, SIZES[size] + common + args.overrides + extra))
                for name, extra in variants]
        try:
            for r in runs:  # warm-up: first-call allocations, normaliser initialisation
                r.iterate(record=False)
            for _ in range(args.iterations):
                for r in runs:
                    r.iterate()
            cfg = runs[0].cfg
            ppo, train, plan = cfg.ppo, cfg.train, runs[0].trainer.plan
            print(f"# bench_train_profile [{size}]: {cfg.env.backend}, {train.workers} workers, {train.num_envs} envs x "
                  f"{train.num_steps_per_env} steps = {plan.rollout} samples; actor {ppo.actor_hidden_dims}, critic "
                  f"{ppo.critic_hidden_dims} ({ppo.activation}), {ppo.num_learning_epochs} epochs x "
                  f"{plan.num_mini_batches} mini-batches of {plan.mini_batch_size}; medians of {args.iterations} "
                  f"iterations; variants: " + "; ".join(f"{n} [{' '.join(o) or 'as configured'}]" for n, o in variants))
            report(runs)
        finally:
            for r in runs:
                r.close()


if __name__ == "__main__":
    main()
