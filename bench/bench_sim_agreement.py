"""How alike PyBullet and MuJoCo simulate Tiangou: a stand and an open-loop walk (prints figures).

- **stand**: 5 s under the PD at the gravity-offset hold targets from the standing pose
  (:func:`tiangou.robots.stand.stand`): final height against the nominal 0.50 m, largest deviation,
  peak torque.
- **walk**: the synthetic 0.5 m/s trot's PD targets played open loop (zero actions) for
  ``--seconds`` from its first frame, through the imitation env on each backend: mean Eq. 13
  reward, mean base height, distance walked, heading change, how often the foot contacts agree
  between the two simulators, and how far the base trajectories part.

MuJoCo's contact options come from ``--set env.mujoco.…`` (e.g. a stiffer contact,
``--set 'env.mujoco.solref=[0.005,1]'``), so the choice in ``conf/env.yaml`` can be checked.

    .venv/bin/python bench/bench_sim_agreement.py
    .venv/bin/python bench/bench_sim_agreement.py --set 'env.mujoco.solref=[0.005,1]' --seconds 4
"""

from __future__ import annotations

import argparse

import numpy as np

from tiangou.config import load_config
from tiangou.robots.spec import load_robot
from tiangou.robots.stand import stand
from tiangou.sim.batch import ImitationBatch
from tiangou.sim.reference import synthetic_trot_clip
from tiangou.transforms import yaw_of


def walk(spec, cfg, clip, seconds: float) -> dict:
    batch = ImitationBatch([clip], 1, cfg.model_copy(update={"rsi": False, "episode_seconds": seconds + 1}), spec, seed=0)
    steps = int(round(seconds / cfg.control_dt))
    rec = {"reward": [], "pos": [], "yaw": [], "contact": [], "ended": None}
    for k in range(steps):
        term, trunc = batch.step(np.zeros((1, 12)))
        w = batch.worlds
        rec["reward"].append(float(batch.reward[0]))
        rec["pos"].append(w.pos[0].copy())
        rec["yaw"].append(float(yaw_of(w.quat[0])))
        rec["contact"].append(w.foot_contact[0].copy())
        if term[0] or trunc[0]:
            rec["ended"] = (k + 1) * cfg.control_dt
            break
    batch.close()
    return {k: np.array(v) if k != "ended" else v for k, v in rec.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--seconds", type=float, default=3.0, help="length of the open-loop walk [s]")
    args = ap.parse_args()
    base = load_config(overrides=args.overrides).env
    spec = load_robot(base.robot)
    print(f"MuJoCo options: {base.mujoco.model_dump(mode='json')}")
    print(f"\n{'stand (5 s, PD at the hold targets)':<40}{'final height m':>16}{'max deviation m':>17}{'peak torque N·m':>17}")
    for b in ("pybullet", "mujoco"):
        r = stand(spec, seconds=5.0, timestep=base.sim_dt, backend=b, options=base.mujoco)
        print(f"{b:<40}{r.height[-1]:>16.4f}{r.max_deviation:>17.4f}{r.peak_torque:>17.1f}")
    clip = synthetic_trot_clip(spec, seconds=args.seconds + 2, fps=50.0, speed=0.5)
    runs = {b: walk(spec, base.model_copy(update={"backend": b}), clip, args.seconds) for b in ("pybullet", "mujoco")}
    print(f"\nopen-loop trot at 0.5 m/s for {args.seconds:g} s (zero actions: the reference's PD targets)")
    print(f"{'backend':<12}{'mean reward':>12}{'mean height m':>15}{'distance m':>12}{'yaw change rad':>16}{'ended at s':>12}")
    for b, r in runs.items():
        dist = float(np.linalg.norm(r["pos"][-1, :2] - r["pos"][0, :2]))
        print(f"{b:<12}{r['reward'].mean():>12.3f}{r['pos'][:, 2].mean():>15.3f}{dist:>12.3f}"
              f"{r['yaw'][-1] - r['yaw'][0]:>16.3f}{r['ended'] if r['ended'] else '—':>12}")
    p, m = runs["pybullet"], runs["mujoco"]
    k = min(len(p["pos"]), len(m["pos"]))
    agree = float((p["contact"][:k] == m["contact"][:k]).mean())
    apart = np.linalg.norm(p["pos"][:k] - m["pos"][:k], axis=1)
    print(f"foot contacts agree on {agree:.1%} of foot-steps; base positions apart: mean {apart.mean():.3f} m, "
          f"max {apart.max():.3f} m; height apart: max {np.abs(p['pos'][:k, 2] - m['pos'][:k, 2]).max():.3f} m")
    print(f"stance fraction per foot: pybullet {np.round(p['contact'].mean(axis=0), 2).tolist()}, "
          f"mujoco {np.round(m['contact'].mean(axis=0), 2).tolist()}")


if __name__ == "__main__":
    main()
