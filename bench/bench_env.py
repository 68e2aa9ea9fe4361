"""Control steps per second of the imitation env against a raw PyBullet loop (prints figures).

The raw loop is the floor any env on this simulator pays: the same Tiangou URDF in one DIRECT
client, the same 10 physics steps per control step, the same Python PD (joint states read once
per physics step, torque clamped, TORQUE_CONTROL) and the same state reads per control step
(joint states, base pose, base velocity, the robot's contact points with the ground). Everything
else the env does — reference lookup, the Eq. 13 reward, observations, termination checks,
resets, and for the vectorised env torch/TensorDict conversion — is the overhead measured.

Both hold Tiangou standing (a static reference, zero actions), so the physics is the same work.
Rates are per CPU second of the processes doing the work (``time.process_time``, workers'
included), i.e. per core, so other load on a shared machine does not skew the ratios; the
worker rows also give wall-clock steps per second.

    .venv/bin/python bench/bench_env.py            # ~1 minute
    .venv/bin/python bench/bench_env.py --steps 3000 --repeats 5
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pybullet as pb

from tiangou.robots import Kinematics, load_robot
from tiangou.robots.pybullet_model import BulletRobot, new_client
from tiangou.robots.stand import hold_targets
from tiangou.sim.config import EnvConfig
from tiangou.sim.reference import synthetic_trot_clip


def raw_loop(spec, cfg: EnvConfig, steps: int) -> float:
    """Control steps per second of the bare simulator loop (see module docstring)."""
    client = new_client(timestep=cfg.sim_dt)
    plane = 0  # new_client loads the plane first
    height = Kinematics(spec).standing_height()
    robot = BulletRobot(spec, client, base_pos=(0, 0, height))
    robot.reset(spec.default_q, (0, 0, height))
    robot.enable_torque_control()
    mass = sum(pb.getDynamicsInfo(robot.id, j, physicsClientId=client)[0] for j in range(-1, 22))
    target = hold_targets(spec, mass)[None, :]
    rid, joints, lim = robot.id, robot.joints.tolist(), np.full(12, cfg.torque_limit)
    q, dq, tau = np.zeros((1, 12)), np.zeros((1, 12)), np.zeros((1, 12))
    start = time.process_time()
    for _ in range(steps):
        for _ in range(cfg.substeps):
            st = pb.getJointStates(rid, joints, physicsClientId=client)
            q[0] = [s[0] for s in st]
            dq[0] = [s[1] for s in st]
            np.clip(cfg.kp * (target - q) - cfg.kd * dq, -lim, lim, out=tau)
            pb.setJointMotorControlArray(rid, joints, pb.TORQUE_CONTROL, forces=tau[0].tolist(), physicsClientId=client)
            pb.stepSimulation(physicsClientId=client)
        st = pb.getJointStates(rid, joints, physicsClientId=client)
        q[0] = [s[0] for s in st]
        dq[0] = [s[1] for s in st]
        pb.getBasePositionAndOrientation(rid, physicsClientId=client)
        pb.getBaseVelocity(rid, physicsClientId=client)
        pb.getContactPoints(rid, plane, physicsClientId=client)
    rate = steps / (time.process_time() - start)
    pb.disconnect(client)
    return rate


def gym_env(spec, cfg: EnvConfig, clip, steps: int) -> float:
    """Control steps per second of :class:`TiangouImitationEnv` (one env, resets included)."""
    from tiangou.sim.env import TiangouImitationEnv

    env = TiangouImitationEnv([clip], cfg, spec, seed=0)
    env.reset(seed=0)
    action = np.zeros(12, dtype=np.float32)
    start = time.process_time()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(action)
        if term or trunc:
            env.reset()
    rate = steps / (time.process_time() - start)
    env.close()
    return rate


def vec_env(spec, cfg: EnvConfig, clip, num_envs: int, workers: int, steps: int) -> float:
    """Environment steps per second (all envs together) of :class:`TiangouVecEnv`."""
    import torch

    from tiangou.sim.vec_env import TiangouVecEnv

    env = TiangouVecEnv([clip], num_envs, cfg, workers=workers, seed=0, spec=spec)
    actions = torch.zeros(num_envs, 12)
    env.step(actions)
    start, wall, workers_cpu = time.process_time(), time.perf_counter(), env.worker_cpu_seconds()
    for _ in range(steps):
        env.step(actions)
    cpu = time.process_time() - start + env.worker_cpu_seconds() - workers_cpu
    rate, wall_rate = steps * num_envs / cpu, steps * num_envs / (time.perf_counter() - wall)
    env.close()
    return rate, wall_rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500, help="control steps per measurement (per env)")
    parser.add_argument("--repeats", type=int, default=3, help="rounds; each configuration reports its best")
    args = parser.parse_args()
    spec = load_robot("tiangou")
    cfg = EnvConfig()
    stand = synthetic_trot_clip(spec, seconds=cfg.episode_seconds + 1, fps=50.0, speed=0.0, lift=0.0)
    n = args.steps
    configs = {
        "raw PyBullet loop (1 robot)": lambda: (raw_loop(spec, cfg, n), None),
        "TiangouImitationEnv (gymnasium, 1 env)": lambda: (gym_env(spec, cfg, stand, n), None),
    }
    for k in (1, 8, 32):
        configs[f"TiangouVecEnv {k} envs, in-process"] = lambda k=k: vec_env(spec, cfg, stand, k, 1, max(50, n // k))
    for k in (8, 32):
        configs[f"TiangouVecEnv {k} envs, 2 worker processes"] = lambda k=k: vec_env(spec, cfg, stand, k, 2, max(50, n // k))
    # rounds interleave the configurations, so drifting load on a shared machine hits all alike
    results: dict[str, list[tuple[float, float | None]]] = {name: [] for name in configs}
    for _ in range(args.repeats):
        for name, fn in configs.items():
            results[name].append(fn())
    best = {name: max(r, key=lambda x: x[0]) for name, r in results.items()}
    raw = best["raw PyBullet loop (1 robot)"][0]
    print(f"robot tiangou, {cfg.substeps} physics steps of {cfg.sim_dt * 1e3:.0f} ms per control step, "
          f"best of {args.repeats} interleaved rounds of {n} control steps")
    print(f"{'configuration':<44}{'steps/s/core':>13}{'vs raw':>8}{'wall steps/s':>14}")
    for name, (rate, wall) in best.items():
        print(f"{name:<44}{rate:>13.0f}{rate / raw:>8.2f}" + (f"{wall:>14.0f}" if wall else ""))


if __name__ == "__main__":
    main()
