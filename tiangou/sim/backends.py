"""The simulation-backend seam: ``env.backend`` picks the worlds class under the imitation task.

=================  =========================================================================
``pybullet``        :class:`tiangou.sim.worlds.BulletWorlds` — the reference (the paper's and
                    GenLoco's simulator), the PD in Python at every physics step
``mujoco``          :class:`tiangou.sim.mujoco_worlds.MujocoWorlds` — the same URDF in MuJoCo
                    (CPU), the PD inside position actuators, ``env.mujoco.threads`` threads
``mujoco_warp``     :class:`tiangou.sim.warp_worlds.WarpWorlds` — the same MuJoCo model on a GPU
                    with MuJoCo Warp, every world in one batch (needs a CUDA device)
=================  =========================================================================

Every backend is a :class:`Worlds` (the protocol below, checked by mypy): state rows (``state``,
``q`` … ``ang_vel``, ``rot``, contacts, ``tau``), ``set_dynamics``, ``reset``, ``set_base_state``,
``step`` (a control step of PD), ``step_torque`` (one physics step of given torques), ``read_state``,
``read_joints``, ``push_base``, ``ground_friction``, ``simulated_base_mass``, ``total_mass``,
``close``; :class:`tiangou.sim.worlds.WorldArrays` holds the arrays they share. Everything above it — observations, Eq. 13,
termination, RSI, payload, randomisation, the vec env, evaluation and the simulated robot of the
deploy path — is the same code for all of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np

from tiangou.errors import ConfigError
from tiangou.robots.spec import RobotSpec

if TYPE_CHECKING:
    from tiangou.sim.config import EnvConfig, MujocoConfig

BACKENDS = ("pybullet", "mujoco", "mujoco_warp")


class Worlds(Protocol):
    """``n`` worlds of one robot on one backend; arrays have a leading axis of length n.

    State after :meth:`read_state`: ``q``/``dq`` (n, 12) [rad, rad/s], ``pos`` (n, 3) [m], ``quat`` (n, 4)
    (x, y, z, w), ``lin_vel``/``ang_vel`` (n, 3) world frame [m/s, rad/s], ``foot_contact`` (n, 4) bool,
    ``other_contact`` (n,) bool (a non-foot link touches the ground), ``rot`` (n, 3, 3) world-from-base
    rotation; ``state`` (n, 37) holds q, dq, pos, quat, lin_vel, ang_vel side by side
    (:data:`tiangou.sim.worlds.STATE_SLICES`). ``tau`` (n, 12) [N·m] is the torque applied at the last physics
    step; ``friction`` (n,) and ``base_mass`` (n,) what :meth:`set_dynamics` last set.
    """

    backend: str
    spec: RobotSpec
    n: int
    kp: float
    kd: float
    torque_limit: np.ndarray
    state: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    lin_vel: np.ndarray
    ang_vel: np.ndarray
    rot: np.ndarray
    tau: np.ndarray
    foot_contact: np.ndarray
    other_contact: np.ndarray
    friction: np.ndarray
    base_mass: np.ndarray
    base_mass0: float
    total_mass0: float

    def set_dynamics(self, i: int, friction: float, base_mass: float) -> None: ...

    def ground_friction(self, i: int) -> float: ...

    def simulated_base_mass(self, i: int) -> float: ...

    def total_mass(self, i: int) -> float: ...

    def reset(self, i: int, q: np.ndarray, dq: np.ndarray, pos: np.ndarray, quat: np.ndarray, lin_vel: np.ndarray,
              ang_vel: np.ndarray) -> None: ...

    def set_base_state(self, i: int, pos: Sequence[float] | np.ndarray, quat: Sequence[float] | np.ndarray,
                       lin_vel: Sequence[float] | np.ndarray | None = None,
                       ang_vel: Sequence[float] | np.ndarray | None = None) -> None: ...

    def step(self, target: np.ndarray, substeps: int, previous: np.ndarray | None = None,
             delay: np.ndarray | None = None) -> None: ...

    def step_torque(self, tau: np.ndarray) -> None: ...

    def read_joints(self) -> None: ...

    def read_state(self) -> None: ...

    def push_base(self, i: int, force: Sequence[float] | np.ndarray, point: Sequence[float] | np.ndarray) -> None: ...

    def close(self) -> None: ...


def make_worlds(backend: str, spec: RobotSpec, n: int, sim_dt: float, kp: float, kd: float, torque_limit: np.ndarray,
                mujoco: MujocoConfig | None = None) -> Worlds:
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


def worlds_for(cfg: EnvConfig, spec: RobotSpec, n: int, kp: float, kd: float, torque_limit: np.ndarray) -> Worlds:
    """The worlds an ``env`` section (:class:`tiangou.sim.config.EnvConfig`) asks for."""
    return make_worlds(cfg.backend, spec, n, cfg.sim_dt, kp, kd, torque_limit, cfg.mujoco)
