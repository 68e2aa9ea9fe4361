"""The simulation-backend seam: ``env.backend`` picks the worlds class under the imitation task.

=================  =========================================================================
``pybullet``        :class:`tiangou.sim.worlds.BulletWorlds` — the reference (the paper's and
                    GenLoco's simulator), the PD in Python at every physics step
``mujoco``          :class:`tiangou.sim.mujoco_worlds.MujocoWorlds` — the same URDF in MuJoCo
                    (CPU), the PD inside position actuators, ``env.mujoco.threads`` threads
``mujoco_warp``     :class:`tiangou.sim.warp_worlds.WarpWorlds` — the same MuJoCo model on a GPU
                    with MuJoCo Warp, every world in one batch (needs a CUDA device)
=================  =========================================================================

Every backend has the attributes and methods of :class:`~tiangou.sim.worlds.BulletWorlds`: state
rows (``state``, ``q`` … ``ang_vel``, ``rot``, contacts, ``tau``), ``set_dynamics``, ``reset``,
``set_base_state``, ``step`` (a control step of PD), ``step_torque`` (one physics step of given
torques), ``read_state``, ``read_joints``, ``push_base``, ``ground_friction``,
``simulated_base_mass``, ``total_mass``, ``close``. Everything above it — observations, Eq. 13,
termination, RSI, payload, randomisation, the vec env, evaluation and the simulated robot of the
deploy path — is the same code for all of them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tiangou.errors import ConfigError
from tiangou.robots.spec import RobotSpec

BACKENDS = ("pybullet", "mujoco", "mujoco_warp")


def make_worlds(backend: str, spec: RobotSpec, n: int, sim_dt: float, kp: float, kd: float, torque_limit: np.ndarray,
                mujoco: Any = None) -> Any:
    """``n`` worlds of ``spec`` on the chosen backend; ``mujoco``: the ``env.mujoco`` options."""
    if backend == "pybullet":
        from tiangou.sim.worlds import BulletWorlds

        return BulletWorlds(spec, n, sim_dt, kp, kd, torque_limit)
    if backend == "mujoco":
        from tiangou.sim.mujoco_worlds import MujocoWorlds

        return MujocoWorlds(spec, n, sim_dt, kp, kd, torque_limit, mujoco)
    if backend == "mujoco_warp":
        from tiangou.sim.warp_worlds import WarpWorlds

        return WarpWorlds(spec, n, sim_dt, kp, kd, torque_limit, mujoco)
    raise ConfigError(f"env.backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")


def worlds_for(cfg: Any, spec: RobotSpec, n: int, kp: float, kd: float, torque_limit: np.ndarray) -> Any:
    """The worlds an ``env`` section (:class:`tiangou.sim.config.EnvConfig`) asks for."""
    return make_worlds(cfg.backend, spec, n, cfg.sim_dt, kp, kd, torque_limit, cfg.mujoco)
