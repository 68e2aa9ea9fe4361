"""Sim-to-sim: a policy trained on each backend, then evaluated on every backend (prints a table).

For each training backend (``env.backend``), a PPO policy is trained at the preset's sizes (quick:
16 envs, 150k env steps) on the preset's clips (``train.clips``; the synthetic trot when empty),
then ``train.eval_episodes`` deterministic episodes of it run on each evaluation backend with the
same start frames (the average return y, survival, joint RMSE, root position and orientation
errors, forward speed against the reference's). The wall time of each training is printed beside.

    .venv/bin/python bench/bench_sim_to_sim.py                       # quick preset, ~10 min on 2 cores
    .venv/bin/python bench/bench_sim_to_sim.py --train pybullet,mujoco --eval pybullet,mujoco --out s2s.json
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

from tiangou.config import load_config
from tiangou.learn import evaluate_checkpoint, reference_clips, train_policy

COLUMNS = [("average_return", "return", "{:.1f}"), ("survival_rate", "survival", "{:.2f}"),
           ("joint_rmse_rad", "joint RMSE rad", "{:.3f}"), ("root_position_error_m", "root pos m", "{:.3f}"),
           ("root_orientation_error_rad", "root rot rad", "{:.3f}"), ("forward_velocity_mps", "vx m/s", "{:.2f}"),
           ("reference_forward_velocity_mps", "ref vx", "{:.2f}")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--train", default="pybullet,mujoco", help="backends to train on (comma-separated)")
    ap.add_argument("--eval", dest="evals", default="pybullet,mujoco", help="backends to evaluate on")
    ap.add_argument("--out", default=None, help="write the figures as JSON here")
    args = ap.parse_args()
    results: list[dict] = []
    for tb in args.train.split(","):
        cfg = load_config(args.preset, args.overrides + [f"env.backend={tb}"])
        clips = reference_clips(cfg.train.clips, cfg.env.robot)
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            out = train_policy(cfg.ppo, cfg.train, cfg.env, clips, tmp)
            wall = time.perf_counter() - start
            print(f"trained on {tb}: {out.env_steps} env steps, {out.iterations} iterations, {wall:.0f} s wall "
                  f"({out.env_steps / wall:.0f} env steps/s)", flush=True)
            for eb in args.evals.split(","):
                env_cfg = cfg.env.model_copy(update={"backend": eb})
                for name, ckpt in (("untrained", out.initial_checkpoint), ("trained", out.checkpoint)):
                    m = evaluate_checkpoint(ckpt, cfg.ppo, cfg.train, env_cfg, clips).metrics()
                    results.append({"trained_on": tb, "policy": name, "evaluated_on": eb, "train_wall_s": wall,
                                    "env_steps": out.env_steps, **m})
    head = f"{'trained on':<11}{'policy':<11}{'evaluated on':<14}" + "".join(f"{c[1]:>16}" for c in COLUMNS)
    print(f"\npreset {args.preset}; {results[0]['episodes']:.0f} deterministic episodes per row, same starts")
    print(head)
    for r in results:
        print(f"{r['trained_on']:<11}{r['policy']:<11}{r['evaluated_on']:<14}"
              + "".join(f"{c[2].format(r[c[0]]):>16}" for c in COLUMNS))
    walls = {r["trained_on"]: r["train_wall_s"] for r in results}
    print("training wall time: " + ", ".join(f"{b} {w:.0f} s" for b, w in walls.items()))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
